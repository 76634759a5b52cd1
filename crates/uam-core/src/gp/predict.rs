//! Prediction: the posterior mean and variance at a query, and the model's parts.

use crate::Real;
use crate::error::{Error, finite};
use crate::gp::GaussianProcess;
use crate::gp::Hyperparameters;
use crate::gp::Kernel;
use crate::gp::KernelKind;
use crate::gp::Normalisation;
use crate::gp::VarianceKind;
use crate::gp::forward_substitution_norm;
use nalgebra::SVector;

impl<T: Real, const CAP: usize, const D: usize> GaussianProcess<T, CAP, D> {
    /// The query mapped onto the scaled inputs: (x − input_offset) / (√2 · input_scale · ℓ)
    /// (zero from `dim` on).
    #[inline(always)]
    pub(crate) fn scaled_query(&self, x: &SVector<T, D>) -> SVector<T, D> {
        (x - self.normalisation.input_offset).component_mul(&self.query_scale)
    }

    /// The unit kernel vector e_i = exp(−½ |x̃* − x̃_i|²_ℓ) = exp(−|z* − z_i|²) at the raw
    /// query `x`, written to `e` when given (entries from n on untouched), and Σ_i w_i e_i.
    ///
    /// Eight points at a time: their squared distances accumulate in registers over the
    /// inputs (contiguous loads from `by_input`), go through the exponential together, and
    /// w_i e_i is added to eight running sums (lane i mod 8, combined pairwise at the
    /// end; a fixed order). Everything vectorises; the running sums also keep the compiler
    /// from vectorising across blocks instead of within them. When every input slot is
    /// used (dim = D) the loop over the inputs has a constant count and unrolls.
    #[inline(always)]
    pub(crate) fn unit_kernel(&self, x: &SVector<T, D>, e: Option<&mut [T; CAP]>) -> T {
        let z = self.scaled_query(x);
        if self.dim == D {
            self.kernel_blocks(&self.by_input, z.as_slice(), e)
        } else {
            self.kernel_blocks(&self.by_input[..self.dim], &z.as_slice()[..self.dim], e)
        }
    }

    #[inline(always)]
    pub(crate) fn kernel_blocks(
        &self,
        rows: &[[T; CAP]],
        z: &[T],
        mut e: Option<&mut [T; CAP]>,
    ) -> T {
        const B: usize = 8;
        let n = self.n;
        let mut acc = [T::zero(); B];
        let full = n - n % B;
        let mut base = 0;
        while base < full {
            let mut s = [T::zero(); B];
            for (row, &zk) in rows.iter().zip(z) {
                if let Some(block) = row[base..].first_chunk::<B>() {
                    for (si, &zik) in s.iter_mut().zip(block) {
                        let d = zik - zk;
                        *si += d * d;
                    }
                }
            }
            let mut block = [T::zero(); B];
            for (bi, &si) in block.iter_mut().zip(&s) {
                *bi = (-si).exp_nonpositive();
            }
            if let Some(w) = self.weights[base..].first_chunk::<B>() {
                for ((a, &wi), &bi) in acc.iter_mut().zip(w).zip(&block) {
                    *a += wi * bi;
                }
            }
            if let Some(out) = e
                .as_deref_mut()
                .and_then(|e| e[base..].first_chunk_mut::<B>())
            {
                *out = block;
            }
            base += B;
        }
        // The last n mod 8 points.
        let mut tail = T::zero();
        if full < n {
            let mut s = [T::zero(); B];
            for (row, &zk) in rows.iter().zip(z) {
                for (si, &zik) in s.iter_mut().zip(&row[full..n]) {
                    let d = zik - zk;
                    *si += d * d;
                }
            }
            for (i, (&si, &w)) in s.iter().zip(&self.weights[full..n]).enumerate() {
                let ei = (-si).exp_nonpositive();
                tail += w * ei;
                if let Some(e) = e.as_deref_mut() {
                    e[full + i] = ei;
                }
            }
        }
        let [a0, a1, a2, a3, a4, a5, a6, a7] = acc;
        (((a0 + a4) + (a2 + a6)) + ((a1 + a5) + (a3 + a7))) + tail
    }

    /// Posterior mean at the raw input `x` (its first `dim` entries), in output units:
    /// O(n·dim), no triangular solve.
    ///
    /// Infallible for speed: a NaN in `x` gives NaN (use [`Self::checked_mean`] to get an
    /// error instead); an infinite component gives the prior mean, the limit far from the
    /// data.
    pub fn mean(&self, x: &SVector<T, D>) -> T {
        self.normalisation.output_offset + self.unit_kernel(x, None)
    }

    /// Posterior mean and variance (of the kind asked for) at the raw input `x`, in output
    /// units (the variance in output units²). O(n·dim + n²/2): one forward substitution
    /// v = L⁻¹ k*. The mean is bit-identical to [`Self::mean`].
    ///
    /// Infallible for speed, like [`Self::mean`]; see [`Self::checked_mean_and_variance`].
    pub fn mean_and_variance(&self, x: &SVector<T, D>, kind: VarianceKind) -> (T, T) {
        let n = self.n;
        let mut v = [T::zero(); CAP];
        let we = self.unit_kernel(x, Some(&mut v));
        let mean = self.normalisation.output_offset + we;
        for vi in &mut v[..n] {
            *vi *= self.signal_variance;
        }
        let vtv = forward_substitution_norm(&self.cholesky, &self.inv_diagonal, n, &mut v);
        let mut var = (self.signal_variance - vtv).max(T::zero());
        if kind == VarianceKind::Predictive {
            var += self.noise_variance;
        }
        let s = self.normalisation.output_scale;
        (mean, var * s * s)
    }

    /// A bound on the change of the posterior mean between the raw inputs `x` and `y`:
    /// |μ(x) − μ(y)| ≤ √(2/e) · Σ_i |w_i| · ‖z(x) − z(y)‖, with z the scaled query
    /// (x − input_offset) / (√2 · input_scale · ℓ) and w_i the weights of the mean
    /// μ = m₀ + Σ w_i exp(−‖z − z_i‖²). Each term's gradient in z has the norm
    /// 2 r e^{−r²} (r = ‖z − z_i‖), at most √(2/e) (at r = 1/√2); the mean value theorem
    /// gives the rest. O(n + dim).
    pub fn mean_change_bound(&self, x: &SVector<T, D>, y: &SVector<T, D>) -> T {
        let dz = (x - y).component_mul(&self.query_scale);
        let distance = dz.as_slice()[..self.dim]
            .iter()
            .fold(T::zero(), |s, &d| s + d * d)
            .sqrt();
        let total = self.weights[..self.n]
            .iter()
            .fold(T::zero(), |s, &w| s + w.abs());
        (crate::c::<T>(2.0) / crate::c::<T>(core::f64::consts::E)).sqrt() * total * distance
    }

    /// [`Self::mean`], with `x` checked finite first (field `"x"`).
    pub fn checked_mean(&self, x: &SVector<T, D>) -> Result<T, Error> {
        for &v in &x.as_slice()[..self.dim] {
            finite("x", v)?;
        }
        Ok(self.mean(x))
    }

    /// [`Self::mean_and_variance`], with `x` checked finite first (field `"x"`).
    pub fn checked_mean_and_variance(
        &self,
        x: &SVector<T, D>,
        kind: VarianceKind,
    ) -> Result<(T, T), Error> {
        for &v in &x.as_slice()[..self.dim] {
            finite("x", v)?;
        }
        Ok(self.mean_and_variance(x, kind))
    }

    /// Prior variance of the latent function in output units², output_scale² · σ_f²: the
    /// posterior variance far from the data.
    pub fn prior_variance(&self) -> T {
        let s = self.normalisation.output_scale;
        self.signal_variance * s * s
    }

    /// Size of the model in bytes (`core::mem::size_of::<Self>()`), whatever n.
    pub const fn size_bytes() -> usize {
        core::mem::size_of::<Self>()
    }

    /// Number of training points n.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when the model holds no point (it then predicts the prior).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The most points the model can hold, `CAP`.
    pub const fn capacity(&self) -> usize {
        CAP
    }

    /// Number of inputs used.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Isotropic or ARD.
    pub fn kernel_kind(&self) -> KernelKind {
        self.kind
    }

    /// The hyperparameters (normalised units).
    pub fn hyperparameters(&self) -> Hyperparameters<T, D> {
        let kernel = match self.kind {
            KernelKind::Isotropic => Kernel::Isotropic {
                length_scale: self.length_scales[0],
            },
            KernelKind::Ard => Kernel::Ard {
                length_scales: self.length_scales,
            },
        };
        Hyperparameters {
            kernel,
            signal_variance: self.signal_variance,
            noise_variance: self.noise_variance,
        }
    }

    /// The input and output normalisation.
    pub fn normalisation(&self) -> &Normalisation<T, D> {
        &self.normalisation
    }

    /// Diagonal jitter added before factoring (0 when none was needed).
    pub fn jitter(&self) -> T {
        self.jitter
    }

    /// L_ij of the lower Cholesky factor of K + (σ_n² + jitter) I (zero above the diagonal
    /// and outside n × n).
    pub fn cholesky_entry(&self, i: usize, j: usize) -> T {
        match self.cholesky.get(j).and_then(|col| col.get(i)) {
            Some(&v) if i >= j => v,
            _ => T::zero(),
        }
    }

    /// α = (K + (σ_n² + jitter) I)⁻¹ ỹ (n values).
    pub fn alpha(&self) -> &[T] {
        &self.alpha[..self.n]
    }

    /// The smallest and the largest training target (de-normalised); None without points.
    /// O(n).
    pub fn target_range(&self) -> Option<(T, T)> {
        let targets = self.normalised_targets();
        let first = *targets.first()?;
        let (lo, hi) = targets
            .iter()
            .fold((first, first), |(lo, hi), &y| (lo.min(y), hi.max(y)));
        let norm = &self.normalisation;
        Some((
            norm.output_offset + norm.output_scale * lo,
            norm.output_offset + norm.output_scale * hi,
        ))
    }

    /// The normalised targets ỹ (n values).
    pub fn normalised_targets(&self) -> &[T] {
        &self.targets[..self.n]
    }

    /// Normalised training inputs, one row per point (n rows; zero from `dim` on).
    pub fn normalised_inputs(&self) -> &[[T; D]] {
        &self.inputs[..self.n]
    }
}
