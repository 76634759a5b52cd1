//! Gaussian-process prediction for one query point, N = 50 training points of dimension
//! D = 7 (the paper's model size), in f64 and f32, and one full autopilot step with the
//! GPR estimator (three such models). Targets in f64: `mean` ≤ 0.3 µs,
//! `mean_and_variance` ≤ 0.8 µs, `autopilot_step_gpr` ≤ 1.5 µs mean-only and ≤ 3 µs with
//! the variance.
//!
//! `libm_baseline_*` is the previous prediction path (point-major inputs, `f64::exp` from
//! libm), rebuilt here from the model's parts, so that one run shows before and after.
//!
//! Run with `cargo bench -p uam-core --bench gp`.

use divan::{Bencher, black_box};
use nalgebra::{SVector, Vector3};
use uam_core::estimator::{DisturbanceEstimator, EstimatorInput, GpEstimator, PAPER_FEATURES};
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation, VarianceKind};
use uam_core::{AllocationMethod, Autopilot, AutopilotGains, Measurement, Real, VehicleParams};

mod common;
use common::uniform;

const N: usize = 50;
const D: usize = 7;

fn main() {
    divan::main();
}

fn cv<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Fit a model to `x64` (raw inputs) and `y64`, ARD length scales 0.8 … 2.0, σ_f² = 1,
/// σ_n² = 0.01, standardised.
fn fit<T: Real>(x64: &[[f64; D]; N], y64: &[f64; N]) -> GaussianProcess<T, N, D> {
    let x: [[T; D]; N] = core::array::from_fn(|i| core::array::from_fn(|k| cv(x64[i][k])));
    let y: [T; N] = core::array::from_fn(|i| cv(y64[i]));
    let hyper = Hyperparameters {
        kernel: Kernel::Ard {
            length_scales: SVector::from_fn(|k, _| cv(0.8 + 0.2 * k as f64)),
        },
        signal_variance: cv(1.0),
        noise_variance: cv(1e-2),
    };
    let norm = match Normalisation::standardise(&x, &y) {
        Ok(n) => n,
        Err(e) => panic!("normalisation: {e}"),
    };
    match GaussianProcess::fit(&x, &y, hyper, norm) {
        Ok(gp) => gp,
        Err(e) => panic!("fit: {e}"),
    }
}

fn model<T: Real>() -> (GaussianProcess<T, N, D>, SVector<T, D>) {
    let mut s = 1u64;
    // Seven inputs as the paper's (u, v, w, φ, θ, ψ, command), normalised to [-1, 1).
    let x: [[f64; D]; N] = core::array::from_fn(|_| core::array::from_fn(|_| uniform(&mut s)));
    let y: [f64; N] = core::array::from_fn(|i| {
        let r = &x[i];
        0.8 * (2.0 * r[0] + r[3]).sin() + 0.3 * r[6] + 0.05 * uniform(&mut s)
    });
    let q = SVector::from_fn(|_, _| cv(0.5 * uniform(&mut s)));
    (fit(&x, &y), q)
}

#[divan::bench(types = [f64, f32])]
fn mean<T: Real>(bencher: Bencher) {
    let (gp, q) = model::<T>();
    bencher.bench_local(|| black_box(&gp).mean(black_box(&q)));
}

#[divan::bench(types = [f64, f32])]
fn mean_and_variance<T: Real>(bencher: Bencher) {
    let (gp, q) = model::<T>();
    bencher.bench_local(|| black_box(&gp).mean_and_variance(black_box(&q), VarianceKind::Latent));
}

// ---------------------------------------------------------------- full control step

/// The three per-axis models of the paper's estimator, fitted to synthetic flight data
/// with the inputs of [`PAPER_FEATURES`] (u, v, w, φ, θ, ψ, the axis's command), and the
/// input of one control step inside that data's range.
fn gpr_step<T: Real>(
    with_variance: bool,
) -> (Autopilot<T>, GpEstimator<T, N, D>, EstimatorInput<T>) {
    let mut s = 7u64;
    // Ranges: u ±3 m/s, v and w ±1 m/s, roll and pitch ±0.3 rad, yaw ±1 rad, command ±0.3.
    let range = [3.0, 1.0, 1.0, 0.3, 0.3, 1.0, 0.3];
    let models: [GaussianProcess<T, N, D>; 3] = core::array::from_fn(|axis| {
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
        GpEstimator::new(models, PAPER_FEATURES, with_variance),
        input,
    )
}

fn bench_gpr_step<T: Real>(bencher: Bencher, with_variance: bool) {
    let (autopilot, mut estimator, input) = gpr_step::<T>(with_variance);
    bencher.bench_local(|| {
        let input = black_box(&input);
        let estimate = black_box(&mut estimator).estimate(input)?;
        black_box(&autopilot).step(&input.measurement, &input.command, &estimate.mean)
    });
}

/// `GpEstimator::estimate` (posterior mean only, three axes) then `Autopilot::step`.
#[divan::bench(types = [f64, f32])]
fn autopilot_step_gpr_mean<T: Real>(bencher: Bencher) {
    bench_gpr_step::<T>(bencher, false);
}

/// `GpEstimator::estimate` with the latent variance (three axes) then `Autopilot::step`.
#[divan::bench(types = [f64, f32])]
fn autopilot_step_gpr_mean_and_variance<T: Real>(bencher: Bencher) {
    bench_gpr_step::<T>(bencher, true);
}

// ---------------------------------------------------------------- previous path

/// The prediction path before the N-major layout and the core's own exponential: inputs
/// stored point by point, one libm `exp` per point, forward substitution two columns at a
/// time. Built from `parts()`, f64 only.
struct LibmBaseline {
    /// Scaled inputs x̃ / (√2 ℓ), one row of D per point.
    scaled: [[f64; D]; N],
    offset: SVector<f64, D>,
    query_scale: SVector<f64, D>,
    weights: [f64; N],
    /// L, column-major.
    cholesky: Vec<f64>,
    inv_diagonal: [f64; N],
    signal_variance: f64,
    output_offset: f64,
}

impl LibmBaseline {
    fn new(gp: &GaussianProcess<f64, N, D>) -> Self {
        let p = gp.parts();
        let ell = p.hyperparameters.kernel.length_scales();
        let norm = p.normalisation;
        let r2 = 2f64.sqrt();
        let sf2 = p.hyperparameters.signal_variance;
        LibmBaseline {
            scaled: core::array::from_fn(|i| {
                core::array::from_fn(|k| p.inputs[i][k] / (r2 * ell[k]))
            }),
            offset: norm.input_offset,
            query_scale: SVector::from_fn(|k, _| 1.0 / (r2 * ell[k] * norm.input_scale[k])),
            weights: core::array::from_fn(|i| p.alpha[i] * (sf2 * norm.output_scale)),
            cholesky: p.cholesky_factor.as_slice().to_vec(),
            inv_diagonal: core::array::from_fn(|j| 1.0 / p.cholesky_factor[(j, j)]),
            signal_variance: sf2,
            output_offset: norm.output_offset,
        }
    }

    #[inline(always)]
    fn unit_kernel(z: &SVector<f64, D>, row: &[f64; D]) -> f64 {
        let mut s = 0.0;
        for (a, b) in z.iter().zip(row) {
            let d = a - b;
            s += d * d;
        }
        (-s).exp()
    }

    fn mean(&self, x: &SVector<f64, D>) -> f64 {
        let z = (x - self.offset).component_mul(&self.query_scale);
        let mut acc = 0.0;
        for (row, w) in self.scaled.iter().zip(&self.weights) {
            acc += w * Self::unit_kernel(&z, row);
        }
        self.output_offset + acc
    }

    /// Mean and vᵀv (the variance without its final scaling, which costs nothing).
    fn mean_and_vtv(&self, x: &SVector<f64, D>) -> (f64, f64) {
        let z = (x - self.offset).component_mul(&self.query_scale);
        let mut acc = 0.0;
        let mut v = [0.0; N];
        for ((row, w), vi) in self.scaled.iter().zip(&self.weights).zip(&mut v) {
            let e = Self::unit_kernel(&z, row);
            acc += w * e;
            *vi = self.signal_variance * e;
        }
        let (l, n) = (&self.cholesky, N);
        let mut vtv = 0.0;
        let mut j = 0;
        while j + 1 < n {
            let (c0, c1) = (&l[j * n..(j + 1) * n], &l[(j + 1) * n..(j + 2) * n]);
            let vj = v[j] * self.inv_diagonal[j];
            let vj1 = (v[j + 1] - c0[j + 1] * vj) * self.inv_diagonal[j + 1];
            v[j] = vj;
            v[j + 1] = vj1;
            vtv += vj * vj;
            vtv += vj1 * vj1;
            for ((vi, &a), &b) in v[j + 2..].iter_mut().zip(&c0[j + 2..]).zip(&c1[j + 2..]) {
                *vi = *vi - a * vj - b * vj1;
            }
            j += 2;
        }
        if j < n {
            let vj = v[j] * self.inv_diagonal[j];
            vtv += vj * vj;
        }
        (self.output_offset + acc, vtv)
    }
}

#[divan::bench]
fn libm_baseline_mean(bencher: Bencher) {
    let (gp, q) = model::<f64>();
    let old = LibmBaseline::new(&gp);
    let (m_old, m_new) = (old.mean(&q), gp.mean(&q));
    assert!((m_old - m_new).abs() <= 1e-12 * m_new.abs().max(1.0));
    bencher.bench_local(|| black_box(&old).mean(black_box(&q)));
}

#[divan::bench]
fn libm_baseline_mean_and_variance(bencher: Bencher) {
    let (gp, q) = model::<f64>();
    let old = LibmBaseline::new(&gp);
    bencher.bench_local(|| black_box(&old).mean_and_vtv(black_box(&q)));
}
