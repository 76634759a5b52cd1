//! Gaussian-process prediction for one query point, N = 50 training points of dimension
//! D = 7 (the paper's model size), in f64 and f32. Targets in f64: `mean` ≤ 0.3 µs,
//! `mean_and_variance` ≤ 0.8 µs.
//!
//! Run with `cargo bench -p uam-core --bench gp`.

use divan::{Bencher, black_box};
use nalgebra::SVector;
use uam_core::Real;
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation, VarianceKind};

const N: usize = 50;
const D: usize = 7;

fn main() {
    divan::main();
}

/// A deterministic pseudo-random value in [-1, 1) (SplitMix64).
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

fn model<T: Real>() -> (GaussianProcess<T, N, D>, SVector<T, D>) {
    let cv = |x: f64| -> T { nalgebra::convert(x) };
    let mut s = 1u64;
    // Seven inputs as the paper's (u, v, w, φ, θ, ψ, command), normalised to [-1, 1).
    let x64: [[f64; D]; N] = core::array::from_fn(|_| core::array::from_fn(|_| uniform(&mut s)));
    let y: [T; N] = core::array::from_fn(|i| {
        let r = &x64[i];
        cv(0.8 * (2.0 * r[0] + r[3]).sin() + 0.3 * r[6] + 0.05 * uniform(&mut s))
    });
    let x: [[T; D]; N] = core::array::from_fn(|i| core::array::from_fn(|k| cv(x64[i][k])));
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
    let gp = match GaussianProcess::fit(&x, &y, hyper, norm) {
        Ok(gp) => gp,
        Err(e) => panic!("fit: {e}"),
    };
    let q = SVector::from_fn(|_, _| cv(0.5 * uniform(&mut s)));
    (gp, q)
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
