//! Disturbance estimators against closed forms.

use nalgebra::Vector3;
use uam_core::environment::Constant;
use uam_core::estimation::{
    DisturbanceEstimator, DisturbanceObserver, EstimatorInput, Feature, GpEstimator, IndiEstimator,
    Narrowed, NoEstimate,
};
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation};
use uam_core::sim::{ClosedLoop, FlightPlan, StepCommand};
use uam_core::vehicle::Exogenous;
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Measurement, NUM_ROTORS, Plant, PlantState,
    VehicleParams,
};

fn input(t: f64, rates: Vector3<f64>) -> EstimatorInput<f64> {
    EstimatorInput {
        time: t,
        measurement: Measurement {
            euler: Vector3::zeros(),
            rates,
            velocity: Vector3::zeros(),
        },
        command: Vector3::zeros(),
    }
}

#[test]
fn observer_follows_first_order_lag_of_a_step_disturbance() {
    // Rotors off, a step disturbance on p only (so ω × Iω = 0 and ω = d t exactly):
    // d̂(t) must be L/(s + L) d, i.e. d (1 − e^{−L t}), at every sample.
    let params = VehicleParams::<f64>::paper();
    let plant = Plant::new(params, [false; NUM_ROTORS]).unwrap();
    let gain = 10.0;
    let mut obs = DisturbanceObserver::new(&params, Vector3::repeat(gain)).unwrap();
    let d = Vector3::new(0.8, 0.0, 0.0);
    let dt = 1e-3;
    let mut state = PlantState::at_rest(0.0);
    let mut worst = 0.0_f64;
    for k in 0..2000 {
        let t = k as f64 * dt;
        let inp = input(t, state.rates);
        let est = obs.estimate(&inp).unwrap().mean;
        let expected = d * (1.0 - (-gain * t).exp());
        worst = worst.max((est - expected).norm());
        obs.update(&inp, &obs.estimate(&inp).unwrap(), &Vector3::zeros(), dt)
            .unwrap();
        plant
            .step(
                &mut state,
                &[0.0; NUM_ROTORS],
                &Exogenous::angular_acceleration(d),
                dt,
            )
            .unwrap();
    }
    assert!(worst < 1e-9 * d.norm(), "worst deviation {worst}");
}

#[test]
fn observer_with_gyroscopic_coupling_still_converges_to_d() {
    // All three axes disturbed: the observer models ω × Iω and converges to d.
    let params = VehicleParams::<f64>::paper();
    let plant = Plant::new(params, [false; NUM_ROTORS]).unwrap();
    let mut obs = DisturbanceObserver::new(&params, Vector3::repeat(20.0)).unwrap();
    let d = Vector3::new(0.3, -0.2, 0.1);
    let mut state = PlantState::at_rest(0.0);
    let mut est = Vector3::zeros();
    for k in 0..1000 {
        let inp = input(k as f64 * 1e-3, state.rates);
        est = obs.estimate(&inp).unwrap().mean;
        obs.update(&inp, &obs.estimate(&inp).unwrap(), &Vector3::zeros(), 1e-3)
            .unwrap();
        plant
            .step(
                &mut state,
                &[0.0; NUM_ROTORS],
                &Exogenous::angular_acceleration(d),
                1e-3,
            )
            .unwrap();
    }
    // The backward difference of ω̇ over a step where ω changes by ~d Δt leaves an
    // error of order |ω| |d| Δt · max(I)/min(I).
    assert!((est - d).norm() < 1e-3 * d.norm(), "{est} vs {d}");
}

fn case1(estimator: &mut dyn DisturbanceEstimator<f64>, inertia_scale: f64) -> Vector3<f64> {
    let model = VehicleParams::<f64>::paper();
    let plant = Plant::new(
        model.with_inertia_scaled(inertia_scale),
        [false; NUM_ROTORS],
    )
    .unwrap();
    let ap = Autopilot::new(
        model,
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; 8],
    )
    .unwrap();
    let d = Vector3::new(50f64, 50.0, 0.0).map(f64::to_radians);
    let cl = ClosedLoop::new(plant, ap, 1e-3, 1).unwrap();
    let steps = [StepCommand {
        time: 0.0,
        euler: Vector3::new(10f64, 10.0, 0.0).map(f64::to_radians),
    }];
    let mut state = cl.hover_state();
    cl.run(
        &mut state,
        &FlightPlan::commands(&steps),
        10_000,
        &mut Constant::new(d).unwrap(),
        estimator,
        |_| {},
    )
    .unwrap();
    state.euler().map(f64::to_degrees)
}

#[test]
fn observer_removes_the_case1_bias_with_and_without_inertia_error() {
    let model = VehicleParams::<f64>::paper();
    for scale in [1.0, 1.3, 0.7] {
        let mut obs = DisturbanceObserver::new(&model, Vector3::repeat(10.0)).unwrap();
        let e = case1(&mut obs, scale);
        assert!(
            (e - Vector3::new(10.0, 10.0, 0.0)).amax() < 1e-3,
            "scale {scale}: {e}"
        );
    }
    // ... where the baseline keeps its bias.
    let e = case1(&mut NoEstimate, 1.0);
    assert!((e.x - 12.5).abs() < 0.1);
}

#[test]
fn indi_removes_a_constant_disturbance_with_and_without_inertia_error() {
    let model = VehicleParams::<f64>::paper();
    for scale in [1.0, 1.3, 0.7] {
        let mut indi = IndiEstimator::new(&model, 20.0, 1e-3).unwrap();
        let e = case1(&mut indi, scale);
        assert!(
            (e - Vector3::new(10.0, 10.0, 0.0)).amax() < 1e-6,
            "scale {scale}: {e}"
        );
    }
    // In f32, as a single-precision flight computer would run it.
    let model32 = VehicleParams::<f32>::paper();
    let mut indi32 = Narrowed::new(IndiEstimator::new(&model32, 20.0f32, 1e-3).unwrap());
    let e = case1(&mut indi32, 1.0);
    assert!(
        (e - Vector3::new(10.0, 10.0, 0.0)).amax() < 1e-3,
        "f32: {e}"
    );
}

#[test]
fn gp_estimator_feeds_each_axis_its_own_features() {
    // A GP trained on y = 2 φ_c (the axis command) over a grid must predict 2 φ_c for the
    // roll axis, and its pitch model sees the pitch command.
    const N: usize = 9;
    let mut x = [[0.0; 1]; N];
    let mut y = [0.0; N];
    for i in 0..N {
        x[i][0] = -0.4 + 0.1 * i as f64;
        y[i] = 2.0 * x[i][0];
    }
    let hyper = Hyperparameters {
        kernel: Kernel::Isotropic { length_scale: 2.0 },
        signal_variance: 1.0,
        noise_variance: 1e-10,
    };
    let gp = GaussianProcess::<f64, N, 1>::fit(
        &x,
        &y,
        hyper,
        Normalisation::standardise(&x, &y).unwrap(),
    )
    .unwrap();
    let est = GpEstimator::new([gp.clone(), gp.clone(), gp], &[Feature::AxisCommand], true)
        .expect("features");
    let inp = EstimatorInput {
        time: 0.0,
        measurement: Measurement {
            euler: Vector3::zeros(),
            rates: Vector3::zeros(),
            velocity: Vector3::zeros(),
        },
        command: Vector3::new(0.15, -0.25, 0.05),
    };
    let out = est.estimate(&inp).unwrap();
    assert!((out.mean - inp.command * 2.0).amax() < 1e-4, "{}", out.mean);
    assert!(out.variance.iter().all(|&v| (0.0..1e-4).contains(&v)));
    let mut bad = inp;
    bad.command.y = f64::NAN;
    assert!(est.estimate(&bad).is_err());
}

#[test]
fn observer_estimate_has_no_side_effect_and_update_integrates() {
    let params = VehicleParams::<f64>::paper();
    let mut obs = DisturbanceObserver::new(&params, Vector3::repeat(10.0)).unwrap();
    let a = input(0.0, Vector3::zeros());
    obs.update(&a, &obs.estimate(&a).unwrap(), &Vector3::zeros(), 1e-3)
        .unwrap();
    let b = input(1e-3, Vector3::new(1e-3, 0.0, 0.0));
    let first = obs.estimate(&b).unwrap();
    assert_eq!(
        obs.estimate(&b).unwrap(),
        first,
        "estimate twice in one tick"
    );
    // ω̇ = 1 rad/s² on p with no moment: d̂ = (1 − e^{−L Δt}) · 1 after one step.
    let expected = 1.0 - (-10.0f64 * 1e-3).exp();
    assert!((first.mean.x - expected).abs() < 1e-12, "{}", first.mean.x);
    obs.update(&b, &obs.estimate(&b).unwrap(), &Vector3::zeros(), 1e-3)
        .unwrap();
    // The next tick starts from the integrated d̂.
    let c = input(2e-3, Vector3::new(1e-3, 0.0, 0.0));
    assert!((obs.estimate(&c).unwrap().mean.x - expected * (-10.0f64 * 1e-3).exp()).abs() < 1e-12);
}
