//! Gaussian-process prediction (`uam_core::gp`) and training (`uam_core::train`, feature
//! `train`) against independent references written here with plain loops: explicit
//! kernel matrices, Gauss-Jordan elimination with partial pivoting for the solves and an
//! LU factorisation for the determinant. Nothing here reuses the crate's own numerics.
#![allow(clippy::needless_range_loop)]

use nalgebra::SVector;
use uam_core::gp::{
    GaussianProcess, Hyperparameters, Kernel, ModelParts, Normalisation, VarianceKind,
    jitter_schedule,
};
use uam_core::{Error, Problem};

// ---------------------------------------------------------------- independent reference

/// Small deterministic generator (SplitMix64), uniform in [-1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Row-major flattening of point-major inputs, as the trainer takes them.
fn flat<const N: usize, const D: usize>(x: &[[f64; D]; N]) -> Vec<f64> {
    x.iter().flat_map(|r| r.iter().copied()).collect()
}

/// Raw data set: inputs with different offsets and spreads per column, a smooth target.
fn data<const N: usize, const D: usize>(seed: u64) -> ([[f64; D]; N], [f64; N]) {
    let mut rng = Rng(seed);
    let mut x = [[0.0; D]; N];
    let mut y = [0.0; N];
    for i in 0..N {
        for k in 0..D {
            x[i][k] = 0.5 * k as f64 + (1.0 + k as f64) * 0.6 * rng.next();
        }
        let s: f64 = x[i]
            .iter()
            .enumerate()
            .map(|(k, v)| v / (1.0 + k as f64))
            .sum();
        y[i] = 5.0 + 2.0 * s.sin() + 0.3 * x[i][0] * x[i][0] + 0.05 * rng.next();
    }
    (x, y)
}

fn query<const D: usize>(rng: &mut Rng) -> [f64; D] {
    core::array::from_fn(|k| 0.5 * k as f64 + (1.0 + k as f64) * 0.7 * rng.next())
}

/// Population mean and standard deviation, written out.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n;
    (m, var.sqrt())
}

fn se(sf2: f64, a: &[f64], b: &[f64], ell: &[f64]) -> f64 {
    let mut s = 0.0;
    for k in 0..a.len() {
        s += ((a[k] - b[k]) / ell[k]).powi(2);
    }
    sf2 * (-0.5 * s).exp()
}

/// Solve A X = B by Gauss-Jordan elimination with partial pivoting (A n×n, B n×m).
fn gauss_jordan(mut a: Vec<Vec<f64>>, mut b: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let n = a.len();
    for col in 0..n {
        let p = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, p);
        b.swap(col, p);
        let piv = a[col][col];
        for v in a[col].iter_mut() {
            *v /= piv;
        }
        for v in b[col].iter_mut() {
            *v /= piv;
        }
        for r in 0..n {
            if r != col {
                let f = a[r][col];
                if f != 0.0 {
                    for c in 0..n {
                        a[r][c] -= f * a[col][c];
                    }
                    for c in 0..b[r].len() {
                        b[r][c] -= f * b[col][c];
                    }
                }
            }
        }
    }
    b
}

#[cfg(feature = "train")]
/// log det A by Doolittle LU with partial pivoting (A must have a positive determinant).
fn lu_log_det(mut a: Vec<Vec<f64>>) -> f64 {
    let n = a.len();
    let mut sign = 1.0;
    let mut log_det = 0.0;
    for col in 0..n {
        let p = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        if p != col {
            a.swap(col, p);
            sign = -sign;
        }
        let piv = a[col][col];
        if piv < 0.0 {
            sign = -sign;
        }
        log_det += piv.abs().ln();
        for r in col + 1..n {
            let f = a[r][col] / piv;
            for c in col..n {
                a[r][c] -= f * a[col][c];
            }
        }
    }
    assert!(sign > 0.0, "determinant must be positive");
    log_det
}

/// The naive GP in normalised units: K_y, and the mean kᵀK_y⁻¹y and latent variance
/// k** − kᵀK_y⁻¹k at each query, by Gauss-Jordan.
struct Naive {
    x: Vec<Vec<f64>>,
    y: Vec<f64>,
    ell: Vec<f64>,
    sf2: f64,
    ky: Vec<Vec<f64>>,
}

impl Naive {
    fn new(x: Vec<Vec<f64>>, y: Vec<f64>, ell: Vec<f64>, sf2: f64, diag_noise: f64) -> Self {
        let n = x.len();
        let mut ky = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in 0..n {
                ky[i][j] = se(sf2, &x[i], &x[j], &ell);
            }
            ky[i][i] += diag_noise;
        }
        Naive { x, y, ell, sf2, ky }
    }

    fn predict(&self, xq: &[f64]) -> (f64, f64) {
        let n = self.x.len();
        let k: Vec<f64> = (0..n)
            .map(|i| se(self.sf2, xq, &self.x[i], &self.ell))
            .collect();
        let rhs: Vec<Vec<f64>> = (0..n).map(|i| vec![self.y[i], k[i]]).collect();
        let sol = gauss_jordan(self.ky.clone(), rhs);
        let mean: f64 = (0..n).map(|i| k[i] * sol[i][0]).sum();
        let quad: f64 = (0..n).map(|i| k[i] * sol[i][1]).sum();
        (mean, (self.sf2 - quad).max(0.0))
    }

    #[cfg(feature = "train")]
    fn lml(&self) -> f64 {
        let n = self.x.len();
        let rhs: Vec<Vec<f64>> = self.y.iter().map(|&v| vec![v]).collect();
        let alpha = gauss_jordan(self.ky.clone(), rhs);
        let fit: f64 = (0..n).map(|i| self.y[i] * alpha[i][0]).sum();
        -0.5 * (fit + lu_log_det(self.ky.clone()) + n as f64 * (2.0 * std::f64::consts::PI).ln())
    }
}

/// Standardise raw data by the written-out formula; returns normalised x, y and the
/// (offset, scale) pairs.
#[allow(clippy::type_complexity)]
fn naive_standardise<const N: usize, const D: usize>(
    x: &[[f64; D]; N],
    y: &[f64; N],
) -> (Vec<Vec<f64>>, Vec<f64>, Vec<(f64, f64)>, (f64, f64)) {
    let cols: Vec<(f64, f64)> = (0..D)
        .map(|k| mean_std(&x.iter().map(|r| r[k]).collect::<Vec<_>>()))
        .collect();
    let out = mean_std(y);
    let xn = x
        .iter()
        .map(|r| (0..D).map(|k| (r[k] - cols[k].0) / cols[k].1).collect())
        .collect();
    let yn = y.iter().map(|v| (v - out.0) / out.1).collect();
    (xn, yn, cols, out)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

// ---------------------------------------------------------------- core vs reference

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

// ---------------------------------------------------------------- trainer

#[cfg(feature = "train")]
mod train {
    use super::*;
    use uam_core::gp::KernelKind;
    use uam_core::train::{
        Hyperparameters as TrainHyper, TrainError, TrainOptions, TrainingSet,
        log_marginal_likelihood, log_marginal_likelihood_and_gradient, log_marginal_likelihoods,
        posterior,
    };

    fn naive_lml<const N: usize, const D: usize>(
        x: &[[f64; D]; N],
        y: &[f64; N],
        h: &TrainHyper,
        floor: f64,
    ) -> f64 {
        let (xn, yn, _, _) = naive_standardise(x, y);
        let ell = if h.kind == KernelKind::Isotropic {
            vec![h.length_scales[0]; D]
        } else {
            h.length_scales.clone()
        };
        Naive::new(xn, yn, ell, h.signal_variance, h.noise_variance + floor).lml()
    }

    #[test]
    fn lml_matches_naive_reference() {
        let (x, y) = data::<25, 4>(21);
        let set = TrainingSet::new(&flat(&x), &y, 4).expect("set");
        let opts = TrainOptions::default();
        for h in [
            TrainHyper::ard(0.9, vec![0.7, 1.2, 2.0, 3.1], 0.03),
            TrainHyper::isotropic(1.4, 1.3, 0.005),
        ] {
            let lml = log_marginal_likelihood(&set, &h, &opts).expect("lml");
            let reference = naive_lml(&x, &y, &h, opts.noise_floor);
            println!(
                "lml {lml} vs naive {reference}: rel {:.1e}",
                rel(lml, reference)
            );
            assert!(rel(lml, reference) < 1e-10, "{lml} vs {reference}");
        }
    }

    /// The batch against the naive reference, in order, for any number of threads; a θ of
    /// the wrong length or where K_y overflows is reported in its slot.
    #[test]
    fn batch_likelihoods_match_naive_reference_in_order() {
        let (x, y) = data::<25, 4>(22);
        let set = TrainingSet::new(&flat(&x), &y, 4).expect("set");
        let opts = TrainOptions::default();
        let mut thetas: Vec<Vec<f64>> = (0..9)
            .map(|i| {
                let t = f64::from(i);
                vec![
                    0.3 * t - 1.0,
                    0.1 * t,
                    -0.2 * t,
                    0.5,
                    1.0 - 0.1 * t,
                    -3.0 - 0.4 * t,
                ]
            })
            .collect();
        thetas.push(vec![0.0; 3]);
        thetas.push(vec![f64::MAX.ln(), 0.0, 0.0, 0.0, 0.0, f64::MAX.ln()]);
        for threads in [1, 2, 4, 20] {
            let values = log_marginal_likelihoods(&set, KernelKind::Ard, &opts, &thetas, threads);
            assert_eq!(values.len(), thetas.len());
            for (theta, v) in thetas[..9].iter().zip(&values) {
                let h = TrainHyper::from_log(KernelKind::Ard, 4, theta).expect("theta");
                let reference = naive_lml(&x, &y, &h, opts.noise_floor);
                let v = v.expect("value");
                assert!(rel(v, reference) < 1e-10, "{v} vs {reference}");
            }
            assert_eq!(
                values[9],
                Err(TrainError::Invalid(Error::Invalid {
                    field: "theta",
                    problem: Problem::WrongSize
                }))
            );
            assert!(matches!(
                values[10],
                Err(TrainError::KernelNotPositiveDefinite { .. })
            ));
        }
    }

    /// Central finite differences in θ; relative error 1e-6 (relative to max(|g|, 1),
    /// the likelihood being of order n).
    #[test]
    fn gradient_matches_finite_differences() {
        let (x, y) = data::<25, 4>(8);
        let set = TrainingSet::new(&flat(&x), &y, 4).expect("set");
        let opts = TrainOptions { noise_floor: 1e-6 };
        for h in [
            TrainHyper::ard(0.9, vec![0.7, 1.2, 2.0, 3.1], 0.03),
            TrainHyper::isotropic(1.4, 1.3, 0.005),
        ] {
            let (lml, grad) = log_marginal_likelihood_and_gradient(&set, &h, &opts).expect("grad");
            assert_eq!(lml, log_marginal_likelihood(&set, &h, &opts).expect("lml"));
            let theta = h.to_log();
            assert_eq!(grad.len(), theta.len());
            let step = 1e-5;
            for p in 0..theta.len() {
                let eval = |delta: f64| {
                    let mut t = theta.clone();
                    t[p] += delta;
                    let hp = TrainHyper::from_log(h.kind, 4, &t).expect("theta");
                    log_marginal_likelihood(&set, &hp, &opts).expect("lml")
                };
                let fd = (eval(step) - eval(-step)) / (2.0 * step);
                let err = (grad[p] - fd).abs() / grad[p].abs().max(1.0);
                println!(
                    "{:?} θ[{p}]: analytic {:.9} fd {:.9} err {err:.1e}",
                    h.kind, grad[p], fd
                );
                assert!(err < 1e-6, "θ[{p}]: analytic {} vs fd {fd}", grad[p]);
            }
        }
    }

    /// A model trained here and loaded into the core predicts as the core's own fit.
    #[test]
    fn trained_model_matches_core_fit() {
        const N: usize = 50;
        const D: usize = 7;
        let (x, y) = data::<N, D>(42);
        let set = TrainingSet::new(&flat(&x), &y, D).expect("set");
        let ell = vec![1.2, 1.5, 1.9, 2.2, 2.6, 3.0, 3.5];
        let h = TrainHyper::ard(1.1, ell.clone(), 0.01);
        let post = posterior(&set, &h, &TrainOptions::default()).expect("posterior");
        assert_eq!(post.jitter, 0.0);
        let trained = post.to_gaussian_process::<f64, N, D>().expect("from_parts");

        let norm = Normalisation::standardise(&x, &y).expect("normalisation");
        // Same normalisation, bit for bit.
        assert_eq!(trained.normalisation(), &norm);
        let hyper = Hyperparameters {
            kernel: Kernel::Ard {
                length_scales: SVector::from_column_slice(&ell),
            },
            signal_variance: 1.1,
            noise_variance: post.noise_variance,
        };
        let core = GaussianProcess::<f64, N, D>::fit(&x, &y, hyper, norm).expect("fit");
        let mut rng = Rng(3);
        let mut worst = (0.0f64, 0.0f64);
        for i in 0..40 {
            let q = if i < 10 { x[i] } else { query::<D>(&mut rng) };
            let q = SVector::from(q);
            let (m1, v1) = trained.mean_and_variance(&q, VarianceKind::Predictive);
            let (m2, v2) = core.mean_and_variance(&q, VarianceKind::Predictive);
            assert!(rel(m1, m2) < 1e-12, "mean {m1} vs {m2}");
            assert!(rel(v1, v2) < 1e-12, "variance {v1} vs {v2}");
            worst = (worst.0.max(rel(m1, m2)), worst.1.max(rel(v1, v2)));
        }
        println!(
            "trained vs core fit: worst relative mean {:.1e}, variance {:.1e}",
            worst.0, worst.1
        );
        // The log marginal likelihood reported with the posterior is the same number.
        assert_eq!(
            post.log_marginal_likelihood,
            log_marginal_likelihood(&set, &h, &TrainOptions::default()).expect("lml")
        );
        // And an f32 model from the same parts loads and agrees to f32 precision.
        let t32 = post
            .to_gaussian_process::<f32, N, D>()
            .expect("f32 from_parts");
        let q = SVector::from(x[3]);
        let q32 = q.map(|v| v as f32);
        assert!((t32.mean(&q32) as f64 - trained.mean(&q)).abs() < 1e-3 * set.output_scale());
    }

    #[test]
    fn trainer_reports_singular_kernel_and_bad_sizes() {
        let (x0, y0) = data::<6, 2>(9);
        let x: Vec<f64> = (0..12).flat_map(|i| x0[i / 2]).collect();
        let y: Vec<f64> = (0..12).map(|i| y0[i / 2]).collect();
        let set = TrainingSet::new(&x, &y, 2).expect("set");
        // Duplicates, no noise, no floor: jitter takes over.
        let h = TrainHyper::isotropic(1.0, 0.8, 0.0);
        let post = posterior(&set, &h, &TrainOptions { noise_floor: 0.0 }).expect("jitter");
        assert!(post.jitter > 0.0);
        assert!(post.alpha.iter().all(|a| a.is_finite()));
        // A diagonal that overflows exhausts the schedule: actionable message.
        let huge = TrainHyper::isotropic(f64::MAX, 0.8, f64::MAX);
        match posterior(&set, &huge, &TrainOptions::default()) {
            Err(e @ TrainError::KernelNotPositiveDefinite { .. }) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("increase noise_floor or remove duplicate inputs"),
                    "{msg}"
                );
            }
            other => panic!("expected a not-positive-definite error, got {other:?}"),
        }
        fn wrong<T>(field: &'static str) -> Result<T, Error> {
            Err(Error::Invalid {
                field,
                problem: Problem::WrongSize,
            })
        }
        assert_eq!(TrainingSet::new(&x[..5], &y, 2), wrong("inputs"));
        assert_eq!(TrainingSet::new(&x, &[], 2), wrong("targets"));
        assert_eq!(
            TrainHyper::from_log(KernelKind::Ard, 2, &[0.0; 3]),
            wrong("theta")
        );
        assert_eq!(
            log_marginal_likelihood(
                &set,
                &TrainHyper::ard(1.0, vec![1.0], 0.1),
                &TrainOptions::default()
            ),
            Err(TrainError::Invalid(Error::Invalid {
                field: "length_scales",
                problem: Problem::WrongSize
            }))
        );
        assert_eq!(
            post.to_gaussian_process::<f64, 11, 2>().err(),
            Some(Error::Invalid {
                field: "inputs",
                problem: Problem::WrongSize
            })
        );
    }

    /// The any-size `Predictor` (one point and batch, both variance kinds) against the core
    /// model built from the same posterior, and against the naive reference.
    #[test]
    fn predictor_matches_core_model() {
        use uam_core::train::Predictor;
        const N: usize = 50;
        const D: usize = 7;
        let (x, y) = data::<N, D>(11);
        let set = TrainingSet::new(&flat(&x), &y, D).expect("set");
        let h = TrainHyper::ard(1.3, vec![1.1, 1.4, 1.8, 2.1, 2.7, 3.2, 3.9], 0.02);
        let post = posterior(&set, &h, &TrainOptions::default()).expect("posterior");
        let core = post.to_gaussian_process::<f64, N, D>().expect("core");
        let pred = Predictor::new(&post).expect("predictor");
        let mut rng = Rng(17);
        let m = 300; // more than two blocks
        let queries: Vec<[f64; D]> = (0..m)
            .map(|i| if i < 20 { x[i] } else { query::<D>(&mut rng) })
            .collect();
        let flat_q: Vec<f64> = queries.iter().flat_map(|q| q.iter().copied()).collect();
        for kind in [VarianceKind::Latent, VarianceKind::Predictive] {
            let mut mean = vec![0.0; m];
            let mut var = vec![0.0; m];
            pred.predict(&flat_q, &mut mean, Some((&mut var, kind)))
                .expect("predict");
            let mut mean_only = vec![0.0; m];
            pred.predict(&flat_q, &mut mean_only, None)
                .expect("predict");
            assert_eq!(mean, mean_only);
            for (i, q) in queries.iter().enumerate() {
                let (mc, vc) = core.mean_and_variance(&SVector::from(*q), kind);
                let (m1, v1) = pred.mean_and_variance_one(q, kind);
                assert!(rel(mean[i], mc) < 1e-12, "batch mean {} vs {mc}", mean[i]);
                assert!(rel(m1, mc) < 1e-12 && rel(pred.mean_one(q), mc) < 1e-12);
                // Variances: relative to the prior variance (they may be tiny at the data).
                let prior = set.output_scale().powi(2) * 1.3;
                assert!(
                    (var[i] - vc).abs() < 1e-12 * prior,
                    "batch var {} vs {vc}",
                    var[i]
                );
                assert!((v1 - vc).abs() < 1e-12 * prior);
            }
        }
        let mut short = vec![0.0; 3];
        assert!(pred.predict(&flat_q[..20], &mut short, None).is_err());
    }
}

// ---------------------------------------------------------------- bounded optimiser

#[cfg(feature = "train")]
mod optimiser {
    use super::*;
    use uam_core::gp::KernelKind;
    use uam_core::train::{
        BoxLbfgsOptions, FitOptions, Hyperparameters as TrainHyper, Minimum, TrainError,
        TrainOptions, TrainingSet, ValueAndGradient, fit_hyperparameters, log_marginal_likelihood,
        log_marginal_likelihood_and_gradient, minimize_box,
    };

    type Objective = Result<(f64, Vec<f64>), Error>;

    /// f = ½ xᵀA x − bᵀx with A = BᵀB + I (B pseudo-random, so A is SPD and coupled).
    fn quadratic(p: usize, seed: u64) -> Vec<Vec<f64>> {
        let mut rng = Rng(seed);
        let b: Vec<Vec<f64>> = (0..p)
            .map(|_| (0..p).map(|_| rng.next()).collect())
            .collect();
        (0..p)
            .map(|i| {
                (0..p)
                    .map(|j| {
                        let s: f64 = (0..p).map(|k| b[k][i] * b[k][j]).sum();
                        s + if i == j { 1.0 } else { 0.0 }
                    })
                    .collect()
            })
            .collect()
    }

    fn matvec(a: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
        a.iter()
            .map(|r| r.iter().zip(x).map(|(u, v)| u * v).sum())
            .collect()
    }

    /// Minimise f(x) = ½ xᵀA x − bᵀx with b = A x* − λ from 0, written as
    /// ½ (x − x*)ᵀA (x − x*) + λᵀ(x − x*), the same function up to a constant: near x*
    /// both terms are small, so f resolves x to rounding rather than to √ε (the expanded
    /// form cancels to |f|·ε there and no line search can tell nearby points apart).
    fn minimise_quadratic(
        a: &[Vec<f64>],
        x_star: &[f64],
        lambda: &[f64],
        lower: &[f64],
        upper: &[f64],
    ) -> Minimum {
        let x0 = vec![0.0; x_star.len()];
        let objective = |x: &[f64]| -> Objective {
            let e: Vec<f64> = x.iter().zip(x_star).map(|(u, v)| u - v).collect();
            let ae = matvec(a, &e);
            let f = 0.5 * ae.iter().zip(&e).map(|(u, v)| u * v).sum::<f64>()
                + lambda.iter().zip(&e).map(|(u, v)| u * v).sum::<f64>();
            Ok((f, ae.iter().zip(lambda).map(|(u, l)| u + l).collect()))
        };
        let opts = BoxLbfgsOptions {
            relative_decrease_tolerance: 0.0,
            gradient_tolerance: 1e-10,
            ..BoxLbfgsOptions::default()
        };
        minimize_box(ValueAndGradient::new(objective), &x0, lower, upper, &opts).expect("minimum")
    }

    #[test]
    fn quadratic_with_the_optimum_inside() {
        let p = 6;
        let a = quadratic(p, 1);
        let x_star: Vec<f64> = (0..p).map(|i| 0.3 * i as f64 - 0.7).collect();
        let m = minimise_quadratic(&a, &x_star, &[0.0; 6], &[-5.0; 6], &[5.0; 6]);
        println!("{:?} in {} iterations", m.termination, m.iterations);
        assert!(m.termination.converged(), "{:?}", m.termination);
        for i in 0..p {
            assert!((m.x[i] - x_star[i]).abs() < 1e-8, "{:?} vs {x_star:?}", m.x);
        }
    }

    /// The optimum x* has components at both bounds: b = A x* − λ with λ > 0 where x* is
    /// at its lower bound, λ < 0 at its upper bound and 0 elsewhere (the KKT conditions).
    #[test]
    fn quadratic_with_the_optimum_at_bounds() {
        let p = 6;
        let a = quadratic(p, 2);
        let lower = [-1.0, -1.0, -2.0, 0.0, -1.0, -3.0];
        let upper = [1.0, 2.0, 2.0, 1.0, 0.5, 3.0];
        let x_star = [-1.0, 0.4, 2.0, 0.0, 0.2, 0.5];
        let lambda = [0.8, 0.0, -1.5, 0.3, 0.0, 0.0];
        let m = minimise_quadratic(&a, &x_star, &lambda, &lower, &upper);
        println!("{:?} in {} iterations", m.termination, m.iterations);
        assert!(m.termination.converged(), "{:?}", m.termination);
        for i in 0..p {
            assert!((m.x[i] - x_star[i]).abs() < 1e-8, "{:?} vs {x_star:?}", m.x);
        }
        // Exactly on the active bounds.
        assert_eq!((m.x[0], m.x[2], m.x[3]), (-1.0, 2.0, 0.0));
    }

    fn rosenbrock(x: &[f64]) -> Objective {
        let mut f = 0.0;
        let mut g = vec![0.0; x.len()];
        for i in 0..x.len() - 1 {
            let (a, b) = (x[i], x[i + 1]);
            f += 100.0 * (b - a * a).powi(2) + (1.0 - a).powi(2);
            g[i] += -400.0 * a * (b - a * a) - 2.0 * (1.0 - a);
            g[i + 1] += 200.0 * (b - a * a);
        }
        Ok((f, g))
    }

    #[test]
    fn rosenbrock_in_a_box() {
        let opts = BoxLbfgsOptions {
            relative_decrease_tolerance: 0.0,
            gradient_tolerance: 1e-9,
            ..BoxLbfgsOptions::default()
        };
        // Optimum (1, …, 1) inside, from the classical start.
        let p = 10;
        let mut x0 = vec![1.0; p];
        for i in (0..p).step_by(2) {
            x0[i] = -1.2;
        }
        let m = minimize_box(
            ValueAndGradient::new(rosenbrock),
            &x0,
            &[-2.0; 10],
            &[2.0; 10],
            &opts,
        )
        .expect("min");
        println!(
            "inside: {:?}, {} iterations, {} evaluations, f {:e}",
            m.termination, m.iterations, m.evaluations, m.value
        );
        assert!(m.termination.converged(), "{:?}", m.termination);
        assert!(m.x.iter().all(|v| (v - 1.0).abs() < 1e-6), "{:?}", m.x);
        // x₁ ≤ 0.5: the optimum is (0.5, 0.25) with ∂f/∂x₁ = −1 pushing outward.
        let m = minimize_box(
            ValueAndGradient::new(rosenbrock),
            &[-1.2, 1.0],
            &[-2.0, -2.0],
            &[0.5, 2.0],
            &opts,
        )
        .expect("min");
        println!(
            "at a bound: {:?}, {} iterations, x {:?}",
            m.termination, m.iterations, m.x
        );
        assert!(m.termination.converged(), "{:?}", m.termination);
        assert_eq!(m.x[0], 0.5);
        assert!((m.x[1] - 0.25).abs() < 1e-9, "{:?}", m.x);
        assert!((m.gradient[0] + 1.0).abs() < 1e-6);
    }

    #[test]
    fn optimiser_errors_and_failing_regions() {
        let opts = BoxLbfgsOptions::default();
        let wrong = |field| Err::<Minimum, Error>(Error::invalid(field, Problem::WrongSize));
        assert_eq!(
            minimize_box(
                ValueAndGradient::new(rosenbrock),
                &[0.0, 0.0],
                &[0.0],
                &[1.0, 1.0],
                &opts
            ),
            wrong("lower")
        );
        assert_eq!(
            minimize_box(
                ValueAndGradient::new(rosenbrock),
                &[0.0, 0.0],
                &[2.0, 0.0],
                &[1.0, 1.0],
                &opts
            ),
            Err(Error::invalid("bounds", Problem::OutOfRange))
        );
        assert_eq!(
            minimize_box(
                ValueAndGradient::new(rosenbrock),
                &[0.0, 0.0],
                &[0.0; 2],
                &[1.0; 2],
                &BoxLbfgsOptions { memory: 0, ..opts }
            ),
            Err(Error::invalid("memory", Problem::OutOfRange))
        );
        // The objective fails for x > 1: trials there are rejected, the end point stays
        // feasible and close to the edge of the region towards the optimum at 2.
        let partial = |x: &[f64]| -> Objective {
            if x[0] > 1.0 {
                return Err(Error::invalid("x", Problem::OutOfRange));
            }
            Ok(((x[0] - 2.0).powi(2), vec![2.0 * (x[0] - 2.0)]))
        };
        let m = minimize_box(
            ValueAndGradient::new(partial),
            &[0.0],
            &[-5.0],
            &[5.0],
            &opts,
        )
        .expect("min");
        println!("failing region: {:?}, x {:?}", m.termination, m.x);
        assert!(m.x[0] <= 1.0 && m.x[0] > 0.99, "{:?}", m.x);
        // An error at the start is returned.
        assert_eq!(
            minimize_box(
                ValueAndGradient::new(partial),
                &[3.0],
                &[-5.0],
                &[5.0],
                &opts
            )
            .map(|m| m.x),
            Err(Error::invalid("x", Problem::OutOfRange))
        );
    }

    /// Maximum-likelihood fit of an ARD GP: the best start is a bounded local maximum
    /// (small projected gradient, no better point a small step away along any
    /// coordinate), not worse than any start's starting point, and identical with two
    /// threads.
    #[test]
    fn gp_fit_reaches_a_bounded_maximum() {
        const N: usize = 40;
        const D: usize = 3;
        let (x, y) = data::<N, D>(5);
        let set = TrainingSet::new(&flat(&x), &y, D).expect("set");
        let opts = TrainOptions::default();
        let lower: Vec<f64> = [1e-3, 1e-2, 1e-2, 1e-2, 1e-8]
            .iter()
            .map(|v| f64::ln(*v))
            .collect();
        let upper: Vec<f64> = [1e3, 1e3, 1e3, 1e3, 1.0]
            .iter()
            .map(|v| f64::ln(*v))
            .collect();
        let starts = vec![
            vec![0.0, 0.0, 0.0, 0.0, (1e-2f64).ln()],
            vec![2.0, -3.0, 4.0, 1.0, -10.0],
            vec![-5.0, 5.0, -1.0, 6.0, -1.0],
        ];
        let one = fit_hyperparameters(
            &set,
            KernelKind::Ard,
            &opts,
            &starts,
            &lower,
            &upper,
            &FitOptions::default(),
        )
        .expect("fit");
        let two = fit_hyperparameters(
            &set,
            KernelKind::Ard,
            &opts,
            &starts,
            &lower,
            &upper,
            &FitOptions {
                threads: 2,
                ..FitOptions::default()
            },
        )
        .expect("fit");
        assert_eq!(one, two);
        let lml = |t: &[f64]| {
            log_marginal_likelihood(
                &set,
                &TrainHyper::from_log(KernelKind::Ard, D, t).expect("theta"),
                &opts,
            )
            .expect("lml")
        };
        for (s, r) in starts.iter().zip(&one.starts) {
            let r = r.as_ref().expect("outcome");
            println!(
                "start {s:?}: lml {:.9}, {:?}, {} iterations, {} evaluations",
                r.log_marginal_likelihood, r.termination, r.iterations, r.evaluations
            );
            assert!(r.log_marginal_likelihood >= lml(s));
            assert!(r.log_marginal_likelihood <= one.log_marginal_likelihood);
            assert_eq!(r.log_marginal_likelihood, lml(&r.theta));
            // The fit's objective reuses the value call's factorisation for the gradient
            // and skips it at rejected trials: the same run as the plain likelihood-and-
            // gradient function gives, with fewer gradients.
            let plain = minimize_box(
                ValueAndGradient::new(|t: &[f64]| {
                    let h = TrainHyper::from_log(KernelKind::Ard, D, t)?;
                    let (v, g) = log_marginal_likelihood_and_gradient(&set, &h, &opts)?;
                    Ok::<_, TrainError>((-v, g.iter().map(|x| -x).collect()))
                }),
                s,
                &lower,
                &upper,
                &FitOptions::default().optimiser,
            )
            .expect("plain run");
            assert_eq!((&plain.x, plain.evaluations), (&r.theta, r.evaluations));
            assert_eq!(-plain.value, r.log_marginal_likelihood);
            // A gradient at the start and at every accepted step, none at rejected trials.
            assert!(r.gradient_evaluations > r.iterations);
            assert!(r.gradient_evaluations <= r.evaluations);
        }
        let count = |f: fn(&uam_core::train::StartOutcome) -> usize| -> usize {
            one.starts
                .iter()
                .map(|r| f(r.as_ref().expect("outcome")))
                .sum()
        };
        assert!(count(|r| r.gradient_evaluations) < count(|r| r.evaluations));
        let best = &one.theta;
        let (_, grad) = log_marginal_likelihood_and_gradient(
            &set,
            &TrainHyper::from_log(KernelKind::Ard, D, best).expect("theta"),
            &opts,
        )
        .expect("gradient");
        for p in 0..best.len() {
            let at_bound = best[p] <= lower[p] || best[p] >= upper[p];
            if !at_bound {
                assert!(grad[p].abs() < 1e-4, "θ[{p}] gradient {}", grad[p]);
            }
            for step in [-1e-4, 1e-4] {
                let mut t = best.clone();
                t[p] = (t[p] + step).clamp(lower[p], upper[p]);
                assert!(
                    lml(&t) <= one.log_marginal_likelihood + 1e-9,
                    "θ[{p}] {step}"
                );
            }
        }
        // A start where K_y cannot be factored is reported, and the others still run.
        let mut bad = starts.clone();
        bad.insert(0, vec![700.0, 0.0, 0.0, 0.0, 700.0]);
        let wide = vec![800.0; 5];
        let fit = fit_hyperparameters(
            &set,
            KernelKind::Ard,
            &opts,
            &bad,
            &lower,
            &wide,
            &FitOptions::default(),
        );
        match fit {
            Ok(f) => assert!(f.best > 0),
            Err(e) => panic!("{e}"),
        }
        assert!(matches!(
            fit_hyperparameters(
                &set,
                KernelKind::Ard,
                &opts,
                &[],
                &lower,
                &upper,
                &FitOptions::default()
            ),
            Err(TrainError::Invalid(_))
        ));
    }
}
