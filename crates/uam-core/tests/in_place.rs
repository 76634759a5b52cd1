//! Loading models in place (`GaussianProcess::load_parts`, `GpEstimator::load`) and the
//! f32 estimator inside an f64 loop (`Narrowed`).

use nalgebra::{SVector, Vector3};
use uam_core::Measurement;
use uam_core::estimation::{DisturbanceEstimator, EstimatorInput, Feature, GpEstimator, Narrowed};
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, ModelParts, Normalisation};

const N: usize = 12;

/// A GP on y = sin(3 x₀) + x₁ over a grid, in the scalar `T`.
fn model<T: uam_core::Real>(shift: f64) -> GaussianProcess<T, 16, 2> {
    let cv = |v: f64| -> T { nalgebra::convert(v) };
    let mut x = [[T::zero(); 2]; N];
    let mut y = [T::zero(); N];
    for i in 0..N {
        let a = -0.5 + i as f64 / N as f64;
        let b = 0.3 * (i % 3) as f64 - 0.3;
        x[i] = [cv(a), cv(b)];
        y[i] = cv((3.0 * a).sin() + b + shift);
    }
    let hyper = Hyperparameters {
        kernel: Kernel::Ard {
            length_scales: SVector::from([cv(0.7), cv(1.3)]),
        },
        signal_variance: cv(1.0),
        noise_variance: cv(1e-4),
    };
    GaussianProcess::fit(&x, &y, hyper, Normalisation::standardise(&x, &y).unwrap()).unwrap()
}

/// The parts of `gp` (its own accessors), in the borrowed form of `from_parts`.
struct Owned {
    inputs: Vec<[f64; 2]>,
    factor: Vec<f64>,
    alpha: Vec<f64>,
    hyper: Hyperparameters<f64, 2>,
    norm: Normalisation<f64, 2>,
    jitter: f64,
}

fn owned(gp: &GaussianProcess<f64, 16, 2>) -> Owned {
    let n = gp.len();
    let mut factor = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            factor[i * n + j] = gp.cholesky_entry(i, j);
        }
    }
    Owned {
        inputs: gp.normalised_inputs().to_vec(),
        factor,
        alpha: gp.alpha().to_vec(),
        hyper: gp.hyperparameters(),
        norm: *gp.normalisation(),
        jitter: gp.jitter(),
    }
}

fn parts(o: &Owned) -> ModelParts<'_, f64, 2> {
    ModelParts {
        dim: 2,
        inputs: &o.inputs,
        cholesky_factor: &o.factor,
        alpha: &o.alpha,
        hyperparameters: o.hyper,
        normalisation: o.norm,
        jitter: o.jitter,
    }
}

#[test]
fn load_parts_overwrites_another_model_completely() {
    let a = model::<f64>(0.0);
    let b = model::<f64>(2.0);
    let ob = owned(&b);
    // Load b's parts over a: every field must become b's (a leftover of a would show).
    let mut slot = a.clone();
    slot.load_parts(&parts(&ob)).unwrap();
    assert!(slot == GaussianProcess::from_parts(&parts(&ob)).unwrap());
    // The loaded model predicts the training targets (y = sin 3x₀ + x₁ + 2, noise 1e-4).
    for i in 0..N {
        let a = -0.5 + i as f64 / N as f64;
        let b = 0.3 * (i % 3) as f64 - 0.3;
        let mu = slot.mean(&SVector::from([a, b]));
        assert!((mu - ((3.0 * a).sin() + b + 2.0)).abs() < 0.02, "{mu}");
    }
    // A corrupted factor is refused, and the model is then empty (predicts its prior).
    let mut bad = owned(&b);
    bad.factor[N] += 1e-3; // L_10, below the diagonal
    let err = slot.load_parts(&parts(&bad)).unwrap_err();
    assert!(format!("{err}").contains("cholesky_factor"), "{err}");
    assert_eq!(slot.len(), 0);
    assert_eq!(
        slot.mean(&SVector::from([0.1, 0.2])),
        slot.normalisation().output_offset
    );
}

#[test]
fn estimator_load_is_new_with_lag() {
    let (p, q, r) = (model::<f64>(0.0), model::<f64>(1.0), model::<f64>(-1.0));
    let features = [Feature::AxisCommand, Feature::MomentRoll];
    let models = [owned(&p), owned(&q), owned(&r)];
    // What `load` must equal: `new` of the models `from_parts` gives, with the lag.
    let loaded = |i: usize| GaussianProcess::from_parts(&parts(&models[i])).unwrap();
    let built = GpEstimator::new([loaded(0), loaded(1), loaded(2)], &features, true)
        .and_then(|e| e.with_actuator_lag(0.05))
        .unwrap();
    // Load into an estimator that held other models and settings.
    let mut slot =
        GpEstimator::new([r.clone(), r.clone(), r.clone()], &features[..2], false).unwrap();
    slot.load(&features, true, 0.05, |axis, gp| {
        gp.load_parts(&parts(&models[axis]))
    })
    .unwrap();
    assert_eq!(slot.features(), built.features());
    assert!(slot.models() == built.models());
    let input = EstimatorInput {
        time: 0.0,
        measurement: Measurement {
            euler: Vector3::zeros(),
            rates: Vector3::zeros(),
            velocity: Vector3::zeros(),
        },
        command: Vector3::new(0.1, -0.2, 0.3),
    };
    assert_eq!(
        slot.estimate(&input).unwrap(),
        built.estimate(&input).unwrap()
    );
    // A bad lag and a feature count that does not match are refused, naming the field.
    let err = slot
        .load(&features, true, -1.0, |axis, gp| {
            gp.load_parts(&parts(&models[axis]))
        })
        .unwrap_err();
    assert!(format!("{err}").contains("actuator_time_constant"), "{err}");
    let err = slot
        .load(&features[..1], true, 0.0, |axis, gp| {
            gp.load_parts(&parts(&models[axis]))
        })
        .unwrap_err();
    assert!(format!("{err}").contains("features"), "{err}");
}

#[test]
fn narrowed_runs_the_f32_estimator_on_rounded_inputs() {
    let features = [Feature::AxisCommand, Feature::Roll];
    let e32 = GpEstimator::new(
        [model::<f32>(0.0), model::<f32>(1.0), model::<f32>(-1.0)],
        &features,
        true,
    )
    .unwrap();
    let e64 = GpEstimator::new(
        [model::<f64>(0.0), model::<f64>(1.0), model::<f64>(-1.0)],
        &features,
        true,
    )
    .unwrap();
    let mut narrowed = Narrowed::new(e32.clone());
    // Inputs that are not f32 numbers: the f32 estimator must see them rounded to nearest.
    let input = EstimatorInput {
        time: 0.1,
        measurement: Measurement {
            euler: Vector3::new(0.1 + 1e-12, 0.0, 0.0),
            rates: Vector3::zeros(),
            velocity: Vector3::zeros(),
        },
        command: Vector3::new(0.1, -0.2, 1.0 / 3.0),
    };
    let input32 = EstimatorInput {
        time: 0.1_f32,
        measurement: Measurement {
            euler: Vector3::new(0.1_f32, 0.0, 0.0),
            rates: Vector3::zeros(),
            velocity: Vector3::zeros(),
        },
        command: Vector3::new(0.1_f32, -0.2, 1.0 / 3.0),
    };
    let got = narrowed.estimate(&input).unwrap();
    let want = e32.estimate(&input32).unwrap();
    for i in 0..3 {
        assert_eq!(got.mean[i], f64::from(want.mean[i]));
        assert_eq!(got.variance[i], f64::from(want.variance[i]));
    }
    // And the f32 estimate is the f64 one to f32 accuracy (|μ| ≤ 3 here; the models differ
    // by their f32 fits, so allow the fit's relative 1e-4).
    let full = e64.estimate(&input).unwrap();
    assert!(
        (got.mean - full.mean).amax() < 1e-3,
        "{} vs {}",
        got.mean,
        full.mean
    );
    narrowed
        .update(&input, &got, &Vector3::new(1.0, 2.0, 3.0), 1e-3)
        .unwrap();
    assert!(
        narrowed
            .update(&input, &got, &Vector3::new(f64::NAN, 0.0, 0.0), 1e-3)
            .is_err()
    );
}
