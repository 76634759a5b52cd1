//! Gaussian-process prediction (`uam_core::gp`) against independent references written here with plain loops: explicit
//! kernel matrices, Gauss-Jordan elimination with partial pivoting for the solves and an
//! LU factorisation for the determinant. Nothing here reuses the crate's own numerics.
#![allow(clippy::needless_range_loop)]

use nalgebra::SVector;
use uam_core::gp::{
    GaussianProcess, Hyperparameters, Kernel, ModelParts, Normalisation, VarianceKind,
    jitter_schedule,
};
use uam_core::{Error, Problem};

mod reference;
use reference::*;

fn check_fit_against_naive(kernel: Kernel<f64, 3>, ell: Vec<f64>) {
    const N: usize = 30;
    const D: usize = 3;
    let (x, y) = data::<N, D>(7);
    let (sf2, sn2) = (1.3, 0.02);
    let hyper = Hyperparameters {
        kernel,
        signal_variance: sf2,
        noise_variance: sn2,
    };
    let norm = Normalisation::standardise(&x, &y).expect("normalisation");
    let gp = GaussianProcess::<f64, N, D>::fit(&x, &y, hyper, norm).expect("fit");
    assert_eq!(gp.jitter(), 0.0);

    let (xn, yn, cols, (oy, sy)) = naive_standardise(&x, &y);
    for k in 0..D {
        assert!(rel(norm.input_offset[k], cols[k].0) < 1e-14);
        assert!(rel(norm.input_scale[k], cols[k].1) < 1e-14);
    }
    let naive = Naive::new(xn, yn, ell, sf2, sn2);
    let mut rng = Rng(99);
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..40 {
        let q = query::<D>(&mut rng);
        let qn: Vec<f64> = (0..D).map(|k| (q[k] - cols[k].0) / cols[k].1).collect();
        let (m_ref, v_ref) = naive.predict(&qn);
        let (m_ref, v_ref) = (oy + sy * m_ref, sy * sy * v_ref);
        let xq = SVector::from(q);
        let m = gp.mean(&xq);
        let (m2, v) = gp.mean_and_variance(&xq, VarianceKind::Latent);
        let (_, vp) = gp.mean_and_variance(&xq, VarianceKind::Predictive);
        assert_eq!(m, m2, "mean and mean_and_variance must agree exactly");
        assert!(rel(m, m_ref) < 1e-10, "mean {m} vs {m_ref}");
        assert!(rel(v, v_ref) < 1e-10, "variance {v} vs {v_ref}");
        assert!(rel(vp, v_ref + sy * sy * sn2) < 1e-10);
        worst = (worst.0.max(rel(m, m_ref)), worst.1.max(rel(v, v_ref)));
    }
    println!(
        "f64 vs naive: worst relative error mean {:.1e}, variance {:.1e}",
        worst.0, worst.1
    );
}

#[test]
fn fit_matches_naive_reference_f64_ard() {
    let ell = vec![0.8, 1.5, 2.5];
    check_fit_against_naive(
        Kernel::Ard {
            length_scales: SVector::from_column_slice(&ell),
        },
        ell,
    );
}

#[test]
fn fit_matches_naive_reference_f64_isotropic() {
    check_fit_against_naive(Kernel::Isotropic { length_scale: 1.1 }, vec![1.1; 3]);
}

/// f32 against the f64 reference. Tolerance: 2e-5 · output_scale on the mean and
/// 2e-5 · output_scale² · σ_f² on the variance (f32 has ε ≈ 1.2e-7 and K_y here has a
/// condition number of a few hundred; measured errors are about 1e-6).
#[test]
fn fit_matches_naive_reference_f32() {
    const N: usize = 30;
    const D: usize = 3;
    let (x, y) = data::<N, D>(7);
    let ell = vec![0.8, 1.5, 2.5];
    let (sf2, sn2) = (1.3, 0.02);
    let x32: [[f32; D]; N] = core::array::from_fn(|i| core::array::from_fn(|k| x[i][k] as f32));
    let y32: [f32; N] = core::array::from_fn(|i| y[i] as f32);
    let hyper = Hyperparameters {
        kernel: Kernel::Ard {
            length_scales: SVector::from([0.8f32, 1.5, 2.5]),
        },
        signal_variance: sf2 as f32,
        noise_variance: sn2 as f32,
    };
    let norm = Normalisation::standardise(&x32, &y32).expect("normalisation");
    let gp = GaussianProcess::<f32, N, D>::fit(&x32, &y32, hyper, norm).expect("fit");
    let (xn, yn, cols, (oy, sy)) = naive_standardise(&x, &y);
    let naive = Naive::new(xn, yn, ell, sf2, sn2);
    let mut rng = Rng(5);
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..40 {
        let q = query::<D>(&mut rng);
        let q32: [f32; D] = core::array::from_fn(|k| q[k] as f32);
        let qn: Vec<f64> = (0..D)
            .map(|k| (q32[k] as f64 - cols[k].0) / cols[k].1)
            .collect();
        let (m_ref, v_ref) = naive.predict(&qn);
        let (m_ref, v_ref) = (oy + sy * m_ref, sy * sy * v_ref);
        let (m, v) = gp.mean_and_variance(&SVector::from(q32), VarianceKind::Latent);
        let em = (m as f64 - m_ref).abs() / sy;
        let ev = (v as f64 - v_ref).abs() / (sy * sy * sf2);
        assert!(em < 2e-5, "f32 mean {m} vs {m_ref}");
        assert!(ev < 2e-5, "f32 variance {v} vs {v_ref}");
        worst = (worst.0.max(em), worst.1.max(ev));
    }
    println!(
        "f32 vs f64 naive: worst error mean {:.1e}·s_y, variance {:.1e}·s_y²σ_f²",
        worst.0, worst.1
    );
}

// ---------------------------------------------------------------- validation, edge cases

fn reference_model() -> GaussianProcess<f64, 12, 2> {
    let (x, y) = data::<12, 2>(3);
    let hyper = Hyperparameters {
        kernel: Kernel::Ard {
            length_scales: SVector::from([0.9, 1.4]),
        },
        signal_variance: 0.8,
        noise_variance: 0.01,
    };
    let norm = Normalisation::standardise(&x, &y).expect("normalisation");
    GaussianProcess::fit(&x, &y, hyper, norm).expect("fit")
}

/// A model's parts as owned data (row-major factor), read back through the accessors.
#[derive(Clone)]
struct Owned<const D: usize> {
    dim: usize,
    inputs: Vec<[f64; D]>,
    cholesky: Vec<f64>,
    alpha: Vec<f64>,
    hyperparameters: Hyperparameters<f64, D>,
    normalisation: Normalisation<f64, D>,
    jitter: f64,
}

impl<const D: usize> Owned<D> {
    fn of<const CAP: usize>(gp: &GaussianProcess<f64, CAP, D>) -> Self {
        let n = gp.len();
        let mut cholesky = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                cholesky[i * n + j] = gp.cholesky_entry(i, j);
            }
        }
        Owned {
            dim: gp.dim(),
            inputs: gp.normalised_inputs().to_vec(),
            cholesky,
            alpha: gp.alpha().to_vec(),
            hyperparameters: gp.hyperparameters(),
            normalisation: *gp.normalisation(),
            jitter: gp.jitter(),
        }
    }

    fn view(&self) -> ModelParts<'_, f64, D> {
        ModelParts {
            dim: self.dim,
            inputs: &self.inputs,
            cholesky_factor: &self.cholesky,
            alpha: &self.alpha,
            hyperparameters: self.hyperparameters,
            normalisation: self.normalisation,
            jitter: self.jitter,
        }
    }
}

fn rejected(parts: &Owned<2>) -> Error {
    match GaussianProcess::<f64, 12, 2>::from_parts(&parts.view()) {
        Ok(_) => panic!("from_parts accepted invalid parts"),
        Err(e) => e,
    }
}

#[test]
fn parts_round_trip_is_exact() {
    let gp = reference_model();
    let back = GaussianProcess::<f64, 12, 2>::from_parts(&Owned::of(&gp).view()).expect("valid");
    let x = SVector::from([0.3, -0.2]);
    assert_eq!(back.mean(&x), gp.mean(&x));
    assert_eq!(
        back.mean_and_variance(&x, VarianceKind::Latent),
        gp.mean_and_variance(&x, VarianceKind::Latent)
    );
    // ỹ recovered from L Lᵀ α to rounding.
    for (a, b) in back
        .normalised_targets()
        .iter()
        .zip(gp.normalised_targets())
    {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // A larger capacity holds the same model and predicts the same bits.
    let big = GaussianProcess::<f64, 40, 2>::from_parts(&Owned::of(&gp).view()).expect("cap 40");
    assert_eq!(big.len(), 12);
    assert_eq!(big.mean(&x), gp.mean(&x));
    assert_eq!(
        big.mean_and_variance(&x, VarianceKind::Predictive),
        gp.mean_and_variance(&x, VarianceKind::Predictive)
    );
    // Too small a capacity is refused.
    assert_eq!(
        GaussianProcess::<f64, 11, 2>::from_parts(&Owned::of(&gp).view()).err(),
        Some(Error::Invalid {
            field: "inputs",
            problem: Problem::WrongSize
        })
    );
}

#[test]
fn from_parts_rejects_invalid_parts() {
    let good = Owned::of(&reference_model());
    let inv = |field, problem| Error::Invalid { field, problem };
    let n = 12;
    let at = |i: usize, j: usize| i * n + j;

    let mut p = good.clone();
    p.alpha[3] = f64::NAN;
    assert_eq!(rejected(&p), inv("alpha", Problem::NotFinite));

    let mut p = good.clone();
    p.cholesky[at(5, 2)] = f64::NAN;
    assert_eq!(rejected(&p), inv("cholesky_factor", Problem::NotFinite));

    let mut p = good.clone();
    p.inputs[4][1] = f64::INFINITY;
    assert_eq!(rejected(&p), inv("inputs", Problem::NotFinite));

    let mut p = good.clone();
    p.hyperparameters.kernel = Kernel::Ard {
        length_scales: SVector::from([0.9, -1.4]),
    };
    assert_eq!(rejected(&p), inv("length_scales", Problem::NotPositive));

    let mut p = good.clone();
    p.hyperparameters.kernel = Kernel::Isotropic { length_scale: -1.0 };
    assert_eq!(rejected(&p), inv("length_scale", Problem::NotPositive));

    let mut p = good.clone();
    p.hyperparameters.signal_variance = 0.0;
    assert_eq!(rejected(&p), inv("signal_variance", Problem::NotPositive));

    let mut p = good.clone();
    p.hyperparameters.noise_variance = -1e-3;
    assert_eq!(rejected(&p), inv("noise_variance", Problem::Negative));

    let mut p = good.clone();
    p.jitter = f64::NAN;
    assert_eq!(rejected(&p), inv("jitter", Problem::NotFinite));

    let mut p = good.clone();
    p.normalisation.input_scale[1] = 0.0;
    assert_eq!(rejected(&p), inv("input_scale", Problem::NotPositive));

    let mut p = good.clone();
    p.normalisation.output_scale = f64::NAN;
    assert_eq!(rejected(&p), inv("output_scale", Problem::NotFinite));

    let mut p = good.clone();
    p.cholesky[at(2, 7)] = 1e-3; // above the diagonal
    assert_eq!(
        rejected(&p),
        inv("cholesky_factor", Problem::NotLowerTriangular)
    );

    let mut p = good.clone();
    p.cholesky[at(4, 4)] = -p.cholesky[at(4, 4)];
    assert_eq!(rejected(&p), inv("cholesky_factor", Problem::NotPositive));

    let mut p = good.clone();
    p.cholesky[at(0, 0)] = 0.0;
    assert_eq!(rejected(&p), inv("cholesky_factor", Problem::NotPositive));

    // Sizes that disagree.
    let mut p = good.clone();
    p.alpha.pop();
    assert_eq!(rejected(&p), inv("alpha", Problem::WrongSize));
    let mut p = good.clone();
    p.cholesky.pop();
    assert_eq!(rejected(&p), inv("cholesky_factor", Problem::WrongSize));
    let mut p = good.clone();
    p.inputs.clear();
    assert_eq!(rejected(&p), inv("inputs", Problem::WrongSize));
    for dim in [0, 3] {
        let mut p = good.clone();
        p.dim = dim;
        assert_eq!(rejected(&p), inv("dim", Problem::OutOfRange));
    }

    // A valid-looking factor that does not belong to these inputs and hyperparameters.
    let mut p = good.clone();
    for v in &mut p.cholesky {
        *v *= 1.01;
    }
    assert_eq!(rejected(&p), inv("cholesky_factor", Problem::Inconsistent));
    let mut p = good.clone();
    p.hyperparameters.signal_variance = 0.9;
    assert_eq!(rejected(&p), inv("cholesky_factor", Problem::Inconsistent));
}

#[test]
fn fit_rejects_invalid_inputs() {
    let (mut x, mut y) = data::<8, 2>(1);
    let hyper = Hyperparameters {
        kernel: Kernel::Isotropic { length_scale: 1.0 },
        signal_variance: 1.0,
        noise_variance: 0.01,
    };
    let norm = Normalisation::identity();
    y[2] = f64::NAN;
    assert_eq!(
        GaussianProcess::<f64, 8, 2>::fit(&x, &y, hyper, norm).err(),
        Some(Error::Invalid {
            field: "targets",
            problem: Problem::NotFinite
        })
    );
    y[2] = 0.0;
    x[1][1] = f64::NEG_INFINITY;
    assert_eq!(
        Normalisation::standardise(&x, &y).err(),
        Some(Error::Invalid {
            field: "inputs",
            problem: Problem::NotFinite
        })
    );
    // A diagonal that overflows to infinity: every jitter fails, reported as not
    // positive definite.
    x[1][1] = 0.0;
    let huge = Hyperparameters {
        signal_variance: f64::MAX,
        noise_variance: f64::MAX,
        ..hyper
    };
    assert_eq!(
        GaussianProcess::<f64, 8, 2>::fit(&x, &y, huge, norm).err(),
        Some(Error::Invalid {
            field: "kernel matrix",
            problem: Problem::NotPositiveDefinite
        })
    );
}

#[test]
fn jitter_schedule_is_as_documented() {
    let j: Vec<f64> = jitter_schedule(2.0).collect();
    assert_eq!(j.len(), 10);
    assert_eq!(j[0], 0.0);
    for (k, &v) in j.iter().enumerate().skip(1) {
        let expected = 2.0 * 1e-10 * 10f64.powi(k as i32 - 1);
        assert!(rel(v, expected) < 1e-12, "{k}: {v} vs {expected}");
    }
    // f32 starts at its machine epsilon.
    let j32: Vec<f32> = jitter_schedule(1.0f32).collect();
    assert_eq!(j32[1], f32::EPSILON);
    assert!(*j32.last().unwrap_or(&0.0) <= 1e-2);
}

/// Every input duplicated, no noise: K is singular, the jitter path must take over and
/// predictions stay finite; in f32 too.
#[test]
fn duplicated_inputs_use_jitter() {
    let (x0, y0) = data::<10, 2>(11);
    let x: [[f64; 2]; 20] = core::array::from_fn(|i| x0[i / 2]);
    let y: [f64; 20] = core::array::from_fn(|i| y0[i / 2] + if i % 2 == 0 { 1e-3 } else { -1e-3 });
    let hyper = Hyperparameters {
        kernel: Kernel::Isotropic { length_scale: 0.7 },
        signal_variance: 1.0,
        noise_variance: 0.0,
    };
    let norm = Normalisation::standardise(&x, &y).expect("normalisation");
    let gp = GaussianProcess::<f64, 20, 2>::fit(&x, &y, hyper, norm).expect("jitter path");
    assert!(gp.jitter() > 0.0, "a singular K must need jitter");
    let mut rng = Rng(1);
    for i in 0..30 {
        let q = if i < 10 { x0[i] } else { query::<2>(&mut rng) };
        let (m, v) = gp.mean_and_variance(&SVector::from(q), VarianceKind::Predictive);
        assert!(m.is_finite() && v.is_finite() && v >= 0.0, "{m} {v}");
        if i < 10 {
            // At a duplicated input the mean is close to the average of the two targets.
            assert!((m - y0[i]).abs() < 0.05, "{m} vs {}", y0[i]);
        }
    }
    println!("duplicated inputs: jitter {:e}", gp.jitter());

    let x32: [[f32; 2]; 20] = core::array::from_fn(|i| [x[i][0] as f32, x[i][1] as f32]);
    let y32: [f32; 20] = core::array::from_fn(|i| y[i] as f32);
    let hyper32 = Hyperparameters {
        kernel: Kernel::Isotropic {
            length_scale: 0.7f32,
        },
        signal_variance: 1.0,
        noise_variance: 1e-9,
    };
    let norm32 = Normalisation::standardise(&x32, &y32).expect("normalisation");
    let gp32 = GaussianProcess::<f32, 20, 2>::fit(&x32, &y32, hyper32, norm32).expect("jitter");
    assert!(gp32.jitter() > 0.0);
    for q in &x32 {
        let (m, v) = gp32.mean_and_variance(&SVector::from(*q), VarianceKind::Latent);
        assert!(m.is_finite() && v.is_finite() && v >= 0.0);
    }
}

/// Constant targets and a constant input column: the standard-deviation floor keeps the
/// scale at 1, predictions equal the constant.
#[test]
fn constant_targets_give_finite_predictions() {
    let (mut x, _) = data::<15, 3>(2);
    for row in &mut x {
        row[2] = 4.2; // constant input
    }
    let y = [3.7; 15];
    let norm = Normalisation::standardise(&x, &y).expect("normalisation");
    assert_eq!(norm.output_scale, 1.0);
    assert_eq!(norm.input_scale[2], 1.0);
    let hyper = Hyperparameters {
        kernel: Kernel::Isotropic { length_scale: 1.0 },
        signal_variance: 1.0,
        noise_variance: 1e-4,
    };
    let gp = GaussianProcess::<f64, 15, 3>::fit(&x, &y, hyper, norm).expect("fit");
    let mut rng = Rng(4);
    for _ in 0..10 {
        let (m, v) =
            gp.mean_and_variance(&SVector::from(query::<3>(&mut rng)), VarianceKind::Latent);
        assert!((m - 3.7).abs() < 1e-12 && v.is_finite());
    }
    let y32 = [3.7f32; 15];
    let x32: [[f32; 3]; 15] = core::array::from_fn(|i| core::array::from_fn(|k| x[i][k] as f32));
    let norm32 = Normalisation::standardise(&x32, &y32).expect("normalisation");
    assert_eq!(norm32.output_scale, 1.0);
}

#[test]
fn checked_prediction_rejects_nan() {
    let gp = reference_model();
    let bad = SVector::from([f64::NAN, 0.0]);
    let e = Error::Invalid {
        field: "x",
        problem: Problem::NotFinite,
    };
    assert_eq!(gp.checked_mean(&bad), Err(e));
    assert_eq!(
        gp.checked_mean_and_variance(&bad, VarianceKind::Latent),
        Err(e)
    );
    assert!(gp.mean(&bad).is_nan());
    let ok = SVector::from([0.1, 0.2]);
    assert_eq!(gp.checked_mean(&ok), Ok(gp.mean(&ok)));
}

#[test]
fn model_size() {
    let f64_bytes = GaussianProcess::<f64, 50, 7>::size_bytes();
    let f32_bytes = GaussianProcess::<f32, 50, 7>::size_bytes();
    assert_eq!(
        f64_bytes,
        core::mem::size_of::<GaussianProcess<f64, 50, 7>>()
    );
    println!("GaussianProcess<_, 50, 7>: f64 {f64_bytes} bytes, f32 {f32_bytes} bytes");
    // The documented layout: CAP² + 4·CAP + 2·CAP·D + 4D + 5 scalars, two counts and the
    // kernel kind (padded to 8 bytes), whatever n.
    let scalars = 50 * 50 + 4 * 50 + 2 * 50 * 7 + 4 * 7 + 5;
    assert_eq!(f64_bytes, scalars * 8 + 24);
    assert_eq!(f32_bytes, (scalars * 4 + 17).div_ceil(8) * 8);
}

// ---------------------------------------------------------------- exponential

/// Distance in ulps between two non-negative finite floats of the same type (bit patterns
/// of non-negative floats are ordered as the values).
fn ulps64(a: f64, b: f64) -> u64 {
    a.to_bits().abs_diff(b.to_bits())
}

fn ulps32(a: f32, b: f32) -> u32 {
    a.to_bits().abs_diff(b.to_bits())
}

/// `Real::exp_nonpositive` for f64 against libm's `f64::exp` over [−700, 0]: every
/// argument of a dense grid (quadratic near 0, where the GP's arguments mostly are, and
/// uniform over the whole range) plus runs of consecutive floats, within 2 ulp; exactly 0
/// below −700; monotone (never increasing as x decreases, checked between neighbours of
/// every run and along the grid); exact at 0; NaN stays NaN.
#[test]
fn exp_nonpositive_f64_matches_libm() {
    use uam_core::Real;
    let mut worst = 0u64;
    let mut check = |x: f64| {
        let (a, b) = (x.exp_nonpositive(), x.exp());
        let u = ulps64(a, b);
        assert!(u <= 2, "exp({x:e}) = {a:e}, libm {b:e}: {u} ulp");
        worst = worst.max(u);
        a
    };
    let m = 400_000;
    let mut previous = f64::INFINITY;
    for i in 0..=m {
        // Decreasing x: the values must not increase.
        let x = -700.0 * (i as f64 / m as f64).powi(2);
        let e = check(x);
        assert!(e <= previous, "not monotone at {x:e}");
        previous = e;
    }
    previous = f64::INFINITY;
    for i in 0..=m {
        let x = -700.0 * (i as f64 / m as f64);
        let e = check(x);
        assert!(e <= previous, "not monotone at {x:e}");
        previous = e;
    }
    // Runs of consecutive floats, going down from a few starting points (including ends of
    // the reduction intervals k·ln2/64 ± ½·ln2/64 and the range ends).
    let step = std::f64::consts::LN_2 / 64.0;
    let mut starts = vec![
        0.0,
        -1e-300,
        -1e-10,
        -0.5,
        -1.0,
        -13.7,
        -100.0,
        -699.999_999,
    ];
    for k in [1.0, 2.0, 31.0, 64.0, 1000.0, 64_000.0] {
        starts.push(-(k + 0.5) * step);
        starts.push(-k * step);
    }
    for &start in &starts {
        let mut x: f64 = start;
        let mut previous = check(x);
        for _ in 0..20_000 {
            x = f64::from_bits(x.to_bits() + 1); // next float towards −∞ (x ≤ 0)
            if x < -700.0 {
                break;
            }
            let e = check(x);
            assert!(e <= previous, "not monotone at {x:e}");
            previous = e;
        }
    }
    println!("f64 exp_nonpositive vs libm: worst {worst} ulp");
    assert_eq!(0.0f64.exp_nonpositive(), 1.0);
    assert_eq!((-0.0f64).exp_nonpositive(), 1.0);
    assert!((-700.0f64).exp_nonpositive() > 0.0);
    for x in [
        -700.000_000_000_1,
        -700.5,
        -701.0,
        -1e6,
        f64::MIN,
        f64::NEG_INFINITY,
    ] {
        assert_eq!(x.exp_nonpositive().to_bits(), 0, "exp({x:e}) must be +0");
    }
    assert!(f64::NAN.exp_nonpositive().is_nan());
}

/// The same for f32 over [−87, 0], against libm's f64 `exp` rounded to f32: every
/// 64th float of the range, all within 2 ulp and monotone; exactly 0 below −87.
#[test]
fn exp_nonpositive_f32_matches_libm() {
    use uam_core::Real;
    let mut worst = 0u32;
    let mut previous = f32::INFINITY;
    let mut x = 0.0f32;
    let end = (-87.0f32).to_bits();
    let mut bits = (-0.0f32).to_bits();
    while bits <= end {
        let (a, b) = (x.exp_nonpositive(), (x as f64).exp() as f32);
        let u = ulps32(a, b);
        assert!(u <= 2, "exp({x:e}) = {a:e}, libm {b:e}: {u} ulp");
        assert!(a <= previous, "not monotone at {x:e}");
        worst = worst.max(u);
        previous = a;
        bits += 64;
        x = f32::from_bits(bits);
    }
    // Consecutive floats near the ends and across reduction intervals k·ln2 ± ½ ln2.
    let ln2 = std::f32::consts::LN_2;
    for start in [0.0, -0.5 * ln2, -ln2, -1.5 * ln2, -10.5 * ln2, -86.99] {
        let mut x: f32 = start;
        let mut previous = x.exp_nonpositive();
        for _ in 0..200_000 {
            x = f32::from_bits(x.to_bits() + 1);
            if x < -87.0 {
                break;
            }
            let (a, b) = (x.exp_nonpositive(), (x as f64).exp() as f32);
            let u = ulps32(a, b);
            assert!(u <= 2, "exp({x:e}) = {a:e}, libm {b:e}: {u} ulp");
            assert!(a <= previous, "not monotone at {x:e}");
            worst = worst.max(u);
            previous = a;
        }
    }
    println!("f32 exp_nonpositive vs libm: worst {worst} ulp");
    assert_eq!(0.0f32.exp_nonpositive(), 1.0);
    assert!((-87.0f32).exp_nonpositive() > 0.0);
    for x in [-87.000_01f32, -88.0, -1e6, f32::MIN, f32::NEG_INFINITY] {
        assert_eq!(x.exp_nonpositive().to_bits(), 0, "exp({x:e}) must be +0");
    }
    assert!(f32::NAN.exp_nonpositive().is_nan());
}
