//! Gaussian-process prediction for one query point, N = 50 training points of dimension
//! D = 7 (the paper's model size), in f64 and f32, and one full autopilot step with the
//! GPR estimator (three such models). Targets in f64: `mean` ≤ 0.3 µs,
//! `mean_and_variance` ≤ 0.8 µs, `autopilot_step_gpr` ≤ 1.5 µs mean-only and ≤ 3 µs with
//! the variance.
//!
//! The models have a capacity `CAP` = 64 (and 256, to show that the cost follows the n = 50
//! points held, not the capacity). `window_slide` is one sliding-window step (append a
//! point, remove the oldest, α updated) at n = 50: target ≤ 5 µs in f64. The online step
//! (`autopilot_step_online_*`) is the hybrid estimator learning on three axes: ≤ 3 µs mean,
//! ≤ 20 µs when every axis inserts and removes a point.
//!
//! Run with `cargo bench -p uam-core --bench gp`.

use divan::{Bencher, black_box};
use nalgebra::{SVector, Vector3};
use uam_core::compensator::{OutputCheck, compensated_step};
use uam_core::estimation::{
    DisturbanceObserver, EstimatorInput, GpEstimator, HybridEstimator, LearningConfig,
    PAPER_FEATURES, Removal,
};
use uam_core::gp::{GaussianProcess, VarianceKind};
use uam_core::{AllocationMethod, Autopilot, AutopilotGains, Measurement, Real, VehicleParams};

mod common;
mod gp_model;
use common::uniform;
use gp_model::{D, N, cv, fit, model};

const CAP: usize = 64;
/// The control period of the compensated steps (s).
const DT: f64 = 1e-3;
/// The compensated steps as the simulator flies them.
const CHECK: OutputCheck = OutputCheck::Unchecked;

fn main() {
    divan::main();
}

#[divan::bench(types = [f64, f32])]
fn mean<T: Real>(bencher: Bencher) {
    let (gp, q) = model::<T, CAP>();
    bencher.bench_local(|| black_box(&gp).mean(black_box(&q)));
}

#[divan::bench(types = [f64, f32])]
fn mean_and_variance<T: Real>(bencher: Bencher) {
    let (gp, q) = model::<T, CAP>();
    bencher.bench_local(|| black_box(&gp).mean_and_variance(black_box(&q), VarianceKind::Latent));
}

/// The same 50 points in a model of capacity 256 (the Python bindings' capacity).
#[divan::bench]
fn mean_and_variance_capacity_256(bencher: Bencher) {
    let (gp, q) = model::<f64, 256>();
    bencher.bench_local(|| black_box(&gp).mean_and_variance(black_box(&q), VarianceKind::Latent));
}

/// One window slide at n = 50: append a new point, remove the oldest, α updated.
#[divan::bench(types = [f64, f32])]
fn window_slide<T: Real>(bencher: Bencher) {
    let (mut gp, _) = model::<T, 51>();
    let mut s = 11u64;
    let points: Vec<(SVector<T, D>, T)> = (0..1024)
        .map(|_| {
            let x = SVector::from_fn(|_, _| cv(uniform(&mut s)));
            (x, cv(0.5 * uniform(&mut s)))
        })
        .collect();
    let mut k = 0;
    bencher.bench_local(|| {
        let (x, y) = &points[k % points.len()];
        k += 1;
        black_box(&mut gp).slide(black_box(x), *y, 0)
    });
}

// ---------------------------------------------------------------- full control step

/// The three per-axis models of the paper's estimator, fitted to synthetic flight data
/// with the inputs of [`PAPER_FEATURES`] (u, v, w, φ, θ, ψ, the axis's command), and the
/// input of one control step inside that data's range.
fn gpr_step<T: Real>(
    with_variance: bool,
) -> (Autopilot<T>, GpEstimator<T, CAP, D>, EstimatorInput<T>) {
    let mut s = 7u64;
    // Ranges: u ±3 m/s, v and w ±1 m/s, roll and pitch ±0.3 rad, yaw ±1 rad, command ±0.3.
    let range = [3.0, 1.0, 1.0, 0.3, 0.3, 1.0, 0.3];
    let models: [GaussianProcess<T, CAP, D>; 3] = core::array::from_fn(|axis| {
        let x: [[f64; D]; N] =
            core::array::from_fn(|_| core::array::from_fn(|k| range[k] * uniform(&mut s)));
        let y: [f64; N] = core::array::from_fn(|i| {
            let r = &x[i];
            let a = axis as f64;
            0.5 * (r[0] + a * r[1]).sin() + 2.0 * r[3 + axis] - 1.5 * r[6] + 0.05 * uniform(&mut s)
        });
        fit(&x, &y)
    });
    let autopilot = match Autopilot::new(
        VehicleParams::paper(),
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; uam_core::NUM_ROTORS],
    ) {
        Ok(ap) => ap,
        Err(e) => panic!("autopilot: {e}"),
    };
    let input = EstimatorInput {
        time: cv(1.0),
        measurement: Measurement {
            euler: Vector3::new(cv(0.1), cv(-0.05), cv(0.2)),
            rates: Vector3::new(cv(0.05), cv(0.02), cv(-0.01)),
            velocity: Vector3::new(cv(1.0), cv(0.0), cv(0.1)),
        },
        command: Vector3::new(cv(0.17), cv(0.17), cv(0.2)),
    };
    (
        autopilot,
        match GpEstimator::new(models, &PAPER_FEATURES, with_variance) {
            Ok(e) => e,
            Err(e) => panic!("estimator: {e}"),
        },
        input,
    )
}

fn bench_gpr_step<T: Real>(bencher: Bencher, with_variance: bool) {
    let (autopilot, mut estimator, input) = gpr_step::<T>(with_variance);
    bencher.bench_local(|| {
        let input = black_box(&input);
        compensated_step(
            black_box(&autopilot),
            black_box(&mut estimator),
            input,
            cv(DT),
            CHECK,
        )
    });
}

/// The compensated step (`compensated_step`): `GpEstimator::estimate` (posterior mean
/// only, three axes), `Autopilot::step`, and the estimator's update.
#[divan::bench(types = [f64, f32])]
fn autopilot_step_gpr_mean<T: Real>(bencher: Bencher) {
    bench_gpr_step::<T>(bencher, false);
}

/// The compensated step with the latent variance (three axes).
#[divan::bench(types = [f64, f32])]
fn autopilot_step_gpr_mean_and_variance<T: Real>(bencher: Bencher) {
    bench_gpr_step::<T>(bencher, true);
}

// ---------------------------------------------------------------- learning in flight

/// The hybrid estimator learning on three axes (window 50, the models' 50 points), one
/// control step: estimate, autopilot, update (which checks the trigger and slides).
/// `insert_every_step`: thresholds 0 and no rate limit, so every step inserts and removes
/// a point on every axis (the worst step); otherwise the trigger is checked every 20 ms
/// and fires on errors above 0.05 rad/s².
fn bench_online_step<T: Real>(bencher: Bencher, insert_every_step: bool) {
    let (autopilot, gp, input) = gpr_step::<T>(true);
    let learning = LearningConfig {
        window: N,
        error_threshold: cv(if insert_every_step { 0.0 } else { 0.05 }),
        variance_threshold: cv(if insert_every_step { 0.0 } else { 1e9 }),
        min_interval: cv(if insert_every_step { 0.0 } else { 0.02 }),
        max_rate: cv(1e9),
        removal: Removal::Oldest,
        // Never forget: the default's.
        ..LearningConfig::default()
    };
    let observer =
        match DisturbanceObserver::new(&VehicleParams::paper(), Vector3::repeat(cv(30.0))) {
            Ok(o) => o,
            Err(e) => panic!("observer: {e}"),
        };
    let mut estimator = match HybridEstimator::new(gp, observer, Some(learning)) {
        Ok(e) => e,
        Err(e) => panic!("hybrid: {e}"),
    };
    let dt: T = cv(1e-3);
    let mut s = 5u64;
    let mut k = 0u32;
    bencher.bench_local(|| {
        let mut input = input;
        k += 1;
        input.time = dt * cv(f64::from(k));
        input.measurement.rates.x += cv(0.01 * uniform(&mut s));
        let step = compensated_step(
            black_box(&autopilot),
            black_box(&mut estimator),
            &input,
            dt,
            CHECK,
        )?;
        Ok::<_, uam_core::Error>(step.output.allocation.throttle)
    });
}

/// Online GP (hybrid with learning), typical step: trigger checked every 20 ms.
#[divan::bench(types = [f64, f32])]
fn autopilot_step_online<T: Real>(bencher: Bencher) {
    bench_online_step::<T>(bencher, false);
}

/// Online GP, worst step: every axis inserts a point and removes one.
#[divan::bench(types = [f64, f32])]
fn autopilot_step_online_worst<T: Real>(bencher: Bencher) {
    bench_online_step::<T>(bencher, true);
}
