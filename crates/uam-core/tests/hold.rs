//! The GP's prediction held over k control steps (`GpEstimator::with_prediction_interval`),
//! its variance over more: every k-th step is the every-step prediction bit for bit (and
//! the variance at its own interval), the steps between repeat it,
//! and the held mean never strays from the fresh one by more than the derived bound
//! `GaussianProcess::mean_change_bound` (itself checked against the mean at random pairs
//! of points). Learning with a held feed-forward is tested beside learning without one,
//! in tests/window.rs.

use nalgebra::{SVector, Vector3};
use proptest::prelude::*;
use uam_core::Measurement;
use uam_core::estimation::{DisturbanceEstimator, EstimatorInput, GpEstimator, PAPER_FEATURES};
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation};
use uam_core::{Error, Problem};

const D: usize = 7;

/// A fitted model on `n` points of a smooth function in [-1, 1)^7 (a fixed stream).
fn model(n: usize, seed: u64, length: f64) -> GaussianProcess<f64, 64, D> {
    let mut s = seed;
    let mut uniform = move || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut x = Vec::new();
    let mut y = Vec::new();
    for _ in 0..n {
        let p: [f64; D] = core::array::from_fn(|_| uniform());
        y.push((2.0 * p[0] + p[3]).sin() + 0.3 * p[6] + 0.05 * uniform());
        x.push(p);
    }
    let h = Hyperparameters {
        kernel: Kernel::Ard {
            length_scales: SVector::from_fn(|k, _| length * (0.8 + 0.2 * k as f64)),
        },
        signal_variance: 1.3,
        noise_variance: 1e-3,
    };
    let norm = Normalisation::standardise(&x, &y).unwrap();
    GaussianProcess::fit(&x, &y, h, norm).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// |μ(x) − μ(y)| ≤ √(2/e) Σ|w_i| ‖z(x) − z(y)‖ at random pairs, near the data and far
    /// from it, for short and long length scales.
    #[test]
    fn the_mean_change_bound_holds(
        seed in 1u64..1000,
        n in 1usize..50,
        length in 0.05f64..3.0,
        x in proptest::array::uniform7(-3.0f64..3.0),
        step in proptest::array::uniform7(-0.5f64..0.5),
        scale in prop_oneof![Just(1e-6), Just(1e-3), Just(1.0)],
    ) {
        let gp = model(n, seed, length);
        let a = SVector::<f64, D>::from(x);
        let b = a + SVector::<f64, D>::from(step) * scale;
        let change = (gp.mean(&a) - gp.mean(&b)).abs();
        let bound = gp.mean_change_bound(&a, &b);
        // The bound's own rounding: a few ulps of Σ|w_i|.
        prop_assert!(change <= bound * (1.0 + 1e-12) + 1e-15, "{} > {}", change, bound);
        prop_assert!(gp.mean_change_bound(&a, &a) == 0.0);
    }
}

fn input(k: usize) -> EstimatorInput<f64> {
    // A smooth manoeuvre: every feature moves.
    let t = k as f64 * 1e-3;
    let s = (3.0 * t).sin();
    EstimatorInput {
        time: t,
        measurement: Measurement {
            euler: Vector3::new(0.3 * s, -0.2 * (2.0 * t).cos(), 0.1 * t),
            rates: Vector3::new(0.9 * (3.0 * t).cos(), 0.4 * (2.0 * t).sin(), 0.1),
            velocity: Vector3::new(2.0 * s, 1.0 - t, 0.5 * s * s),
        },
        command: Vector3::new(0.2 * s, 0.1, -0.3 * s),
    }
}

fn estimator(interval: u32, variance_interval: u32) -> GpEstimator<f64, 64, D> {
    GpEstimator::new(
        [model(50, 3, 1.0), model(50, 5, 0.7), model(50, 9, 1.5)],
        &PAPER_FEATURES,
        true,
    )
    .and_then(|e| e.with_prediction_interval(interval, variance_interval))
    .unwrap()
}

#[test]
fn a_held_prediction_is_the_last_fresh_one_within_its_bound() {
    // (prediction interval, variance interval): the variance is predicted every
    // max(both) steps when the larger is a multiple of the smaller.
    for (interval, variance_interval) in [(1u32, 1u32), (2, 1), (5, 1), (10, 1), (1, 10), (5, 50)] {
        let mut held = estimator(interval, variance_interval);
        let mut fresh = estimator(1, 1);
        assert_eq!(held.prediction_interval(), interval);
        assert_eq!(held.variance_interval(), variance_interval);
        let (mut kept, mut kept_at, mut kept_variance) = (None, 0, None);
        let mut largest = 0.0f64;
        for k in 0..2000 {
            let inp = input(k);
            let h = held.estimate(&inp).unwrap();
            let f = fresh.estimate(&inp).unwrap();
            if k % variance_interval.max(interval) as usize == 0 {
                // A variance step: the every-step estimator's, bit for bit.
                assert_eq!(h, f, "step {k}");
                kept_variance = Some(h.variance);
            } else {
                assert_eq!(Some(h.variance), kept_variance, "step {k}");
            }
            if k % interval as usize == 0 {
                // A prediction step: the every-step mean, bit for bit.
                assert_eq!(h.mean, f.mean, "step {k}");
                kept = Some(h.mean);
                kept_at = k;
            } else {
                assert_eq!(Some(h.mean), kept, "step {k}");
                for axis in 0..3 {
                    let x = held.inputs(&inp, axis);
                    let xh = held.inputs(&input(kept_at), axis);
                    let bound = held.models()[axis].mean_change_bound(&x, &xh);
                    let err = (h.mean[axis] - f.mean[axis]).abs();
                    assert!(
                        err <= bound * (1.0 + 1e-12),
                        "step {k} axis {axis}: {err} > {bound}"
                    );
                    largest = largest.max(err);
                }
            }
            let m = Vector3::new(10.0, -5.0, 2.0);
            held.update(&inp, &h, &m, 1e-3).unwrap();
            fresh.update(&inp, &f, &m, 1e-3).unwrap();
        }
        // The hold does change the estimate between predictions (the test sees it).
        assert_eq!(
            largest > 0.0,
            interval > 1,
            "interval {interval}: {largest}"
        );
        // Back to the start: the next step predicts afresh.
        held.reset();
        fresh.reset();
        let inp = input(7);
        assert_eq!(held.estimate(&inp).unwrap(), fresh.estimate(&inp).unwrap());
    }
}

#[test]
fn a_zero_prediction_interval_is_refused_by_name() {
    for (steps, field) in [
        ((0, 1), "prediction_interval"),
        ((1, 0), "variance_interval"),
    ] {
        assert_eq!(
            estimator(1, 1)
                .with_prediction_interval(steps.0, steps.1)
                .err(),
            Some(Error::Invalid {
                field,
                problem: Problem::OutOfRange
            })
        );
    }
}
