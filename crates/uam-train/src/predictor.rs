//! Fast prediction for any number of points, with the core model's formulas.

use crate::likelihood::dot;
use crate::posterior::Posterior;
use faer::Mat;
use uam_core::Real;
use uam_core::error::{Error, Problem};

// ---------------------------------------------------------------- fast prediction, any n

/// Posterior prediction for any number of training points, from a [`Posterior`]: one
/// point (no allocation) or many (blocked, vectorised, the variance by one blocked
/// triangular solve per block). The same formulas as [`uam_core::gp::GaussianProcess`]:
/// mean = output_offset + Σ_i w_i exp(−|z* − z_i|²) with z = x̃ / (√2 ℓ) and
/// w = output_scale · σ_f² · α; latent variance output_scale² · (σ_f² − |L⁻¹ k*|²) clipped
/// at zero; predictive variance adds output_scale² · σ_n² (σ_n² the effective noise
/// variance, floor included; the jitter is not noise). The exponential is
/// [`uam_core::Real::exp_nonpositive`] (the core's), so results agree with the core model to about 1e-15 relative.
#[derive(Debug, Clone)]
pub struct Predictor {
    pub(crate) n: usize,
    pub(crate) d: usize,
    /// Scaled training inputs by input: row k (n values) holds z_ik for every point i.
    pub(crate) by_input: Vec<f64>,
    /// Scaled training inputs by point, row-major n × d.
    pub(crate) by_point: Vec<f64>,
    pub(crate) input_offset: Vec<f64>,
    /// 1 / (√2 · input_scale · ℓ).
    pub(crate) query_scale: Vec<f64>,
    pub(crate) weights: Vec<f64>,
    /// L, column-major.
    pub(crate) cholesky_cols: Vec<f64>,
    pub(crate) inv_diagonal: Vec<f64>,
    pub(crate) cholesky: Mat<f64>,
    pub(crate) signal_variance: f64,
    pub(crate) noise_variance: f64,
    pub(crate) output_offset: f64,
    pub(crate) output_scale: f64,
    pub(crate) arch: faer::traits::pulp::Arch,
}

/// Queries per block in [`Predictor::predict`]: the block's kernel matrix (n × 128
/// values) stays in cache.
const BLOCK: usize = 128;

impl Predictor {
    /// Precompute the scaled inputs and weights of `post`.
    ///
    /// Errors: a wrong-sized part (`"inputs"`, `"cholesky_factor"`, `"alpha"`,
    /// `"length_scales"`, `"input_offset"`, `"input_scale"` [`Problem::WrongSize`]), or
    /// `"cholesky_factor"` with a non-positive diagonal.
    pub fn new(post: &Posterior) -> Result<Self, Error> {
        let (n, d) = (post.n, post.d);
        if n == 0 || d == 0 || post.inputs.len() != n * d {
            return Err(Error::invalid("inputs", Problem::WrongSize));
        }
        if post.cholesky_factor.len() != n * n {
            return Err(Error::invalid("cholesky_factor", Problem::WrongSize));
        }
        if post.alpha.len() != n {
            return Err(Error::invalid("alpha", Problem::WrongSize));
        }
        if post.length_scales.len() != d {
            return Err(Error::invalid("length_scales", Problem::WrongSize));
        }
        if post.input_offset.len() != d {
            return Err(Error::invalid("input_offset", Problem::WrongSize));
        }
        if post.input_scale.len() != d {
            return Err(Error::invalid("input_scale", Problem::WrongSize));
        }
        let root_two = std::f64::consts::SQRT_2;
        let ell = &post.length_scales;
        let by_point: Vec<f64> = (0..n * d)
            .map(|idx| post.inputs[idx] / (root_two * ell[idx % d]))
            .collect();
        let mut by_input = vec![0.0; n * d];
        for i in 0..n {
            for k in 0..d {
                by_input[k * n + i] = by_point[i * d + k];
            }
        }
        let query_scale = (0..d)
            .map(|k| 1.0 / (root_two * ell[k] * post.input_scale[k]))
            .collect();
        let weights = post
            .alpha
            .iter()
            .map(|a| a * (post.signal_variance * post.output_scale))
            .collect();
        let cholesky = Mat::<f64>::from_fn(n, n, |i, j| {
            if i >= j {
                post.cholesky_factor[i * n + j]
            } else {
                0.0
            }
        });
        let mut cholesky_cols = vec![0.0; n * n];
        for j in 0..n {
            for i in j..n {
                cholesky_cols[j * n + i] = post.cholesky_factor[i * n + j];
            }
        }
        let mut inv_diagonal = Vec::with_capacity(n);
        for j in 0..n {
            let l = uam_core::error::positive("cholesky_factor", post.cholesky_factor[j * n + j])?;
            inv_diagonal.push(1.0 / l);
        }
        Ok(Predictor {
            n,
            d,
            by_input,
            by_point,
            input_offset: post.input_offset.clone(),
            query_scale,
            weights,
            cholesky_cols,
            inv_diagonal,
            cholesky,
            signal_variance: post.signal_variance,
            noise_variance: post.noise_variance,
            output_offset: post.output_offset,
            output_scale: post.output_scale,
            arch: faer::traits::pulp::Arch::new(),
        })
    }

    /// Number of training points.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: a model has at least one training point.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.d
    }

    /// z* = (x − input_offset) / (√2 · input_scale · ℓ) into `z`.
    #[inline(always)]
    pub(crate) fn scale_query(&self, x: &[f64], z: &mut [f64]) {
        for (((zk, &xk), &o), &s) in z
            .iter_mut()
            .zip(x)
            .zip(&self.input_offset)
            .zip(&self.query_scale)
        {
            *zk = (xk - o) * s;
        }
    }

    /// exp(−|z* − z_i|²) for every training point i, into `out` (length n).
    #[inline(always)]
    pub(crate) fn unit_kernel_one(&self, x: &[f64], out: &mut [f64]) {
        let d = self.d;
        let mut z = vec![0.0; d];
        self.scale_query(x, &mut z);
        for (o, zi) in out.iter_mut().zip(self.by_point.chunks_exact(d)) {
            let mut s = 0.0;
            for (a, b) in z.iter().zip(zi) {
                let diff = a - b;
                s += diff * diff;
            }
            *o = (-s).exp_nonpositive();
        }
    }

    /// Posterior mean at one raw point `x` (length d; not checked, see
    /// [`Self::checked_one`]).
    pub fn mean_one(&self, x: &[f64]) -> f64 {
        let d = self.d;
        let mut z = [0.0f64; 16];
        let mut acc = 0.0;
        if d <= z.len() {
            self.scale_query(x, &mut z[..d]);
            for (zi, &w) in self.by_point.chunks_exact(d).zip(&self.weights) {
                let mut s = 0.0;
                for (a, b) in z[..d].iter().zip(zi) {
                    let diff = a - b;
                    s += diff * diff;
                }
                acc += w * (-s).exp_nonpositive();
            }
        } else {
            let mut e = vec![0.0; self.n];
            self.unit_kernel_one(x, &mut e);
            acc = e.iter().zip(&self.weights).map(|(e, w)| e * w).sum();
        }
        self.output_offset + acc
    }

    /// Posterior mean and variance (of the given kind) at one raw point `x` (length d;
    /// not checked). Allocates one vector of length n.
    pub fn mean_and_variance_one(&self, x: &[f64], kind: uam_core::gp::VarianceKind) -> (f64, f64) {
        let n = self.n;
        let mut v = vec![0.0; n];
        self.unit_kernel_one(x, &mut v);
        let mut acc = 0.0;
        for (vi, &w) in v.iter_mut().zip(&self.weights) {
            acc += w * *vi;
            *vi *= self.signal_variance;
        }
        // Forward substitution L v = k*, column by column.
        let mut vtv = 0.0;
        for j in 0..n {
            let vj = v[j] * self.inv_diagonal[j];
            v[j] = vj;
            vtv += vj * vj;
            let col = &self.cholesky_cols[j * n..(j + 1) * n];
            for (vi, &l) in v[j + 1..].iter_mut().zip(&col[j + 1..]) {
                *vi -= l * vj;
            }
        }
        (self.output_offset + acc, self.finish_variance(vtv, kind))
    }

    #[inline(always)]
    pub(crate) fn finish_variance(&self, vtv: f64, kind: uam_core::gp::VarianceKind) -> f64 {
        let mut var = (self.signal_variance - vtv).max(0.0);
        if kind == uam_core::gp::VarianceKind::Predictive {
            var += self.noise_variance;
        }
        var * self.output_scale * self.output_scale
    }

    /// Check `x` (length d, finite; field `"x"`).
    pub fn checked_one(&self, x: &[f64]) -> Result<(), Error> {
        if x.len() != self.d {
            return Err(Error::invalid("x", Problem::WrongSize));
        }
        for &v in x {
            uam_core::error::finite("x", v)?;
        }
        Ok(())
    }

    /// Predict at `m` raw points (`inputs` row-major m × d): the means into `mean`
    /// (length m) and, when `variance` is given, the variances of the given kind into its
    /// slice (length m). Inputs are not checked for finiteness (NaN in, NaN out).
    ///
    /// Errors: `"inputs"`, `"mean"` or `"variance"` [`Problem::WrongSize`].
    pub fn predict(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        variance: Option<(&mut [f64], uam_core::gp::VarianceKind)>,
    ) -> Result<(), Error> {
        let (n, d) = (self.n, self.d);
        let m = mean.len();
        if m.checked_mul(d) != Some(inputs.len()) {
            return Err(Error::invalid("inputs", Problem::WrongSize));
        }
        let mut variance = variance;
        if let Some((v, _)) = &variance {
            if v.len() != m {
                return Err(Error::invalid("variance", Problem::WrongSize));
            }
        }
        let mut kernel = Mat::<f64>::zeros(n, BLOCK.min(m.max(1)));
        let mut z = vec![0.0; d];
        let mut start = 0;
        while start < m {
            let b = BLOCK.min(m - start);
            let rows = &inputs[start * d..(start + b) * d];
            // Kernel block, column q = query start + q; compiled for the best SIMD level.
            self.arch.dispatch(
                #[inline(always)]
                || {
                    for q in 0..b {
                        let x = &rows[q * d..(q + 1) * d];
                        self.scale_query(x, &mut z);
                        let col = kernel.col_as_slice_mut(q);
                        col.fill(0.0);
                        for (&zk, row) in z.iter().zip(self.by_input.chunks_exact(n)) {
                            for (c, &zi) in col.iter_mut().zip(row) {
                                let diff = zk - zi;
                                *c += diff * diff;
                            }
                        }
                        for c in col.iter_mut() {
                            *c = (-*c).exp_nonpositive();
                        }
                        let acc = dot(col, &self.weights);
                        mean[start + q] = self.output_offset + acc;
                    }
                },
            );
            if let Some((var, kind)) = variance.as_mut() {
                let sf2 = self.signal_variance;
                for q in 0..b {
                    for c in kernel.col_as_slice_mut(q) {
                        *c *= sf2;
                    }
                }
                faer::linalg::triangular_solve::solve_lower_triangular_in_place(
                    self.cholesky.as_ref(),
                    kernel.as_mut().subcols_mut(0, b),
                    faer::Par::Seq,
                );
                for q in 0..b {
                    let col = kernel.col_as_slice(q);
                    let vtv: f64 = col.iter().map(|v| v * v).sum();
                    var[start + q] = self.finish_variance(vtv, *kind);
                }
            }
            start += b;
        }
        Ok(())
    }
}
