//! Independent references for the GP tests of uam-core (`tests/gp.rs`) and of the trainer
//! (`uam-train`'s tests include this file by path): explicit kernel matrices, Gauss-Jordan
//! elimination with partial pivoting for the solves and an LU factorisation for the
//! determinant, written here with plain loops. Nothing here reuses the crates' numerics.
//! Each test crate uses a part of it.
#![allow(dead_code, clippy::needless_range_loop)]

// ---------------------------------------------------------------- independent reference

/// Small deterministic generator (SplitMix64), uniform in [-1, 1).
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Row-major flattening of point-major inputs, as the trainer takes them.
pub fn flat<const N: usize, const D: usize>(x: &[[f64; D]; N]) -> Vec<f64> {
    x.iter().flat_map(|r| r.iter().copied()).collect()
}

/// Raw data set: inputs with different offsets and spreads per column, a smooth target.
pub fn data<const N: usize, const D: usize>(seed: u64) -> ([[f64; D]; N], [f64; N]) {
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

pub fn query<const D: usize>(rng: &mut Rng) -> [f64; D] {
    core::array::from_fn(|k| 0.5 * k as f64 + (1.0 + k as f64) * 0.7 * rng.next())
}

/// Population mean and standard deviation, written out.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n;
    (m, var.sqrt())
}

pub fn se(sf2: f64, a: &[f64], b: &[f64], ell: &[f64]) -> f64 {
    let mut s = 0.0;
    for k in 0..a.len() {
        s += ((a[k] - b[k]) / ell[k]).powi(2);
    }
    sf2 * (-0.5 * s).exp()
}

/// Solve A X = B by Gauss-Jordan elimination with partial pivoting (A n×n, B n×m).
pub fn gauss_jordan(mut a: Vec<Vec<f64>>, mut b: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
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

/// log det A by Doolittle LU with partial pivoting (A must have a positive determinant).
pub fn lu_log_det(mut a: Vec<Vec<f64>>) -> f64 {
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
pub struct Naive {
    pub x: Vec<Vec<f64>>,
    pub y: Vec<f64>,
    pub ell: Vec<f64>,
    pub sf2: f64,
    pub ky: Vec<Vec<f64>>,
}

impl Naive {
    pub fn new(x: Vec<Vec<f64>>, y: Vec<f64>, ell: Vec<f64>, sf2: f64, diag_noise: f64) -> Self {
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

    pub fn predict(&self, xq: &[f64]) -> (f64, f64) {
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

    pub fn lml(&self) -> f64 {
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
pub fn naive_standardise<const N: usize, const D: usize>(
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

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

// ---------------------------------------------------------------- core vs reference
