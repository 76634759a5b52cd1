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
//! * latent variance ([`VarianceKind::Latent`]): output_scale² · (σ_f² − vᵀv), v = L⁻¹ k*,
//!   clipped at zero — the uncertainty of the disturbance itself;
//! * predictive variance ([`VarianceKind::Predictive`]): the latent variance plus
//!   output_scale² · σ_n² — the spread of a new noisy measurement. The numerical jitter is
//!   not noise and is not added.
//!
//! # Jitter
//!
//! [`GaussianProcess::fit`] first factors K + σ_n² I without jitter. If the factorisation
//! fails, or a pivot L_jj² falls below [`pivot_floor`] (the matrix is numerically
//! singular, e.g. duplicated inputs with tiny noise), it retries with a diagonal jitter
//! of σ_f² · max([`JITTER_START`], ε) · [`JITTER_GROWTH`]^k, k = 0, 1, …, while that is at
//! most σ_f² · [`JITTER_MAX`] (ε: machine epsilon of `T`; for `f64` this is 1e-10 σ_f²,
//! 1e-9 σ_f², …, 1e-2 σ_f²). The jitter used is recorded ([`GaussianProcess::jitter`]).
//! The trainer (crate `uam-train`) uses the same schedule
//! ([`jitter_schedule`]).
//!
//! # Normalisation floor
//!
//! [`Normalisation::standardise`] uses the population mean and standard deviation. A
//! standard deviation at or below √ε · max(1, |mean|) (constant targets, a constant input)
//! is replaced by a scale of 1, so nothing is divided by zero; see [`standardise_values`].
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
use crate::{Real, c};
use nalgebra::SVector;

/// First jitter tried, relative to σ_f² (raised to the machine epsilon of the scalar type
/// when that is larger, as for `f32`).
pub const JITTER_START: f64 = 1e-10;
/// Factor between two successive jitters.
pub const JITTER_GROWTH: f64 = 10.0;
/// Largest jitter tried, relative to σ_f²; beyond it the kernel matrix is reported as not
/// positive definite.
pub const JITTER_MAX: f64 = 1e-2;

/// Which form the squared-exponential kernel takes. `#[repr(u8)]` with `Isotropic = 0`,
/// so that a zero byte is a valid value (see [`GaussianProcess`] on zeroed storage).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum KernelKind {
    /// One length scale shared by every input (paper eq. 43).
    Isotropic = 0,
    /// One length scale per input (automatic relevance determination).
    Ard,
}

/// Length scales of the squared-exponential kernel, in normalised input units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kernel<T: Real, const D: usize> {
    /// One length scale ℓ for every input (paper eq. 43).
    Isotropic {
        /// ℓ > 0.
        length_scale: T,
    },
    /// One length scale ℓ_k > 0 per input.
    Ard {
        /// (ℓ_1, …, ℓ_D).
        length_scales: SVector<T, D>,
    },
}

impl<T: Real, const D: usize> Kernel<T, D> {
    /// Isotropic or ARD.
    pub fn kind(&self) -> KernelKind {
        match self {
            Kernel::Isotropic { .. } => KernelKind::Isotropic,
            Kernel::Ard { .. } => KernelKind::Ard,
        }
    }

    /// The length scales as a vector (all equal for the isotropic kernel).
    pub fn length_scales(&self) -> SVector<T, D> {
        match *self {
            Kernel::Isotropic { length_scale } => SVector::repeat(length_scale),
            Kernel::Ard { length_scales } => length_scales,
        }
    }

    /// The length scales, checked finite and strictly positive (field `"length_scale"` or
    /// `"length_scales"`).
    pub fn validated_length_scales(&self) -> Result<SVector<T, D>, Error> {
        match *self {
            Kernel::Isotropic { length_scale } => {
                positive("length_scale", length_scale)?;
                Ok(SVector::repeat(length_scale))
            }
            Kernel::Ard { length_scales } => {
                for &l in length_scales.iter() {
                    positive("length_scales", l)?;
                }
                Ok(length_scales)
            }
        }
    }
}

/// Kernel hyperparameters, all in normalised units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hyperparameters<T: Real, const D: usize> {
    /// Length scales.
    pub kernel: Kernel<T, D>,
    /// Signal variance σ_f² > 0.
    pub signal_variance: T,
    /// Noise variance σ_n² ≥ 0 (zero: noise-free interpolation, regularised by jitter only).
    pub noise_variance: T,
}

impl<T: Real, const D: usize> Hyperparameters<T, D> {
    /// Check every field; returns the length scales as a vector.
    pub fn validated(&self) -> Result<SVector<T, D>, Error> {
        let ell = self.kernel.validated_length_scales()?;
        positive("signal_variance", self.signal_variance)?;
        if finite("noise_variance", self.noise_variance)? < T::zero() {
            return Err(Error::invalid("noise_variance", Problem::Negative));
        }
        Ok(ell)
    }
}

/// Affine normalisation of inputs and output: x̃ = (x − offset) / scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalisation<T: Real, const D: usize> {
    /// Per-input offset (finite).
    pub input_offset: SVector<T, D>,
    /// Per-input scale (finite, > 0).
    pub input_scale: SVector<T, D>,
    /// Output offset (finite); the prior mean of the de-normalised output.
    pub output_offset: T,
    /// Output scale (finite, > 0).
    pub output_scale: T,
}

impl<T: Real, const D: usize> Normalisation<T, D> {
    /// No normalisation: offsets 0, scales 1 (zero prior mean, as the paper).
    pub fn identity() -> Self {
        Normalisation {
            input_offset: SVector::zeros(),
            input_scale: SVector::repeat(T::one()),
            output_offset: T::zero(),
            output_scale: T::one(),
        }
    }

    /// Standardise each input and the output to zero mean and unit (population) standard
    /// deviation over the data set, with the floor of [`standardise_values`].
    pub fn standardise(inputs: &[[T; D]], targets: &[T]) -> Result<Self, Error> {
        check_data(inputs, targets)?;
        let mut norm = Self::identity();
        for k in 0..D {
            let (mean, scale) = standardise_values(inputs.iter().map(|row| row[k]));
            norm.input_offset[k] = mean;
            norm.input_scale[k] = scale;
        }
        let (mean, scale) = standardise_values(targets.iter().copied());
        norm.output_offset = mean;
        norm.output_scale = scale;
        Ok(norm)
    }

    /// Check every field (fields `"input_offset"`, `"input_scale"`, `"output_offset"`,
    /// `"output_scale"`).
    pub fn validated(self) -> Result<Self, Error> {
        for &o in self.input_offset.iter() {
            finite("input_offset", o)?;
        }
        for &s in self.input_scale.iter() {
            positive("input_scale", s)?;
        }
        finite("output_offset", self.output_offset)?;
        positive("output_scale", self.output_scale)?;
        Ok(self)
    }
}

/// Population mean and standard deviation of `values`, returned as (offset, scale).
///
/// Floor: a standard deviation at or below √ε · max(1, |mean|) (ε the machine epsilon of
/// `T`) is replaced by 1, so constant data is only shifted. An empty sequence gives (0, 1).
/// The sums run in sequence order, so the `f64` trainer and the core give bit-identical
/// normalisations of the same data.
pub fn standardise_values<T: Real, I: Iterator<Item = T> + Clone>(values: I) -> (T, T) {
    let mut n = T::zero();
    let mut sum = T::zero();
    for v in values.clone() {
        sum += v;
        n += T::one();
    }
    if n == T::zero() {
        return (T::zero(), T::one());
    }
    let mean = sum / n;
    let mut ss = T::zero();
    for v in values {
        let d = v - mean;
        ss += d * d;
    }
    let std = (ss / n).sqrt();
    let floor = T::default_epsilon().sqrt() * mean.abs().max(T::one());
    (mean, if std > floor { std } else { T::one() })
}

/// Squared-exponential covariance σ_f² exp(−½ Σ_k (a_k − b_k)² / ℓ_k²) of two (normalised)
/// points. The slices are zipped: they should have the same length. The exponential is
/// [`Real::exp_nonpositive`], the one prediction uses, so that the kernel matrix and the
/// kernel vector at a training point agree exactly.
pub fn squared_exponential<T: Real>(
    signal_variance: T,
    a: &[T],
    b: &[T],
    length_scales: &[T],
) -> T {
    let mut s = T::zero();
    for ((&ak, &bk), &lk) in a.iter().zip(b).zip(length_scales) {
        let d = (ak - bk) / lk;
        s += d * d;
    }
    signal_variance * (-(s * c::<T>(0.5))).exp_nonpositive()
}

/// The jitters tried in turn when factoring K + σ_n² I (see the module docs): 0 first,
/// then σ_f² · max([`JITTER_START`], ε) · [`JITTER_GROWTH`]^k up to σ_f² · [`JITTER_MAX`].
pub fn jitter_schedule<T: Real>(signal_variance: T) -> JitterSchedule<T> {
    let start = c::<T>(JITTER_START).max(T::default_epsilon());
    JitterSchedule {
        next: Some(T::zero()),
        first: signal_variance * start,
        max: signal_variance * c::<T>(JITTER_MAX),
    }
}

/// Iterator returned by [`jitter_schedule`].
#[derive(Debug, Clone, Copy)]
pub struct JitterSchedule<T> {
    next: Option<T>,
    first: T,
    max: T,
}

impl<T: Real> Iterator for JitterSchedule<T> {
    type Item = T;
    fn next(&mut self) -> Option<T> {
        let current = self.next?;
        let following = if current == T::zero() {
            self.first
        } else {
            current * c::<T>(JITTER_GROWTH)
        };
        // A NaN (or overflow) ends the schedule too: the comparisons are false.
        self.next = if following <= self.max && following > T::zero() {
            Some(following)
        } else {
            None
        };
        Some(current)
    }
}

/// Smallest acceptable squared pivot L_jj² of the factor of an `n`×`n` kernel matrix whose
/// diagonal is `diagonal` (σ_f² + σ_n² + jitter): n · ε · diagonal. A smaller pivot means
/// the matrix is numerically singular, and the factorisation is retried with more jitter.
pub fn pivot_floor<T: Real>(n: usize, diagonal: T) -> T {
    c::<T>(n as f64) * T::default_epsilon() * diagonal
}

/// Which posterior variance to return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarianceKind {
    /// Variance of the latent function f(x*) (the disturbance itself), eq. 51 corrected.
    Latent,
    /// Variance of a new noisy observation y* = f(x*) + ε: latent plus σ_n².
    Predictive,
}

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
#[derive(Clone, PartialEq)]
pub struct GaussianProcess<T: Real, const CAP: usize, const D: usize> {
    /// Number of training points n.
    n: usize,
    /// Number of inputs used.
    dim: usize,
    /// Normalised training inputs x̃, one row per point (zero from `dim` on).
    inputs: [[T; D]; CAP],
    /// Scaled inputs z_ik = x̃_ik / (√2 ℓ_k), input by input: `by_input[k]` holds input k
    /// of every point, so the kernel vector is `dim` passes over contiguous arrays.
    by_input: [[T; CAP]; D],
    /// Normalised targets ỹ (kept so that α can follow the window).
    targets: [T; CAP],
    /// Lower Cholesky factor of K + (σ_n² + jitter) I by columns: `cholesky[j][i]` = L_ij.
    /// Everything outside the n × n lower triangle is zero.
    cholesky: [[T; CAP]; CAP],
    /// 1 / L_jj.
    inv_diagonal: [T; CAP],
    /// α = K_y⁻¹ ỹ.
    alpha: [T; CAP],
    /// output_scale · σ_f² · α: the mean is output_offset + Σ w_i exp(−|z* − z_i|²).
    weights: [T; CAP],
    /// 1 / (√2 · input_scale · ℓ): maps a raw query onto the scaled inputs.
    query_scale: SVector<T, D>,
    kind: KernelKind,
    length_scales: SVector<T, D>,
    signal_variance: T,
    noise_variance: T,
    jitter: T,
    normalisation: Normalisation<T, D>,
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

fn check_data<T: Real, const D: usize>(inputs: &[[T; D]], targets: &[T]) -> Result<(), Error> {
    if inputs.len() != targets.len() {
        return Err(Error::invalid("targets", Problem::WrongSize));
    }
    for row in inputs {
        for &v in row {
            finite("inputs", v)?;
        }
    }
    for &v in targets {
        finite("targets", v)?;
    }
    Ok(())
}

impl<T: Real, const CAP: usize, const D: usize> GaussianProcess<T, CAP, D> {
    /// Every field zero: what zero-filled storage holds (no points, dim 0, predicts 0).
    fn zeroed() -> Self {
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
    fn reset(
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
    fn store_point(&mut self, i: usize, x: &[T; D], y: T) {
        let root_two = c::<T>(2.0).sqrt();
        for (k, &xk) in x.iter().enumerate() {
            let v = if k < self.dim { xk } else { T::zero() };
            self.inputs[i][k] = v;
            self.by_input[k][i] = v / (root_two * self.length_scales[k]);
        }
        self.targets[i] = y;
    }

    /// K_ij + δ_ij (σ_n² + jitter) between stored points i and j.
    fn kernel_entry(&self, i: usize, j: usize) -> T {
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
    fn factor_in_place(&mut self) -> bool {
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
    fn refresh_alpha(&mut self) {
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

    fn try_load_parts(&mut self, parts: &ModelParts<'_, T, D>) -> Result<(), Error> {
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

    /// Add the point (`x`, `y`) in raw units (the first `dim` entries of `x` are used) by
    /// extending the Cholesky factor with one row: L l = k(X, x̃) and
    /// L_nn = √(k(x̃, x̃) + σ_n² + jitter − lᵀl); then α by two triangular solves.
    /// O(n·dim + n²), no refactorisation, no allocation.
    ///
    /// Errors, the model unchanged: `"points"` [`Problem::WrongSize`] when the model is
    /// full; `"x"` or `"y"` not finite; `"x"` [`Problem::NotPositiveDefinite`] when the new
    /// pivot falls at or below [`pivot_floor`] (the point duplicates what the model holds
    /// so closely, for this noise, that the factor would lose positive definiteness).
    pub fn append(&mut self, x: &SVector<T, D>, y: T) -> Result<(), Error> {
        self.append_point(x, y)?;
        self.refresh_alpha();
        Ok(())
    }

    /// Remove point `index` (0 = the first stored, the oldest of a window). Deleting row
    /// and column `index` of K_y leaves the factor's leading block as it is and turns the
    /// trailing block into the factor of L₃₃L₃₃ᵀ + l lᵀ (l: column `index` below the
    /// diagonal), a rank-one *update* (not a downdate), done by the classical recurrence
    /// r = √(L_kk² + l_k²) column by column: no square root of a difference, so no
    /// cancellation and no loss of positive definiteness. Then α by two triangular solves.
    /// O((n − index)² + n²), no allocation.
    ///
    /// Errors, the model unchanged: `"index"` [`Problem::OutOfRange`] when index ≥ n.
    pub fn remove(&mut self, index: usize) -> Result<(), Error> {
        self.remove_point(index)?;
        self.refresh_alpha();
        Ok(())
    }

    /// One window slide: [`Self::append`] the point (`x`, `y`), then [`Self::remove`] the
    /// point that was at `index` before, with α updated once. Needs one free slot
    /// (n < `CAP`). O(n·dim + n²).
    ///
    /// Errors, the model unchanged: those of `append`, and `"index"`
    /// [`Problem::OutOfRange`] when index ≥ n.
    pub fn slide(&mut self, x: &SVector<T, D>, y: T, index: usize) -> Result<(), Error> {
        if index >= self.n {
            return Err(Error::invalid("index", Problem::OutOfRange));
        }
        self.append_point(x, y)?;
        self.remove_point(index)?;
        self.refresh_alpha();
        Ok(())
    }

    fn append_point(&mut self, x: &SVector<T, D>, y: T) -> Result<(), Error> {
        let n = self.n;
        if n >= CAP {
            return Err(Error::invalid("points", Problem::WrongSize));
        }
        for &v in &x.as_slice()[..self.dim] {
            finite("x", v)?;
        }
        finite("y", y)?;
        let mut l = [T::zero(); CAP];
        self.unit_kernel(x, Some(&mut l));
        for v in &mut l[..n] {
            *v *= self.signal_variance;
        }
        let ltl = forward_substitution_norm(&self.cholesky, &self.inv_diagonal, n, &mut l);
        let diagonal = self.signal_variance + self.noise_variance + self.jitter;
        let pivot = diagonal - ltl;
        // Written so that NaN is refused too.
        let acceptable = pivot > pivot_floor(n + 1, diagonal);
        if !acceptable {
            return Err(Error::invalid("x", Problem::NotPositiveDefinite));
        }
        let norm = self.normalisation;
        let xn: [T; D] =
            core::array::from_fn(|k| (x[k] - norm.input_offset[k]) / norm.input_scale[k]);
        self.store_point(n, &xn, (y - norm.output_offset) / norm.output_scale);
        for (col, &lj) in self.cholesky.iter_mut().zip(&l[..n]) {
            col[n] = lj;
        }
        let d = pivot.sqrt();
        self.cholesky[n][n] = d;
        self.inv_diagonal[n] = T::one() / d;
        self.n = n + 1;
        Ok(())
    }

    fn remove_point(&mut self, index: usize) -> Result<(), Error> {
        let n = self.n;
        if index >= n {
            return Err(Error::invalid("index", Problem::OutOfRange));
        }
        let m = n - 1;
        // Columns before `index`: drop row `index` (the leading block is unchanged).
        for col in &mut self.cholesky[..index] {
            col.copy_within(index + 1..n, index);
            col[m] = T::zero();
        }
        // The column below the diagonal that the rank-one update adds back, in the new
        // row numbering.
        let mut v = [T::zero(); CAP];
        v[index..m].copy_from_slice(&self.cholesky[index][index + 1..n]);
        // Rank-one update of the trailing block fused with the shift: new column k (rows
        // k..m) comes from old column k + 1 (rows k + 1..n) and v.
        for k in index..m {
            let (left, right) = self.cholesky.split_at_mut(k + 1);
            let (dst, src) = (&mut left[k], &right[0]);
            let lkk = src[k + 1];
            let vk = v[k];
            let r = (lkk * lkk + vk * vk).sqrt();
            let inv_lkk = T::one() / lkk;
            let (cos, sin) = (r * inv_lkk, vk * inv_lkk);
            let inv_cos = lkk / r;
            dst[k] = r;
            for ((out, &lik), vi) in dst[k + 1..m]
                .iter_mut()
                .zip(&src[k + 2..n])
                .zip(&mut v[k + 1..m])
            {
                let updated = (lik + sin * *vi) * inv_cos;
                *vi = cos * *vi - sin * updated;
                *out = updated;
            }
            dst[m] = T::zero();
            self.inv_diagonal[k] = T::one() / r;
        }
        self.cholesky[m].fill(T::zero());
        self.inputs.copy_within(index + 1..n, index);
        self.inputs[m] = [T::zero(); D];
        self.targets.copy_within(index + 1..n, index);
        self.targets[m] = T::zero();
        self.inv_diagonal[m] = T::zero();
        for row in &mut self.by_input {
            row.copy_within(index + 1..n, index);
            row[m] = T::zero();
        }
        self.n = m;
        Ok(())
    }

    /// The index of the stored point most correlated with the raw input `x` (largest
    /// k(x̃_i, x̃)); 0 for an empty model or a NaN query. O(n·dim).
    pub fn most_correlated(&self, x: &SVector<T, D>) -> usize {
        let mut e = [T::zero(); CAP];
        self.unit_kernel(x, Some(&mut e));
        let mut best = 0;
        for (i, &ei) in e[..self.n].iter().enumerate() {
            if ei > e[best] {
                best = i;
            }
        }
        best
    }

    /// The query mapped onto the scaled inputs: (x − input_offset) / (√2 · input_scale · ℓ)
    /// (zero from `dim` on).
    #[inline(always)]
    fn scaled_query(&self, x: &SVector<T, D>) -> SVector<T, D> {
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
    fn unit_kernel(&self, x: &SVector<T, D>, e: Option<&mut [T; CAP]>) -> T {
        let z = self.scaled_query(x);
        if self.dim == D {
            self.kernel_blocks(&self.by_input, z.as_slice(), e)
        } else {
            self.kernel_blocks(&self.by_input[..self.dim], &z.as_slice()[..self.dim], e)
        }
    }

    #[inline(always)]
    fn kernel_blocks(&self, rows: &[[T; CAP]], z: &[T], mut e: Option<&mut [T; CAP]>) -> T {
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

    /// The normalised targets ỹ (n values).
    pub fn normalised_targets(&self) -> &[T] {
        &self.targets[..self.n]
    }

    /// Normalised training inputs, one row per point (n rows; zero from `dim` on).
    pub fn normalised_inputs(&self) -> &[[T; D]] {
        &self.inputs[..self.n]
    }
}

/// Solve L v = b in place for the leading n × n block of L (stored by columns, with
/// reciprocal diagonal `inv_diagonal`; `v` holds b on entry) and return vᵀv.
///
/// Column-oriented: after v_j is known, column j of L (contiguous) updates every v_i
/// below it, a loop that vectorises. Four columns per pass, so each v_i below the block
/// is loaded and stored once for four columns; within the block the 4×4 triangle is solved
/// directly. The rounding is that of the plain column-by-column substitution
/// (v_i − L_ij v_j − L_i,j+1 v_j+1 − …, left to right).
#[inline(always)]
fn forward_substitution_norm<T: Real, const CAP: usize>(
    l: &[[T; CAP]; CAP],
    inv_diagonal: &[T; CAP],
    n: usize,
    v: &mut [T; CAP],
) -> T {
    const B: usize = 4;
    let n = n.min(CAP);
    let mut vtv = T::zero();
    let mut j = 0;
    while j + B <= n {
        let (c0, c1, c2, c3) = (&l[j], &l[j + 1], &l[j + 2], &l[j + 3]);
        let v0 = v[j] * inv_diagonal[j];
        let v1 = (v[j + 1] - c0[j + 1] * v0) * inv_diagonal[j + 1];
        let v2 = (v[j + 2] - c0[j + 2] * v0 - c1[j + 2] * v1) * inv_diagonal[j + 2];
        let v3 =
            (v[j + 3] - c0[j + 3] * v0 - c1[j + 3] * v1 - c2[j + 3] * v2) * inv_diagonal[j + 3];
        v[j] = v0;
        v[j + 1] = v1;
        v[j + 2] = v2;
        v[j + 3] = v3;
        vtv += v0 * v0;
        vtv += v1 * v1;
        vtv += v2 * v2;
        vtv += v3 * v3;
        let below = j + B;
        for ((((vi, &a0), &a1), &a2), &a3) in v[below..n]
            .iter_mut()
            .zip(&c0[below..n])
            .zip(&c1[below..n])
            .zip(&c2[below..n])
            .zip(&c3[below..n])
        {
            *vi = *vi - a0 * v0 - a1 * v1 - a2 * v2 - a3 * v3;
        }
        j += B;
    }
    // The last n mod 4 columns, one at a time.
    while j < n {
        let col = &l[j];
        let vj = v[j] * inv_diagonal[j];
        v[j] = vj;
        vtv += vj * vj;
        for (vi, &a) in v[j + 1..n].iter_mut().zip(&col[j + 1..n]) {
            *vi -= a * vj;
        }
        j += 1;
    }
    vtv
}
