//! The benchmarks' GP model, shared by `benches/gp.rs` and the instruction counts of
//! `crates/uam-core/examples/gp_instructions.rs`: N = 50 points of D = 7 inputs (the
//! paper's model size), ARD, standardised.

use crate::common::uniform;
use nalgebra::SVector;
use uam_core::Real;
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation};

/// Training points.
pub const N: usize = 50;
/// Inputs.
pub const D: usize = 7;

/// `x` in the scalar type `T`.
pub fn cv<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Fit a model to `x64` (raw inputs) and `y64`, ARD length scales 0.8 … 2.0, σ_f² = 1,
/// σ_n² = 0.01, standardised.
pub fn fit<T: Real, const C: usize>(
    x64: &[[f64; D]; N],
    y64: &[f64; N],
) -> GaussianProcess<T, C, D> {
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

/// The model: seven inputs as the paper's (u, v, w, φ, θ, ψ, command) drawn in [-1, 1),
/// a smooth target with noise; and one query inside the data.
pub fn model<T: Real, const C: usize>() -> (GaussianProcess<T, C, D>, SVector<T, D>) {
    let mut s = 1u64;
    let x: [[f64; D]; N] = core::array::from_fn(|_| core::array::from_fn(|_| uniform(&mut s)));
    let y: [f64; N] = core::array::from_fn(|i| {
        let r = &x[i];
        0.8 * (2.0 * r[0] + r[3]).sin() + 0.3 * r[6] + 0.05 * uniform(&mut s)
    });
    let q = SVector::from_fn(|_, _| cv(0.5 * uniform(&mut s)));
    (fit(&x, &y), q)
}
