//! Gaussian-process disturbance model (section 3.2, eqs. 43-51 with the errata of the
//! project's paper notes): allocation-free prediction from up to a compile-time capacity
//! `CAP` of training points of up to `D` inputs, the counts set at run time, and a
//! sliding window (append a point, remove one) that never refactorises.
//!
//! # Model
//!
//! Squared-exponential kernel (eq. 43), isotropic or with one length scale per input
//! (ARD):
//!
//! k(a, b) = σ_f² exp(−½ Σ_k (a_k − b_k)² / ℓ_k²),
//!
//! evaluated on *normalised* inputs x̃ = (x − input_offset) / input_scale. Targets are
//! normalised the same way, ỹ = (y − output_offset) / output_scale, so σ_f², σ_n² and the
//! length scales are all in normalised units.
//!
//! With K_y = K + (σ_n² + jitter) I = L Lᵀ (lower Cholesky factor L) and α = K_y⁻¹ ỹ
//! (two triangular solves; no inverse is ever formed), the posterior at x* is (eqs. 50-51,
//! corrected)
//!
//! * mean: m(x*) = output_offset + output_scale · k*ᵀ α,
//! * latent variance ([`VarianceKind::Latent`](crate::gp::VarianceKind::Latent)): output_scale² · (σ_f² − vᵀv), v = L⁻¹ k*,
//!   clipped at zero — the uncertainty of the disturbance itself;
//! * predictive variance ([`VarianceKind::Predictive`](crate::gp::VarianceKind::Predictive)): the latent variance plus
//!   output_scale² · σ_n² — the spread of a new noisy measurement. The numerical jitter is
//!   not noise and is not added.
//!
//! # Jitter
//!
//! [`GaussianProcess::fit`] first factors K + σ_n² I without jitter. If the factorisation
//! fails, or a pivot L_jj² falls below [`pivot_floor`] (the matrix is numerically
//! singular, e.g. duplicated inputs with tiny noise), it retries with a diagonal jitter
//! of σ_f² · max([`JITTER_START`](crate::gp::kernel::JITTER_START), ε) · [`JITTER_GROWTH`](crate::gp::kernel::JITTER_GROWTH)^k, k = 0, 1, …, while that is at
//! most σ_f² · [`JITTER_MAX`](crate::gp::kernel::JITTER_MAX) (ε: machine epsilon of `T`; for `f64` this is 1e-10 σ_f²,
//! 1e-9 σ_f², …, 1e-2 σ_f²). The jitter used is recorded ([`GaussianProcess::jitter`]).
//! The trainer (crate `uam-train`) uses the same schedule
//! ([`jitter_schedule`]).
//!
//! # Normalisation floor
//!
//! [`Normalisation::standardise`] uses the population mean and standard deviation. A
//! standard deviation at or below √ε · max(1, |mean|) (constant targets, a constant input)
//! is replaced by a scale of 1, so nothing is divided by zero; see [`standardise_values`](crate::gp::kernel::standardise_values).
//!
//! # Memory
//!
//! A model is plain data, (CAP² + 4·CAP + 2·CAP·D + 4D + 5) scalars, two counts and the
//! kernel kind, whatever n; the Cholesky factor dominates. CAP = 50, D = 7: 27 488 bytes in
//! `f64`, 13 760 in `f32`; the Python bindings' CAP = 256, D = 18: 606 848 bytes in `f64`;
//! [`GaussianProcess::size_bytes`] gives the exact figure. Size the capacity for the
//! largest window the flight needs, not more: prediction costs O(n), memory O(CAP²).
//!
//! # Sliding window
//!
//! [`GaussianProcess::append`] extends the factor by one row (a forward substitution,
//! O(n²)); [`GaussianProcess::remove`] deletes a point, which leaves a rank-one *update*
//! of the trailing block of the factor (O(n²), no square root of a difference). Both keep
//! α = K_y⁻¹ ỹ consistent by two triangular solves, and both leave the model unchanged
//! when they refuse (full model, non-finite point, a point that would make the factor
//! lose positive definiteness, an index out of range).

use crate::error::{Error, Problem, finite, positive};
use crate::gp::Hyperparameters;
use crate::gp::KernelKind;
use crate::gp::Normalisation;
use crate::gp::check_data;
use crate::gp::jitter_schedule;
use crate::gp::pivot_floor;
use crate::gp::squared_exponential;
use crate::{Real, c};
use nalgebra::SVector;

/// A trained model as borrowed data: the input of [`GaussianProcess::from_parts`], and the
/// shape of the `const` data a flight computer includes. Nothing is copied until
/// `from_parts` loads it into a model's storage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelParts<'a, T: Real, const D: usize> {
    /// Number of inputs actually used, 1 ≤ dim ≤ D. Entries from `dim` on (in `inputs`,
    /// the length scales and the normalisation) are not used; they must still hold valid
    /// values (a length scale and an input scale of 1 and an offset of 0 do).
    pub dim: usize,
    /// Normalised training inputs, one row per point; n = `inputs.len()` ≥ 1.
    pub inputs: &'a [[T; D]],
    /// Lower Cholesky factor L of K + (σ_n² + jitter) I, row-major n × n; entries above
    /// the diagonal exactly zero, the diagonal strictly positive.
    pub cholesky_factor: &'a [T],
    /// α = (K + (σ_n² + jitter) I)⁻¹ ỹ for the normalised targets ỹ (n values).
    pub alpha: &'a [T],
    /// Kernel hyperparameters (normalised units).
    pub hyperparameters: Hyperparameters<T, D>,
    /// Input and output normalisation.
    pub normalisation: Normalisation<T, D>,
    /// Diagonal jitter that was added before factoring (≥ 0).
    pub jitter: T,
}

/// A Gaussian-process regression model holding up to `CAP` training points of up to `D`
/// inputs, ready to predict without allocating. The number of points n ≤ `CAP` and of
/// inputs dim ≤ `D` are set at run time; prediction costs O(n·dim) for the mean and
/// O(n·dim + n²/2) with the variance, whatever the capacity.
///
/// Build it with [`GaussianProcess::fit`] or [`GaussianProcess::from_parts`]; grow and
/// shrink it in flight with [`GaussianProcess::append`] and [`GaussianProcess::remove`]
/// (O(n²) each, no refactorisation). Large (`CAP`² scalars for the factor), so not `Copy`.
///
/// Zeroed storage: all-zero bytes are a valid value of this type (an empty model that
/// predicts zero), because every field is an integer, a scalar, an array or vector of
/// scalars, or a [`KernelKind`] (`#[repr(u8)]`, `Isotropic = 0`). Storage that is not on
/// the stack (a C caller's, in uam-ffi) is zero-filled and then loaded in place with
/// [`GaussianProcess::load_parts`], so that no model-sized value is ever on the stack.
/// Keep it so: a field with invalid zero bytes (a reference, `NonZero`, an enum without a
/// zero discriminant) would break uam-ffi (its tests check the enums).
///
/// # Example
///
/// Noise-free regression (σ_n² = 0, and no jitter needed) interpolates: at each training
/// point the posterior mean is the target and the latent variance vanishes. Far from the
/// data the model returns its prior: mean 0 and variance σ_f².
///
/// ```
/// use nalgebra::SVector;
/// use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation, VarianceKind};
///
/// fn main() -> Result<(), uam_core::Error> {
///     let inputs = [[-1.0], [-0.4], [0.3], [1.0], [1.8]];
///     let targets = [0.2, -0.5, 0.9, 0.1, -0.3];
///     let kernel = Kernel::Isotropic { length_scale: 0.7 };
///     let hyper = Hyperparameters { kernel, signal_variance: 1.0, noise_variance: 0.0 };
///     let gp = GaussianProcess::<f64, 8, 1>::fit(&inputs, &targets, hyper, Normalisation::identity())?;
///     assert_eq!((gp.len(), gp.jitter()), (5, 0.0));
///     for (x, &y) in inputs.iter().zip(&targets) {
///         let (mean, var) = gp.mean_and_variance(&SVector::from(*x), VarianceKind::Latent);
///         assert!((mean - y).abs() < 1e-9 && var.abs() < 1e-9);
///     }
///     let (mean, var) = gp.mean_and_variance(&SVector::from([50.0]), VarianceKind::Latent);
///     assert!(mean.abs() < 1e-12 && (var - 1.0).abs() < 1e-12);
///     Ok(())
/// }
/// ```
#[derive(Clone, PartialEq)]
pub struct GaussianProcess<T: Real, const CAP: usize, const D: usize> {
    /// Number of training points n.
    pub(crate) n: usize,
    /// Number of inputs used.
    pub(crate) dim: usize,
    /// Normalised training inputs x̃, one row per point (zero from `dim` on).
    pub(crate) inputs: [[T; D]; CAP],
    /// Scaled inputs z_ik = x̃_ik / (√2 ℓ_k), input by input: `by_input[k]` holds input k
    /// of every point, so the kernel vector is `dim` passes over contiguous arrays.
    pub(crate) by_input: [[T; CAP]; D],
    /// Normalised targets ỹ (kept so that α can follow the window).
    pub(crate) targets: [T; CAP],
    /// Lower Cholesky factor of K + (σ_n² + jitter) I by columns: `cholesky[j][i]` = L_ij.
    /// Everything outside the n × n lower triangle is zero.
    pub(crate) cholesky: [[T; CAP]; CAP],
    /// 1 / L_jj.
    pub(crate) inv_diagonal: [T; CAP],
    /// α = K_y⁻¹ ỹ.
    pub(crate) alpha: [T; CAP],
    /// output_scale · σ_f² · α: the mean is output_offset + Σ w_i exp(−|z* − z_i|²).
    pub(crate) weights: [T; CAP],
    /// 1 / (√2 · input_scale · ℓ): maps a raw query onto the scaled inputs.
    pub(crate) query_scale: SVector<T, D>,
    pub(crate) kind: KernelKind,
    pub(crate) length_scales: SVector<T, D>,
    pub(crate) signal_variance: T,
    pub(crate) noise_variance: T,
    pub(crate) jitter: T,
    pub(crate) normalisation: Normalisation<T, D>,
}

impl<T: Real, const CAP: usize, const D: usize> core::fmt::Debug for GaussianProcess<T, CAP, D> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("GaussianProcess")
            .field("points", &self.n)
            .field("capacity", &CAP)
            .field("dim", &self.dim)
            .field("kind", &self.kind)
            .field("length_scales", &&self.length_scales.as_slice()[..self.dim])
            .field("signal_variance", &self.signal_variance)
            .field("noise_variance", &self.noise_variance)
            .field("jitter", &self.jitter)
            .finish_non_exhaustive()
    }
}

impl<T: Real, const CAP: usize, const D: usize> GaussianProcess<T, CAP, D> {
    /// Every field zero: what zero-filled storage holds (no points, dim 0, predicts 0).
    pub(crate) fn zeroed() -> Self {
        const {
            assert!(
                CAP > 0 && D > 0,
                "a GaussianProcess needs CAP > 0 and D > 0"
            )
        };
        GaussianProcess {
            n: 0,
            dim: 0,
            inputs: [[T::zero(); D]; CAP],
            by_input: [[T::zero(); CAP]; D],
            targets: [T::zero(); CAP],
            cholesky: [[T::zero(); CAP]; CAP],
            inv_diagonal: [T::zero(); CAP],
            alpha: [T::zero(); CAP],
            weights: [T::zero(); CAP],
            query_scale: SVector::zeros(),
            kind: KernelKind::Isotropic,
            length_scales: SVector::zeros(),
            signal_variance: T::zero(),
            noise_variance: T::zero(),
            jitter: T::zero(),
            normalisation: Normalisation {
                input_offset: SVector::zeros(),
                input_scale: SVector::zeros(),
                output_offset: T::zero(),
                output_scale: T::zero(),
            },
        }
    }

    /// Make this model one with no points and the given configuration, in place (it
    /// predicts the prior). The configuration is validated first: on an error the model
    /// is unchanged. Every array is zero afterwards.
    pub(crate) fn reset(
        &mut self,
        dim: usize,
        hyperparameters: &Hyperparameters<T, D>,
        normalisation: Normalisation<T, D>,
        jitter: T,
    ) -> Result<(), Error> {
        if dim == 0 || dim > D {
            return Err(Error::invalid("dim", Problem::OutOfRange));
        }
        let ell = hyperparameters.validated()?;
        let norm = normalisation.validated()?;
        if finite("jitter", jitter)? < T::zero() {
            return Err(Error::invalid("jitter", Problem::Negative));
        }
        let root_two = c::<T>(2.0).sqrt();
        self.query_scale = SVector::<T, D>::from_fn(|k, _| {
            if k < dim {
                T::one() / (root_two * ell[k] * norm.input_scale[k])
            } else {
                T::zero()
            }
        });
        self.n = 0;
        self.dim = dim;
        for row in &mut self.inputs {
            row.fill(T::zero());
        }
        for row in &mut self.by_input {
            row.fill(T::zero());
        }
        self.targets.fill(T::zero());
        for col in &mut self.cholesky {
            col.fill(T::zero());
        }
        self.inv_diagonal.fill(T::zero());
        self.alpha.fill(T::zero());
        self.weights.fill(T::zero());
        self.kind = hyperparameters.kernel.kind();
        self.length_scales = ell;
        self.signal_variance = hyperparameters.signal_variance;
        self.noise_variance = hyperparameters.noise_variance;
        self.jitter = jitter;
        self.normalisation = norm;
        Ok(())
    }

    /// Store normalised input `x` (zero from `dim` on) and target `y` as point `i`.
    pub(crate) fn store_point(&mut self, i: usize, x: &[T; D], y: T) {
        let root_two = c::<T>(2.0).sqrt();
        for (k, &xk) in x.iter().enumerate() {
            let v = if k < self.dim { xk } else { T::zero() };
            self.inputs[i][k] = v;
            self.by_input[k][i] = v / (root_two * self.length_scales[k]);
        }
        self.targets[i] = y;
    }

    /// K_ij + δ_ij (σ_n² + jitter) between stored points i and j.
    pub(crate) fn kernel_entry(&self, i: usize, j: usize) -> T {
        let dim = self.dim;
        let k = squared_exponential(
            self.signal_variance,
            &self.inputs[i][..dim],
            &self.inputs[j][..dim],
            &self.length_scales.as_slice()[..dim],
        );
        if i == j {
            k + self.noise_variance + self.jitter
        } else {
            k
        }
    }

    /// Factor K + (σ_n² + jitter) I of the n stored points in place (left-looking, by
    /// columns). False when a squared pivot is at or below [`pivot_floor`] (or not a
    /// number); the factor is then garbage.
    pub(crate) fn factor_in_place(&mut self) -> bool {
        let n = self.n;
        let floor = pivot_floor(n, self.signal_variance + self.noise_variance + self.jitter);
        for j in 0..n {
            let mut col = [T::zero(); CAP];
            for (i, slot) in col.iter_mut().enumerate().take(n).skip(j) {
                *slot = self.kernel_entry(i, j);
            }
            for k in 0..j {
                let ljk = self.cholesky[k][j];
                for (slot, &lik) in col[j..n].iter_mut().zip(&self.cholesky[k][j..n]) {
                    *slot -= lik * ljk;
                }
            }
            let pivot = col[j];
            // Written so that NaN fails too.
            let acceptable = pivot > floor;
            if !acceptable {
                return false;
            }
            let d = pivot.sqrt();
            let inv = T::one() / d;
            let out = &mut self.cholesky[j];
            out[..j].fill(T::zero());
            out[j] = d;
            for (o, &v) in out[j + 1..n].iter_mut().zip(&col[j + 1..n]) {
                *o = v * inv;
            }
            out[n..].fill(T::zero());
            self.inv_diagonal[j] = inv;
        }
        for col in &mut self.cholesky[n..] {
            col.fill(T::zero());
        }
        true
    }

    /// α = L⁻ᵀ L⁻¹ ỹ by two triangular solves, and the prediction weights.
    pub(crate) fn refresh_alpha(&mut self) {
        let n = self.n;
        let mut a = self.targets;
        forward_substitution_norm(&self.cholesky, &self.inv_diagonal, n, &mut a);
        // Back substitution Lᵀ α = β: α_j = (β_j − Σ_{i>j} L_ij α_i) / L_jj, a dot
        // product with column j, summed in four lanes (i mod 4 from j + 1, combined
        // pairwise; a fixed order) so that it vectorises.
        for j in (0..n).rev() {
            let col = &self.cholesky[j][j + 1..n];
            let rest = &a[j + 1..n];
            let mut lanes = [T::zero(); 4];
            let mut chunks = col.chunks_exact(4).zip(rest.chunks_exact(4));
            for (l4, a4) in &mut chunks {
                for ((s, &l), &x) in lanes.iter_mut().zip(l4).zip(a4) {
                    *s += l * x;
                }
            }
            let done = col.len() - col.len() % 4;
            let mut s = (lanes[0] + lanes[2]) + (lanes[1] + lanes[3]);
            for (&l, &x) in col[done..].iter().zip(&rest[done..]) {
                s += l * x;
            }
            a[j] = (a[j] - s) * self.inv_diagonal[j];
        }
        a[n..].fill(T::zero());
        self.alpha = a;
        let weight = self.signal_variance * self.normalisation.output_scale;
        for (w, &ai) in self.weights.iter_mut().zip(&self.alpha) {
            *w = ai * weight;
        }
    }

    /// Fit the posterior to `inputs` (one row per point, n = `inputs.len()` ≤ `CAP`, all
    /// D inputs used) and `targets` in raw units, for the given hyperparameters
    /// (normalised units) and normalisation (use [`Normalisation::standardise`] or
    /// [`Normalisation::identity`]).
    ///
    /// Errors: more points than the capacity or a target count that differs
    /// ([`Problem::WrongSize`]), a non-finite input (`"inputs"`) or target (`"targets"`),
    /// an invalid hyperparameter or normalisation (named field), or `"kernel matrix"`
    /// [`Problem::NotPositiveDefinite`] when the jitter schedule (module docs) is exhausted.
    pub fn fit(
        inputs: &[[T; D]],
        targets: &[T],
        hyperparameters: Hyperparameters<T, D>,
        normalisation: Normalisation<T, D>,
    ) -> Result<Self, Error> {
        if inputs.len() > CAP || inputs.is_empty() {
            return Err(Error::invalid("inputs", Problem::WrongSize));
        }
        check_data(inputs, targets)?;
        let mut gp = Self::zeroed();
        gp.reset(D, &hyperparameters, normalisation, T::zero())?;
        let norm = gp.normalisation;
        for (i, (row, &y)) in inputs.iter().zip(targets).enumerate() {
            let x: [T; D] =
                core::array::from_fn(|k| (row[k] - norm.input_offset[k]) / norm.input_scale[k]);
            gp.store_point(i, &x, (y - norm.output_offset) / norm.output_scale);
        }
        gp.n = inputs.len();
        for jitter in jitter_schedule(gp.signal_variance) {
            gp.jitter = jitter;
            if gp.factor_in_place() {
                gp.refresh_alpha();
                return Ok(gp);
            }
        }
        Err(Error::invalid(
            "kernel matrix",
            Problem::NotPositiveDefinite,
        ))
    }

    /// Load a model computed elsewhere (by `crate::train`, feature `train`, or exported
    /// `const` data) and validate it.
    ///
    /// Checks, with the field named in the error: `"dim"` in 1..=D; `"inputs"` with 1 to
    /// `CAP` rows, `"cholesky_factor"` with n² and `"alpha"` with n values
    /// ([`Problem::WrongSize`]); hyperparameters and normalisation as in
    /// [`Hyperparameters::validated`] and [`Normalisation::validated`]; `"jitter"` finite
    /// and ≥ 0; `"inputs"` and `"alpha"` finite; `"cholesky_factor"` finite
    /// ([`Problem::NotFinite`]), exactly zero above the diagonal
    /// ([`Problem::NotLowerTriangular`]), with a strictly positive diagonal
    /// ([`Problem::NotPositive`]), and L Lᵀ equal to K + (σ_n² + jitter) I of the given
    /// inputs within √ε · (σ_f² + σ_n² + jitter) entry-wise ([`Problem::Inconsistent`]; a
    /// factor of another data set or other hyperparameters).
    pub fn from_parts(parts: &ModelParts<'_, T, D>) -> Result<Self, Error> {
        let mut gp = Self::zeroed();
        gp.load_parts(parts)?;
        Ok(gp)
    }

    /// [`Self::from_parts`] into this model's storage, in place: no model-sized value on
    /// the stack, for a model kept in storage of its own (a `static`, or a C caller's
    /// memory zero-filled first, see the type's docs). The same checks and the same
    /// model bit for bit. On an error the model holds no points (it predicts its prior,
    /// or zero if nothing valid was ever loaded) and should be loaded again.
    pub fn load_parts(&mut self, parts: &ModelParts<'_, T, D>) -> Result<(), Error> {
        let loaded = self.try_load_parts(parts);
        if loaded.is_err() {
            self.n = 0;
        }
        loaded
    }

    pub(crate) fn try_load_parts(&mut self, parts: &ModelParts<'_, T, D>) -> Result<(), Error> {
        let n = parts.inputs.len();
        if n == 0 || n > CAP {
            return Err(Error::invalid("inputs", Problem::WrongSize));
        }
        if parts.cholesky_factor.len() != n * n {
            return Err(Error::invalid("cholesky_factor", Problem::WrongSize));
        }
        if parts.alpha.len() != n {
            return Err(Error::invalid("alpha", Problem::WrongSize));
        }
        let gp = self;
        gp.reset(
            parts.dim,
            &parts.hyperparameters,
            parts.normalisation,
            parts.jitter,
        )?;
        for row in parts.inputs {
            for &v in &row[..parts.dim] {
                finite("inputs", v)?;
            }
        }
        for &a in parts.alpha {
            finite("alpha", a)?;
        }
        let l = parts.cholesky_factor;
        for &v in l {
            finite("cholesky_factor", v)?;
        }
        for i in 0..n {
            if l[i * n + i + 1..(i + 1) * n]
                .iter()
                .any(|&v| v != T::zero())
            {
                return Err(Error::invalid(
                    "cholesky_factor",
                    Problem::NotLowerTriangular,
                ));
            }
        }
        for j in 0..n {
            positive("cholesky_factor", l[j * n + j])?;
        }
        for (i, row) in parts.inputs.iter().enumerate() {
            gp.store_point(i, row, T::zero());
        }
        gp.n = n;
        let tolerance =
            T::default_epsilon().sqrt() * (gp.signal_variance + gp.noise_variance + gp.jitter);
        for j in 0..n {
            for i in j..n {
                let mut llt = T::zero();
                for k in 0..=j {
                    llt += l[i * n + k] * l[j * n + k];
                }
                // Written so that an overflow to infinity or NaN is rejected too.
                let matches = (llt - gp.kernel_entry(i, j)).abs() <= tolerance;
                if !matches {
                    return Err(Error::invalid("cholesky_factor", Problem::Inconsistent));
                }
            }
        }
        for j in 0..n {
            for i in j..n {
                gp.cholesky[j][i] = l[i * n + j];
            }
            gp.inv_diagonal[j] = T::one() / l[j * n + j];
        }
        // ỹ = L Lᵀ α, kept so that α can follow later appends and removals.
        let mut lt_alpha = [T::zero(); CAP];
        for (j, out) in lt_alpha.iter_mut().enumerate().take(n) {
            for i in j..n {
                *out += l[i * n + j] * parts.alpha[i];
            }
        }
        for i in 0..n {
            let mut y = T::zero();
            for k in 0..=i {
                y += l[i * n + k] * lt_alpha[k];
            }
            gp.targets[i] = y;
        }
        gp.alpha[..n].copy_from_slice(parts.alpha);
        let weight = gp.signal_variance * gp.normalisation.output_scale;
        for (w, &ai) in gp.weights.iter_mut().zip(&gp.alpha) {
            *w = ai * weight;
        }
        Ok(())
    }
}

/// Solve L v = b in place for the leading n × n block of L (stored by columns, with
/// reciprocal diagonal `inv_diagonal`; `v` holds b on entry) and return vᵀv.
///
/// Column-oriented: after v_j is known, column j of L (contiguous) updates every v_i
/// below it, a loop that vectorises. Eight columns per pass (then four, then one), so
/// each v_i below the block is loaded and stored once for eight columns; within the
/// block the triangle is solved directly. The rounding is that of the plain
/// column-by-column substitution (v_i − L_ij v_j − L_i,j+1 v_j+1 − …, left to right,
/// and vᵀv summed in order), whatever the blocks.
#[inline(always)]
pub(crate) fn forward_substitution_norm<T: Real, const CAP: usize>(
    l: &[[T; CAP]; CAP],
    inv_diagonal: &[T; CAP],
    n: usize,
    v: &mut [T; CAP],
) -> T {
    let n = n.min(CAP);
    let mut vtv = T::zero();
    let mut j = 0;
    while j + 8 <= n {
        substitute_block::<T, CAP, 8>(l, inv_diagonal, n, v, j, &mut vtv);
        j += 8;
    }
    if j + 4 <= n {
        substitute_block::<T, CAP, 4>(l, inv_diagonal, n, v, j, &mut vtv);
        j += 4;
    }
    while j < n {
        substitute_block::<T, CAP, 1>(l, inv_diagonal, n, v, j, &mut vtv);
        j += 1;
    }
    vtv
}

/// Columns j..j + B of [`forward_substitution_norm`] (j + B ≤ n ≤ CAP): the B × B
/// triangle, then every v_i below it updated by the B columns in one pass.
#[inline(always)]
fn substitute_block<T: Real, const CAP: usize, const B: usize>(
    l: &[[T; CAP]; CAP],
    inv_diagonal: &[T; CAP],
    n: usize,
    v: &mut [T; CAP],
    j: usize,
    vtv: &mut T,
) {
    let cols: [&[T; CAP]; B] = core::array::from_fn(|k| &l[j + k]);
    let mut solved = [T::zero(); B];
    for r in 0..B {
        let mut s = v[j + r];
        for k in 0..r {
            s -= cols[k][j + r] * solved[k];
        }
        solved[r] = s * inv_diagonal[j + r];
    }
    for (r, &x) in solved.iter().enumerate() {
        v[j + r] = x;
        *vtv += x * x;
    }
    for i in j + B..n {
        let mut s = v[i];
        for (col, &x) in cols.iter().zip(&solved) {
            s -= col[i] * x;
        }
        v[i] = s;
    }
}

#[cfg(test)]
mod tests {
    use super::forward_substitution_norm;
    use crate::{Real, c};
    use nalgebra::{SMatrix, SVector};
    use proptest::prelude::*;

    const CAP: usize = 24;

    /// The plain column-by-column substitution whose rounding the blocked one keeps.
    fn column_by_column<T: Real>(
        l: &[[T; CAP]; CAP],
        inv: &[T; CAP],
        n: usize,
        v: &mut [T; CAP],
    ) -> T {
        let mut vtv = T::zero();
        for j in 0..n {
            v[j] *= inv[j];
            vtv += v[j] * v[j];
            for i in j + 1..n {
                v[i] -= l[j][i] * v[j];
            }
        }
        vtv
    }

    fn case<T: Real>(
        n: usize,
        entries: &[f64],
        rhs: &[f64],
    ) -> ([[T; CAP]; CAP], [T; CAP], [T; CAP]) {
        let mut l = [[T::zero(); CAP]; CAP];
        let mut inv = [T::zero(); CAP];
        for j in 0..n {
            for i in j..n {
                let e = entries[j * CAP + i];
                // A diagonal in [0.5, 1.5], below it in [-1, 1] scaled down with n so the
                // solution stays of order one.
                l[j][i] = c(if i == j { 1.0 + 0.5 * e } else { e / n as f64 });
            }
            inv[j] = T::one() / l[j][j];
        }
        let b = core::array::from_fn(|i| c(rhs[i]));
        (l, inv, b)
    }

    /// Both substitutions of the case in `T`, (blocked, plain): each v, then vᵀv.
    fn both<T: Real>(n: usize, entries: &[f64], rhs: &[f64]) -> [[T; CAP + 1]; 2] {
        let (l, inv, b) = case::<T>(n, entries, rhs);
        let (mut blocked, mut plain) = (b, b);
        let vtv = forward_substitution_norm(&l, &inv, n, &mut blocked);
        let vtv_plain = column_by_column(&l, &inv, n, &mut plain);
        let joined =
            |v: &[T; CAP], vtv: T| core::array::from_fn(|i| if i < CAP { v[i] } else { vtv });
        [joined(&blocked, vtv), joined(&plain, vtv_plain)]
    }

    /// Equal bits, for values that are not NaN: equal, and zeros of the same sign.
    fn same_bits<T: Real>(a: &[T], b: &[T]) -> bool {
        a.iter()
            .zip(b)
            .all(|(&x, &y)| x == y && x.is_sign_negative() == y.is_sign_negative())
    }

    proptest! {
        // Every n up to the capacity (so every count of blocks of 8, of 4 and of single
        // columns): the blocked substitution is the plain one bit for bit, in f64 and
        // f32, and it solves L v = b (nalgebra's triangular solve, to rounding).
        #[test]
        fn blocked_substitution_is_the_plain_one_bit_for_bit(
            n in 0..=CAP,
            entries in proptest::collection::vec(-1.0f64..1.0, CAP * CAP),
            rhs in proptest::collection::vec(-1.0f64..1.0, CAP),
        ) {
            let [blocked, plain] = both::<f64>(n, &entries, &rhs);
            prop_assert!(same_bits(&blocked, &plain));
            let [blocked, plain] = both::<f32>(n, &entries, &rhs);
            prop_assert!(same_bits(&blocked, &plain));
            let (l, inv, b) = case::<f64>(n, &entries, &rhs);
            let mut v = b;
            forward_substitution_norm(&l, &inv, n, &mut v);
            // L in the leading block, the identity after it: the solution is v, then zeros.
            let dense = SMatrix::<f64, CAP, CAP>::from_fn(|i, j| match (i < n, i >= j) {
                (true, true) => l[j][i],
                _ => f64::from(u8::from(i == j)),
            });
            let rhs_n = SVector::<f64, CAP>::from_fn(|i, _| if i < n { b[i] } else { 0.0 });
            let solved = dense.solve_lower_triangular(&rhs_n);
            prop_assert!(solved.is_some());
            for (i, s) in solved.iter().flatten().enumerate().take(n) {
                prop_assert!((v[i] - s).abs() <= 1e-12 * (1.0 + s.abs()));
            }
        }
    }
}
