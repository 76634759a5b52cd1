//! The sliding-window GP (append by a Cholesky row, remove by a rank-one update) against
//! a from-scratch fit of the same points, and the hybrid GP + observer estimator against
//! the observer's closed form.

use nalgebra::{SVector, Vector3};
use proptest::prelude::*;
use uam_core::Measurement;
use uam_core::estimation::{
    DisturbanceEstimator, DisturbanceObserver, EstimatorInput, Feature, GpEstimator,
    HybridEstimator, IndiEstimator, LearningConfig, Removal,
};
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation, VarianceKind};
use uam_core::{Error, Problem, Real, VehicleParams};

const D: usize = 7;

/// A deterministic stream of points in [-1, 1)^7 with a smooth target.
struct Stream(u64);

impl Stream {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn point(&mut self) -> ([f64; D], f64) {
        let x: [f64; D] = core::array::from_fn(|_| self.uniform());
        let y = (2.0 * x[0] + x[3]).sin() + 0.3 * x[6] + 0.05 * self.uniform();
        (x, y)
    }
}

fn cv<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

fn hyper<T: Real>() -> Hyperparameters<T, D> {
    Hyperparameters {
        kernel: Kernel::Ard {
            length_scales: SVector::from_fn(|k, _| cv(0.8 + 0.2 * k as f64)),
        },
        signal_variance: cv(1.0),
        noise_variance: cv(1e-2),
    }
}

fn norm<T: Real>() -> Normalisation<T, D> {
    Normalisation {
        input_offset: SVector::repeat(cv(0.1)),
        input_scale: SVector::repeat(cv(0.6)),
        output_offset: cv(0.2),
        output_scale: cv(0.9),
    }
}

fn raw<T: Real>(x: &[f64; D]) -> SVector<T, D> {
    SVector::from_fn(|k, _| cv(x[k]))
}

/// Largest |L_ij − L'_ij| over the factor relative to the largest |L_ij|, and the same
/// for α.
fn factor_difference<T: Real, const C1: usize, const C2: usize>(
    a: &GaussianProcess<T, C1, D>,
    b: &GaussianProcess<T, C2, D>,
) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    let n = a.len();
    let wide = |v: T| -> f64 { nalgebra::try_convert(v).unwrap() };
    let (mut dl, mut ml) = (0.0f64, 0.0f64);
    for i in 0..n {
        for j in 0..=i {
            dl = dl.max(wide(a.cholesky_entry(i, j) - b.cholesky_entry(i, j)).abs());
            ml = ml.max(wide(b.cholesky_entry(i, j)).abs());
        }
    }
    let (mut da, mut ma) = (0.0f64, 0.0f64);
    for (&x, &y) in a.alpha().iter().zip(b.alpha()) {
        da = da.max(wide(x - y).abs());
        ma = ma.max(wide(y).abs());
    }
    (dl / ml, da / ma)
}

fn refit<T: Real, const CAP: usize>(points: &[([f64; D], f64)]) -> GaussianProcess<T, CAP, D> {
    let x: Vec<[T; D]> = points
        .iter()
        .map(|(x, _)| core::array::from_fn(|k| cv(x[k])))
        .collect();
    let y: Vec<T> = points.iter().map(|&(_, y)| cv(y)).collect();
    GaussianProcess::fit(&x, &y, hyper(), norm()).expect("fit")
}

#[test]
fn appending_point_by_point_matches_a_fit_of_the_same_points() {
    let mut s = Stream(1);
    let points: Vec<_> = (0..50).map(|_| s.point()).collect();
    let mut gp = refit::<f64, 64>(&points[..1]);
    for (i, (x, y)) in points.iter().enumerate().skip(1) {
        gp.append(&raw(x), *y).expect("append");
        assert_eq!(gp.len(), i + 1);
    }
    let fitted = refit::<f64, 64>(&points);
    let (dl, da) = factor_difference(&gp, &fitted);
    assert!(dl < 1e-13 && da < 1e-11, "factor {dl:e}, alpha {da:e}");
    let q = raw(&Stream(9).point().0);
    let (m1, v1) = gp.mean_and_variance(&q, VarianceKind::Latent);
    let (m2, v2) = fitted.mean_and_variance(&q, VarianceKind::Latent);
    assert!((m1 - m2).abs() < 1e-12 && (v1 - v2).abs() < 1e-12);
}

#[test]
fn removing_any_point_matches_a_fit_of_the_others() {
    let mut s = Stream(2);
    let points: Vec<_> = (0..30).map(|_| s.point()).collect();
    for index in [0, 1, 7, 15, 28, 29] {
        let mut gp = refit::<f64, 32>(&points);
        gp.remove(index).expect("remove");
        let mut rest = points.clone();
        rest.remove(index);
        let (dl, da) = factor_difference(&gp, &refit::<f64, 32>(&rest));
        assert!(dl < 1e-13 && da < 1e-11, "index {index}: {dl:e}, {da:e}");
        // Everything outside the n × n triangle is zero again.
        for j in 0..32 {
            assert_eq!(gp.cholesky_entry(29, j), 0.0);
            assert_eq!(gp.cholesky_entry(j, 29), 0.0);
        }
    }
}

/// 10⁶ window slides (append one, remove the oldest) at n = 50, D = 7: the factor and α
/// stay within 1e-8 (f64) of a from-scratch Cholesky of the same 50 points. f32 is held
/// to 2e-5 relative (measured 6e-7 for the factor and 2.5e-6 for α); float32 has 6e-8 unit roundoff and the
/// kernel matrix's condition number is in the thousands with σ_n² = 0.01.
fn slides<T: Real>(count: usize, bound: f64) -> (f64, f64) {
    let mut s = Stream(3);
    let mut window: std::collections::VecDeque<_> = (0..50).map(|_| s.point()).collect();
    let points: Vec<_> = window.iter().copied().collect();
    let mut gp = refit::<T, 51>(&points);
    let mut worst = (0.0f64, 0.0f64);
    for k in 1..=count {
        let (x, y) = s.point();
        gp.slide(&raw(&x), cv(y), 0).expect("slide");
        window.pop_front();
        window.push_back((x, y));
        if k % (count / 10) == 0 {
            let points: Vec<_> = window.iter().copied().collect();
            let (dl, da) = factor_difference(&gp, &refit::<T, 51>(&points));
            worst = (worst.0.max(dl), worst.1.max(da));
            assert!(dl < bound && da < bound, "after {k} slides: {dl:e}, {da:e}");
        }
    }
    worst
}

#[test]
fn a_million_slides_keep_the_factor_of_a_fresh_cholesky_f64() {
    let worst = slides::<f64>(1_000_000, 1e-8);
    println!(
        "f64 after 1e6 slides: factor {:.1e}, alpha {:.1e}",
        worst.0, worst.1
    );
}

#[test]
fn a_million_slides_keep_the_factor_of_a_fresh_cholesky_f32() {
    let worst = slides::<f32>(1_000_000, 2e-5);
    println!(
        "f32 after 1e6 slides: factor {:.1e}, alpha {:.1e}",
        worst.0, worst.1
    );
}

#[test]
fn refused_operations_leave_the_model_unchanged() {
    let mut s = Stream(4);
    let points: Vec<_> = (0..8).map(|_| s.point()).collect();
    let full = refit::<f64, 8>(&points);
    let mut gp = full.clone();
    let inv = |field, problem| Error::Invalid { field, problem };
    let (x, y) = s.point();
    assert_eq!(
        gp.append(&raw(&x), y).err(),
        Some(inv("points", Problem::WrongSize))
    );
    assert!(gp == full);
    let mut gp = refit::<f64, 9>(&points);
    let before = gp.clone();
    let mut nan = raw::<f64>(&x);
    nan[2] = f64::NAN;
    assert_eq!(gp.append(&nan, y).err(), Some(inv("x", Problem::NotFinite)));
    assert_eq!(
        gp.append(&raw(&x), f64::INFINITY).err(),
        Some(inv("y", Problem::NotFinite))
    );
    assert_eq!(gp.remove(8).err(), Some(inv("index", Problem::OutOfRange)));
    assert!(gp == before);
    // Noise-free and jitter-free: a duplicated point makes K_y singular; refused.
    let exact = Hyperparameters {
        noise_variance: 0.0,
        ..hyper::<f64>()
    };
    let xs: Vec<[f64; D]> = points.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.1).collect();
    let mut gp = GaussianProcess::<f64, 9, D>::fit(&xs, &ys, exact, norm()).unwrap();
    assert_eq!(gp.jitter(), 0.0);
    let before = gp.clone();
    assert_eq!(
        gp.append(&raw(&points[3].0), 0.5).err(),
        Some(inv("x", Problem::NotPositiveDefinite))
    );
    assert!(gp == before);
}

#[test]
fn most_correlated_is_the_nearest_point_in_the_kernel_metric() {
    let mut s = Stream(5);
    let points: Vec<_> = (0..20).map(|_| s.point()).collect();
    let gp = refit::<f64, 20>(&points);
    for (i, (x, _)) in points.iter().enumerate() {
        assert_eq!(gp.most_correlated(&raw(x)), i);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Any sequence of appends and removals gives the model a fit of the surviving points
    /// gives.
    #[test]
    fn any_append_remove_sequence_matches_a_fit(
        ops in proptest::collection::vec((any::<bool>(), 0usize..40), 1..60),
        seed in 0u64..1000,
    ) {
        let mut s = Stream(seed);
        let mut points: Vec<_> = (0..3).map(|_| s.point()).collect();
        let mut gp = refit::<f64, 40>(&points);
        for (append, index) in ops {
            if append && points.len() < 40 {
                let p = s.point();
                gp.append(&raw(&p.0), p.1).unwrap();
                points.push(p);
            } else if points.len() > 1 {
                let i = index % points.len();
                gp.remove(i).unwrap();
                points.remove(i);
            }
        }
        let (dl, da) = factor_difference(&gp, &refit::<f64, 40>(&points));
        prop_assert!(dl < 1e-12 && da < 1e-10, "{} {}", dl, da);
    }
}

// ---------------------------------------------------------------- hybrid estimator

fn input(t: f64, rates: Vector3<f64>, command: f64) -> EstimatorInput<f64> {
    EstimatorInput {
        time: t,
        measurement: Measurement {
            euler: Vector3::zeros(),
            rates,
            velocity: Vector3::zeros(),
        },
        command: Vector3::repeat(command),
    }
}

/// One GP per axis on the axis command alone, trained on `value` at commands in
/// [−0.2, 0.2].
fn constant_gp(value: f64) -> GpEstimator<f64, 64, 1> {
    let x: Vec<[f64; 1]> = (0..9).map(|i| [-0.2 + 0.05 * i as f64]).collect();
    let y = vec![value; 9];
    let h = Hyperparameters {
        kernel: Kernel::Isotropic { length_scale: 0.1 },
        signal_variance: 1.0,
        noise_variance: 1e-4,
    };
    // Normalised by hand: the output scale sets the prior variance the weight refers to.
    let n = Normalisation {
        input_offset: SVector::zeros(),
        input_scale: SVector::repeat(1.0),
        output_offset: 0.0,
        output_scale: 1.0,
    };
    let gp = GaussianProcess::fit(&x, &y, h, n).unwrap();
    GpEstimator::new([gp.clone(), gp.clone(), gp], &[Feature::AxisCommand], true).unwrap()
}

/// Rotors off, rates integrating a constant disturbance d: ω = d t.
fn fly<E: DisturbanceEstimator<f64>>(est: &mut E, d: f64, command: f64, steps: usize) -> Vec<f64> {
    let dt = 1e-3;
    let mut out = Vec::new();
    for k in 0..steps {
        let t = k as f64 * dt;
        let inp = input(t, Vector3::new(d * t, 0.0, 0.0), command);
        out.push(est.estimate(&inp).unwrap().mean.x);
        est.update(&inp, &est.estimate(&inp).unwrap(), &Vector3::zeros(), dt)
            .unwrap();
    }
    out
}

#[test]
fn hybrid_is_the_observer_far_from_the_data_and_exact_where_the_gp_is() {
    let params = VehicleParams::<f64>::paper();
    let observer = || DisturbanceObserver::new(&params, Vector3::repeat(30.0)).unwrap();
    // Far from the data (command 5 rad, the GP's variance is its prior): w = 0, and the
    // hybrid is the observer, d̂ = d (1 − e^{−L t}) a step late.
    let mut hybrid = HybridEstimator::new(constant_gp(0.7), observer(), None).unwrap();
    let h = fly(&mut hybrid, 0.7, 5.0, 300);
    let o = fly(&mut observer(), 0.7, 5.0, 300);
    for (a, b) in h.iter().zip(&o) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    // Where the GP knows d exactly, the estimate is d from the first step and the
    // observer's residual stays near zero.
    let mut hybrid = HybridEstimator::new(constant_gp(0.7), observer(), None).unwrap();
    let h = fly(&mut hybrid, 0.7, 0.05, 300);
    for v in &h {
        assert!((v - 0.7).abs() < 2e-3, "{v}");
    }
}

#[test]
fn online_learning_takes_over_a_changed_disturbance_without_a_bump() {
    let params = VehicleParams::<f64>::paper();
    let learning = LearningConfig {
        window: 20,
        error_threshold: 0.01,
        variance_threshold: f64::MAX,
        min_interval: 0.01,
        max_rate: f64::MAX,
        removal: Removal::Nearest,
        max_age: f64::MAX,
    };
    // Predicting every step, and with the feed-forward held over 10 steps (issue 19): an
    // insertion's change of the feed-forward goes to the held value as the residual gives
    // it up, so the estimate moves no more than with a prediction every step.
    for interval in [1, 10] {
        let observer = DisturbanceObserver::new(&params, Vector3::repeat(30.0)).unwrap();
        // Trained on d = 0.2; the vehicle meets d = 0.9.
        let gp = constant_gp(0.2)
            .with_prediction_interval(interval, 1)
            .unwrap();
        let mut online = HybridEstimator::new(gp, observer, Some(learning)).unwrap();
        let h = fly(&mut online, 0.9, 0.05, 2000);
        // Converges to the new d, and never jumps by more than the observer's own step.
        assert!((h[1999] - 0.9).abs() < 1e-3, "{interval}: {}", h[1999]);
        let blend = 1.0 - (-30.0f64 * 1e-3).exp();
        for w in h.windows(2).skip(2) {
            assert!(
                (w[1] - w[0]).abs() <= blend * 0.7 + 1e-9,
                "{interval}: {} -> {}",
                w[0],
                w[1]
            );
        }
        let stats = online.learning_stats();
        assert!(stats.inserted[0] > 0 && stats.refused[0] == 0);
        // The GP now holds the new disturbance: alone, it predicts 0.9.
        let x = SVector::<f64, 1>::new(0.05);
        assert!((online.models()[0].mean(&x) - 0.9).abs() < 0.02);
        assert!(online.models()[0].len() <= 20);
    }
}

/// A learner that forgets: the points it learnt in flight leave its window once older than
/// `max_age`, also while it does not learn (here the rates grow past `max_rate` after
/// 0.055 s, d = 0.9 rad/s² integrating), its own points stay, and the model it comes
/// back to predicts what those points say. Without forgetting the learnt points stay.
#[test]
fn a_learner_forgets_what_it_learnt_once_older_than_max_age() {
    let params = VehicleParams::<f64>::paper();
    let own = constant_gp(0.2);
    let held = own.models()[0].len();
    let x = SVector::<f64, 1>::new(0.05);
    let reference = own.models()[0].mean(&x);
    let config = |max_age| LearningConfig {
        window: 20,
        error_threshold: 0.01,
        variance_threshold: f64::MAX,
        min_interval: 0.01,
        max_rate: 0.05,
        removal: Removal::Nearest,
        max_age,
    };
    let dt = 1e-3;
    let mut ends = Vec::new();
    for max_age in [0.1, f64::MAX] {
        let observer = DisturbanceObserver::new(&params, Vector3::repeat(30.0)).unwrap();
        let mut online =
            HybridEstimator::new(own.clone(), observer, Some(config(max_age))).unwrap();
        let mut previous: Option<f64> = None;
        for k in 0..400 {
            let t = k as f64 * dt;
            let inp = input(t, Vector3::new(0.9 * t, 0.0, 0.0), 0.05);
            let estimate = online.estimate(&inp).unwrap();
            // Forgetting hands over without a bump too: the estimate moves by no more than
            // the observer's own step.
            if let Some(p) = previous {
                let blend = 1.0 - (-30.0f64 * dt).exp();
                assert!(
                    (estimate.mean.x - p).abs() <= blend * 0.7 + 1e-9,
                    "step {k}"
                );
            }
            previous = Some(estimate.mean.x);
            online
                .update(&inp, &estimate, &Vector3::zeros(), dt)
                .unwrap();
            let s = online.learning_stats();
            // What the window holds is its own points and what it learnt and kept.
            let learnt = s.inserted[0] - s.removed[0] - s.forgotten[0];
            assert_eq!(online.models()[0].len(), held + learnt as usize, "step {k}");
            // At most one point per check, and forgotten one check after max_age at the
            // latest: never more than max_age / min_interval + 2 learnt points.
            assert!(learnt <= 12, "step {k}: {learnt}");
        }
        let s = online.learning_stats();
        assert!(
            s.inserted[0] >= 3 && s.removed[0] == 0 && s.refused[0] == 0,
            "{s:?}"
        );
        ends.push((s, online.models()[0].len(), online.models()[0].mean(&x)));
    }
    let (forgetting, kept) = (ends[0], ends[1]);
    assert_eq!(forgetting.0.forgotten[0], forgetting.0.inserted[0]);
    assert_eq!(forgetting.1, held);
    assert!(
        (forgetting.2 - reference).abs() < 1e-9,
        "{} vs {reference}",
        forgetting.2
    );
    assert_eq!(kept.0.forgotten[0], 0);
    assert_eq!(kept.1, held + kept.0.inserted[0] as usize);
    assert!((kept.2 - reference).abs() > 0.1, "{}", kept.2);
}

#[test]
fn learning_configurations_are_validated() {
    let params = VehicleParams::<f64>::paper();
    let observer = DisturbanceObserver::new(&params, Vector3::repeat(30.0)).unwrap();
    let good = LearningConfig {
        window: 20,
        error_threshold: 0.01,
        variance_threshold: 0.1,
        min_interval: 0.01,
        max_rate: f64::MAX,
        removal: Removal::Oldest,
        max_age: f64::MAX,
    };
    let inv = |field, problem| Error::Invalid { field, problem };
    let cases = [
        (
            LearningConfig { window: 0, ..good },
            inv("window", Problem::OutOfRange),
        ),
        (
            LearningConfig { window: 64, ..good },
            inv("window", Problem::OutOfRange),
        ),
        (
            LearningConfig { window: 5, ..good },
            inv("window", Problem::WrongSize),
        ),
        (
            LearningConfig {
                error_threshold: f64::NAN,
                ..good
            },
            inv("error_threshold", Problem::NotFinite),
        ),
        (
            LearningConfig {
                variance_threshold: -1.0,
                ..good
            },
            inv("variance_threshold", Problem::Negative),
        ),
        (
            LearningConfig {
                min_interval: -1e-3,
                ..good
            },
            inv("min_interval", Problem::Negative),
        ),
        (
            LearningConfig {
                max_age: 0.0,
                ..good
            },
            inv("max_age", Problem::NotPositive),
        ),
        (
            LearningConfig {
                max_age: f64::NAN,
                ..good
            },
            inv("max_age", Problem::NotFinite),
        ),
    ];
    for (config, error) in cases {
        let got = HybridEstimator::new(constant_gp(0.2), observer, Some(config)).err();
        assert_eq!(got, Some(error));
    }
    assert_eq!(
        GpEstimator::new(
            core::array::from_fn(|_| constant_gp(0.1).models()[0].clone()),
            &[Feature::AxisCommand, Feature::Roll],
            true
        )
        .err(),
        Some(inv("features", Problem::WrongSize))
    );
}

/// Two close points with opposite targets: with little noise the GP's interpolant
/// overshoots both beyond them.
fn overshooting_gp() -> GpEstimator<f64, 64, 1> {
    let x = [[0.0], [0.02]];
    let y = [1.0, -1.0];
    let h = Hyperparameters {
        kernel: Kernel::Isotropic { length_scale: 0.1 },
        signal_variance: 1.0,
        noise_variance: 1e-8,
    };
    let gp = GaussianProcess::fit(&x, &y, h, Normalisation::identity()).unwrap();
    GpEstimator::new([gp.clone(), gp.clone(), gp], &[Feature::AxisCommand], true).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Learning in flight from whatever the rates do (here: noise up to ±amplitude rad/s
    /// per step, so the observer's targets swing hard), the feed-forward never leaves the
    /// range of the targets the models hold (and their prior mean): the learner's bound.
    #[test]
    fn the_learnt_feed_forward_stays_within_its_targets(
        seed in 0u64..1000,
        amplitude in 1e-4f64..1e-1,
        command in -0.3f64..0.3,
    ) {
        let params = VehicleParams::<f64>::paper();
        let learning = LearningConfig {
            window: 30,
            error_threshold: 0.0,
            variance_threshold: f64::MAX,
            min_interval: 0.0,
            max_rate: f64::MAX,
            removal: Removal::Nearest,
            max_age: f64::MAX,
        };
        let observer = DisturbanceObserver::new(&params, Vector3::repeat(30.0)).unwrap();
        let mut online = HybridEstimator::new(overshooting_gp(), observer, Some(learning)).unwrap();
        let mut s = Stream(seed);
        let dt = 1e-3;
        for k in 0..400 {
            let noise = Vector3::from_fn(|_, _| amplitude * (2.0 * s.uniform() - 1.0));
            let c = command + 0.05 * (2.0 * s.uniform() - 1.0);
            let inp = input(k as f64 * dt, noise, c);
            let e = online.estimate(&inp).unwrap();
            let (ff, _) = online.feed_forward(&inp).unwrap();
            for axis in 0..3 {
                let model = &online.models()[axis];
                let (lo, hi) = model.target_range().unwrap();
                let m0 = model.normalisation().output_offset;
                prop_assert!(ff[axis] >= lo.min(m0) && ff[axis] <= hi.max(m0), "{} not in [{}, {}]", ff[axis], lo, hi);
            }
            online.update(&inp, &e, &Vector3::zeros(), dt).unwrap();
        }
    }
}

#[test]
fn without_the_bound_the_overshooting_gp_leaves_its_targets() {
    // The case the bound is for: the offline hybrid (no learning) feeds the interpolant's
    // overshoot forward, beyond both targets; the learner clamps it to them.
    let params = VehicleParams::<f64>::paper();
    let observer = || DisturbanceObserver::new(&params, Vector3::repeat(30.0)).unwrap();
    let learning = LearningConfig {
        window: 30,
        error_threshold: f64::MAX,
        variance_threshold: f64::MAX,
        min_interval: 0.0,
        max_rate: f64::MAX,
        removal: Removal::Nearest,
        max_age: f64::MAX,
    };
    let free = HybridEstimator::new(overshooting_gp(), observer(), None).unwrap();
    let bounded = HybridEstimator::new(overshooting_gp(), observer(), Some(learning)).unwrap();
    let at = input(0.0, Vector3::zeros(), -0.03);
    let f = free.feed_forward(&at).unwrap().0.x;
    assert!(f > 1.0, "the interpolant should overshoot: {f}");
    assert_eq!(bounded.feed_forward(&at).unwrap().0.x, 1.0);
}

// ------------------------------------------------------ hybrid with INDI as the residual

fn indi() -> IndiEstimator<f64> {
    IndiEstimator::new(&VehicleParams::<f64>::paper(), 50.0, 1e-3).unwrap()
}

#[test]
fn hybrid_with_indi_is_indi_far_from_the_data_and_exact_where_the_gp_is() {
    // Far from the data the weight is 0 and the hybrid is INDI alone (here, rotors off and
    // ω = d t, INDI's y is d exactly: d̂ = d from the second step on).
    let mut hybrid: HybridEstimator<f64, 64, 1, IndiEstimator<f64>> =
        HybridEstimator::new(constant_gp(0.7), indi(), None).unwrap();
    let h = fly(&mut hybrid, 0.7, 5.0, 300);
    let alone = fly(&mut indi(), 0.7, 5.0, 300);
    for (a, b) in h.iter().zip(&alone) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    assert_eq!(alone[0], 0.0);
    assert!((alone[1] - 0.7).abs() < 1e-9);
    // Where the GP knows d, the estimate is d from the first step, and INDI's residual
    // stays at what the GP gets wrong.
    let mut hybrid: HybridEstimator<f64, 64, 1, IndiEstimator<f64>> =
        HybridEstimator::new(constant_gp(0.7), indi(), None).unwrap();
    let h = fly(&mut hybrid, 0.7, 0.05, 300);
    for v in &h {
        assert!((v - 0.7).abs() < 2e-3, "{v}");
    }
}

#[test]
fn learning_beside_indi_hands_over_without_a_bump() {
    // Trained on d = 0.2, the vehicle meets d = 0.9. INDI has it exactly from the second
    // step; every point learnt moves the GP's part and INDI gives up the same amount (the
    // filter's history shifted), so the estimate stays at 0.9 while the GP learns it.
    let learning = LearningConfig {
        window: 20,
        error_threshold: 0.01,
        variance_threshold: f64::MAX,
        min_interval: 0.01,
        max_rate: f64::MAX,
        removal: Removal::Nearest,
        max_age: f64::MAX,
    };
    let mut online: HybridEstimator<f64, 64, 1, IndiEstimator<f64>> =
        HybridEstimator::new(constant_gp(0.2), indi(), Some(learning)).unwrap();
    let h = fly(&mut online, 0.9, 0.05, 2000);
    for (k, v) in h.iter().enumerate().skip(1) {
        assert!((v - 0.9).abs() < 1e-9, "step {k}: {v}");
    }
    assert!(online.learning_stats().inserted[0] > 0);
    let x = SVector::<f64, 1>::new(0.05);
    assert!((online.models()[0].mean(&x) - 0.9).abs() < 0.02);
    let (ff, _) = online
        .feed_forward(&input(2.0, Vector3::zeros(), 0.05))
        .unwrap();
    assert!((ff.x - 0.9).abs() < 0.02, "the GP holds it: {}", ff.x);
}
