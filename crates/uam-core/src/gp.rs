//! Gaussian-process disturbance model (section 3.2, eqs. 43-51 with the errata of the
//! project's paper notes): allocation-free prediction with a fixed number `N` of training
//! points of dimension `D`.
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
//! The trainer (`crate::train`, feature `train`) uses the same schedule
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
//! A model is plain data on the stack, (N² + 3N + 2ND + 4D + 6) scalars; the Cholesky
//! factor dominates. N = 50, D = 7: 27 072 bytes in `f64`, 13 536 in `f32`;
//! [`GaussianProcess::size_bytes`] gives the exact figure.

use crate::error::{Error, Problem, finite, positive};
use crate::{Real, c};
use nalgebra::{Cholesky, SMatrix, SVector};

/// First jitter tried, relative to σ_f² (raised to the machine epsilon of the scalar type
/// when that is larger, as for `f32`).
pub const JITTER_START: f64 = 1e-10;
/// Factor between two successive jitters.
pub const JITTER_GROWTH: f64 = 10.0;
/// Largest jitter tried, relative to σ_f²; beyond it the kernel matrix is reported as not
/// positive definite.
pub const JITTER_MAX: f64 = 1e-2;

/// Which form the squared-exponential kernel takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelKind {
    /// One length scale shared by every input (paper eq. 43).
    Isotropic,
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
    pub fn standardise<const N: usize>(
        inputs: &[[T; D]; N],
        targets: &[T; N],
    ) -> Result<Self, Error> {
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

/// Everything that defines a trained model; the input of [`GaussianProcess::from_parts`]
/// and the output of [`GaussianProcess::parts`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelParts<T: Real, const N: usize, const D: usize> {
    /// Normalised training inputs, one row per point.
    pub inputs: [[T; D]; N],
    /// Lower Cholesky factor L of K + (σ_n² + jitter) I; entries above the diagonal are
    /// exactly zero and the diagonal is strictly positive.
    pub cholesky_factor: SMatrix<T, N, N>,
    /// α = (K + (σ_n² + jitter) I)⁻¹ ỹ for the normalised targets ỹ.
    pub alpha: SVector<T, N>,
    /// Kernel hyperparameters (normalised units).
    pub hyperparameters: Hyperparameters<T, D>,
    /// Input and output normalisation.
    pub normalisation: Normalisation<T, D>,
    /// Diagonal jitter that was added before factoring (≥ 0).
    pub jitter: T,
}

/// A Gaussian-process regression model with `N` training points of dimension `D`, ready
/// to predict without allocating. Build it with [`GaussianProcess::fit`] or
/// [`GaussianProcess::from_parts`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianProcess<T: Real, const N: usize, const D: usize> {
    /// Normalised training inputs, column i = point i.
    inputs: SMatrix<T, D, N>,
    /// Scaled inputs z_ik = x̃_ik / (√2 ℓ_k), input by input: `by_input[k]` holds input k
    /// of every point, so the kernel vector is D passes over contiguous N-arrays.
    by_input: [[T; N]; D],
    /// 1 / (√2 · input_scale · ℓ): maps a raw query onto the scaled inputs.
    query_scale: SVector<T, D>,
    /// Lower Cholesky factor of K + (σ_n² + jitter) I (column-major).
    cholesky: SMatrix<T, N, N>,
    /// 1 / L_jj.
    inv_diagonal: [T; N],
    /// α = K_y⁻¹ ỹ.
    alpha: SVector<T, N>,
    /// output_scale · σ_f² · α: the mean is output_offset + Σ w_i exp(−|z* − z_i|²).
    weights: [T; N],
    kind: KernelKind,
    length_scales: SVector<T, D>,
    signal_variance: T,
    noise_variance: T,
    jitter: T,
    normalisation: Normalisation<T, D>,
}

fn check_data<T: Real, const N: usize, const D: usize>(
    inputs: &[[T; D]; N],
    targets: &[T; N],
) -> Result<(), Error> {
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

impl<T: Real, const N: usize, const D: usize> GaussianProcess<T, N, D> {
    /// Fit the posterior to `inputs` (one row per point) and `targets` in raw units, for
    /// the given hyperparameters (normalised units) and normalisation (use
    /// [`Normalisation::standardise`] or [`Normalisation::identity`]).
    ///
    /// Errors: a non-finite input (`"inputs"`) or target (`"targets"`), an invalid
    /// hyperparameter or normalisation (named field), or `"kernel matrix"`
    /// [`Problem::NotPositiveDefinite`] when the jitter schedule (module docs) is exhausted.
    pub fn fit(
        inputs: &[[T; D]; N],
        targets: &[T; N],
        hyperparameters: Hyperparameters<T, D>,
        normalisation: Normalisation<T, D>,
    ) -> Result<Self, Error> {
        const { assert!(N > 0 && D > 0, "a GaussianProcess needs N > 0 and D > 0") };
        let ell = hyperparameters.validated()?;
        let norm = normalisation.validated()?;
        check_data(inputs, targets)?;

        let x = SMatrix::<T, D, N>::from_fn(|k, i| {
            (inputs[i][k] - norm.input_offset[k]) / norm.input_scale[k]
        });
        let y =
            SVector::<T, N>::from_fn(|i, _| (targets[i] - norm.output_offset) / norm.output_scale);
        let sf2 = hyperparameters.signal_variance;
        let sn2 = hyperparameters.noise_variance;
        let kernel = kernel_matrix(&x, sf2, &ell);

        for jitter in jitter_schedule(sf2) {
            let mut ky = kernel;
            for j in 0..N {
                ky[(j, j)] += sn2 + jitter;
            }
            let Some(chol) = Cholesky::new(ky) else {
                continue;
            };
            let floor = pivot_floor(N, sf2 + sn2 + jitter);
            if !chol.l_dirty().diagonal().iter().all(|&d| d * d > floor) {
                continue;
            }
            let alpha = chol.solve(&y);
            let l = chol.unpack();
            return Ok(Self::assemble(
                x,
                l,
                alpha,
                hyperparameters.kernel.kind(),
                ell,
                sf2,
                sn2,
                jitter,
                norm,
            ));
        }
        Err(Error::invalid(
            "kernel matrix",
            Problem::NotPositiveDefinite,
        ))
    }

    /// Load a model computed elsewhere (e.g. by `crate::train`, feature `train`) and validate it.
    ///
    /// Checks, with the field named in the error: hyperparameters and normalisation as in
    /// [`Hyperparameters::validated`] and [`Normalisation::validated`]; `"jitter"` finite
    /// and ≥ 0; `"inputs"` and `"alpha"` finite; `"cholesky_factor"` finite
    /// ([`Problem::NotFinite`]), exactly zero above the diagonal
    /// ([`Problem::NotLowerTriangular`]), with a strictly positive diagonal
    /// ([`Problem::NotPositive`]), and L Lᵀ equal to K + (σ_n² + jitter) I of the given
    /// inputs within √ε · (σ_f² + σ_n² + jitter) entry-wise ([`Problem::Inconsistent`]; a
    /// factor of another data set or other hyperparameters).
    pub fn from_parts(parts: &ModelParts<T, N, D>) -> Result<Self, Error> {
        const { assert!(N > 0 && D > 0, "a GaussianProcess needs N > 0 and D > 0") };
        let hyper = parts.hyperparameters;
        let ell = hyper.validated()?;
        let norm = parts.normalisation.validated()?;
        if finite("jitter", parts.jitter)? < T::zero() {
            return Err(Error::invalid("jitter", Problem::Negative));
        }
        for row in &parts.inputs {
            for &v in row {
                finite("inputs", v)?;
            }
        }
        for &a in parts.alpha.iter() {
            finite("alpha", a)?;
        }
        let l = &parts.cholesky_factor;
        for &v in l.iter() {
            finite("cholesky_factor", v)?;
        }
        for j in 0..N {
            for i in 0..j {
                if l[(i, j)] != T::zero() {
                    return Err(Error::invalid(
                        "cholesky_factor",
                        Problem::NotLowerTriangular,
                    ));
                }
            }
        }
        for j in 0..N {
            positive("cholesky_factor", l[(j, j)])?;
        }

        let x = SMatrix::<T, D, N>::from_fn(|k, i| parts.inputs[i][k]);
        let (sf2, sn2, jitter) = (hyper.signal_variance, hyper.noise_variance, parts.jitter);
        let kernel = kernel_matrix(&x, sf2, &ell);
        let diagonal = sf2 + sn2 + jitter;
        let tolerance = T::default_epsilon().sqrt() * diagonal;
        for j in 0..N {
            for i in j..N {
                let mut llt = T::zero();
                for k in 0..=j {
                    llt += l[(i, k)] * l[(j, k)];
                }
                let mut target = kernel[(i, j)];
                if i == j {
                    target += sn2 + jitter;
                }
                // Written so that an overflow to infinity or NaN is rejected too.
                let matches = (llt - target).abs() <= tolerance;
                if !matches {
                    return Err(Error::invalid("cholesky_factor", Problem::Inconsistent));
                }
            }
        }
        Ok(Self::assemble(
            x,
            *l,
            parts.alpha,
            hyper.kernel.kind(),
            ell,
            sf2,
            sn2,
            jitter,
            norm,
        ))
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        inputs: SMatrix<T, D, N>,
        cholesky: SMatrix<T, N, N>,
        alpha: SVector<T, N>,
        kind: KernelKind,
        length_scales: SVector<T, D>,
        signal_variance: T,
        noise_variance: T,
        jitter: T,
        normalisation: Normalisation<T, D>,
    ) -> Self {
        let root_two = c::<T>(2.0).sqrt();
        let by_input = core::array::from_fn(|k| {
            core::array::from_fn(|i| inputs[(k, i)] / (root_two * length_scales[k]))
        });
        let query_scale = SVector::<T, D>::from_fn(|k, _| {
            T::one() / (root_two * length_scales[k] * normalisation.input_scale[k])
        });
        let inv_diagonal = core::array::from_fn(|j| T::one() / cholesky[(j, j)]);
        let weight = signal_variance * normalisation.output_scale;
        let weights = core::array::from_fn(|i| alpha[i] * weight);
        GaussianProcess {
            inputs,
            by_input,
            query_scale,
            cholesky,
            inv_diagonal,
            alpha,
            weights,
            kind,
            length_scales,
            signal_variance,
            noise_variance,
            jitter,
            normalisation,
        }
    }

    /// The query mapped onto the scaled inputs: (x − input_offset) / (√2 · input_scale · ℓ).
    #[inline(always)]
    fn scaled_query(&self, x: &SVector<T, D>) -> SVector<T, D> {
        (x - self.normalisation.input_offset).component_mul(&self.query_scale)
    }

    /// The unit kernel vector e_i = exp(−½ |x̃* − x̃_i|²_ℓ) = exp(−|z* − z_i|²) at the raw
    /// query `x`, and Σ_i w_i e_i.
    ///
    /// Eight points at a time: their squared distances accumulate in registers over the D
    /// inputs (contiguous loads from `by_input`), go through the exponential together, and
    /// w_i e_i is added to eight running sums (lane i mod 8, combined pairwise at the
    /// end; a fixed order). Everything vectorises; the running sums also keep the compiler
    /// from vectorising across blocks instead of within them.
    #[inline(always)]
    fn unit_kernel(&self, x: &SVector<T, D>) -> ([T; N], T) {
        const B: usize = 8;
        let z = self.scaled_query(x);
        let mut e = [T::zero(); N];
        let mut acc = [T::zero(); B];
        let full = N - N % B;
        for base in (0..full).step_by(B) {
            let mut s = [T::zero(); B];
            for (row, &zk) in self.by_input.iter().zip(z.iter()) {
                for (si, &zik) in s.iter_mut().zip(&row[base..base + B]) {
                    let d = zik - zk;
                    *si += d * d;
                }
            }
            for (((ei, &si), &w), a) in e[base..base + B]
                .iter_mut()
                .zip(&s)
                .zip(&self.weights[base..base + B])
                .zip(acc.iter_mut())
            {
                *ei = (-si).exp_nonpositive();
                *a += w * *ei;
            }
        }
        // The last N mod 8 points.
        let mut tail = T::zero();
        if full < N {
            let mut s = [T::zero(); B];
            for (row, &zk) in self.by_input.iter().zip(z.iter()) {
                for (si, &zik) in s.iter_mut().zip(&row[full..]) {
                    let d = zik - zk;
                    *si += d * d;
                }
            }
            for ((ei, &si), &w) in e[full..].iter_mut().zip(&s).zip(&self.weights[full..]) {
                *ei = (-si).exp_nonpositive();
                tail += w * *ei;
            }
        }
        let [a0, a1, a2, a3, a4, a5, a6, a7] = acc;
        let sum = (((a0 + a4) + (a2 + a6)) + ((a1 + a5) + (a3 + a7))) + tail;
        (e, sum)
    }

    /// Posterior mean at the raw input `x`, in output units: O(N·D), no triangular solve.
    ///
    /// Infallible for speed: a NaN in `x` gives NaN (use [`Self::checked_mean`] to get an
    /// error instead); an infinite component gives the prior mean, the limit far from the
    /// data.
    pub fn mean(&self, x: &SVector<T, D>) -> T {
        self.normalisation.output_offset + self.unit_kernel(x).1
    }

    /// Posterior mean and variance (of the kind asked for) at the raw input `x`, in output
    /// units (the variance in output units²). O(N·D + N²/2): one forward substitution
    /// v = L⁻¹ k*. The mean is bit-identical to [`Self::mean`].
    ///
    /// Infallible for speed, like [`Self::mean`]; see [`Self::checked_mean_and_variance`].
    pub fn mean_and_variance(&self, x: &SVector<T, D>, kind: VarianceKind) -> (T, T) {
        let (mut v, we) = self.unit_kernel(x);
        let mean = self.normalisation.output_offset + we;
        for vi in &mut v {
            *vi *= self.signal_variance;
        }
        let vtv = forward_substitution_norm(self.cholesky.as_slice(), &self.inv_diagonal, &mut v);
        let mut var = (self.signal_variance - vtv).max(T::zero());
        if kind == VarianceKind::Predictive {
            var += self.noise_variance;
        }
        let s = self.normalisation.output_scale;
        (mean, var * s * s)
    }

    /// [`Self::mean`], with `x` checked finite first (field `"x"`).
    pub fn checked_mean(&self, x: &SVector<T, D>) -> Result<T, Error> {
        for &v in x.iter() {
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
        for &v in x.iter() {
            finite("x", v)?;
        }
        Ok(self.mean_and_variance(x, kind))
    }

    /// Size of the model in bytes (`core::mem::size_of::<Self>()`).
    pub const fn size_bytes() -> usize {
        core::mem::size_of::<Self>()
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

    /// Lower Cholesky factor L of K + (σ_n² + jitter) I.
    pub fn cholesky_factor(&self) -> &SMatrix<T, N, N> {
        &self.cholesky
    }

    /// α = (K + (σ_n² + jitter) I)⁻¹ ỹ.
    pub fn alpha(&self) -> &SVector<T, N> {
        &self.alpha
    }

    /// Normalised training inputs, column i = point i.
    pub fn normalised_inputs(&self) -> &SMatrix<T, D, N> {
        &self.inputs
    }

    /// Everything needed to rebuild the model with [`Self::from_parts`].
    pub fn parts(&self) -> ModelParts<T, N, D> {
        ModelParts {
            inputs: core::array::from_fn(|i| core::array::from_fn(|k| self.inputs[(k, i)])),
            cholesky_factor: self.cholesky,
            alpha: self.alpha,
            hyperparameters: self.hyperparameters(),
            normalisation: self.normalisation,
            jitter: self.jitter,
        }
    }
}

/// Solve L v = b in place (L lower-triangular, column-major n×n in `l` with n = N, with
/// reciprocal diagonal `inv_diagonal`; `v` holds b on entry) and return vᵀv.
///
/// Column-oriented: after v_j is known, column j of L (contiguous) updates every v_i
/// below it, a loop that vectorises. Four columns per pass, so each v_i below the block
/// is loaded and stored once for four columns; within the block the 4×4 triangle is solved
/// directly. The rounding is that of the plain column-by-column substitution
/// (v_i − L_ij v_j − L_i,j+1 v_j+1 − …, left to right).
#[inline(always)]
fn forward_substitution_norm<T: Real, const N: usize>(
    l: &[T],
    inv_diagonal: &[T; N],
    v: &mut [T; N],
) -> T {
    const B: usize = 4;
    let n = N;
    let mut vtv = T::zero();
    let mut j = 0;
    while j + B <= n {
        let (c0, c1, c2, c3) = (
            &l[j * n..(j + 1) * n],
            &l[(j + 1) * n..(j + 2) * n],
            &l[(j + 2) * n..(j + 3) * n],
            &l[(j + 3) * n..(j + 4) * n],
        );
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
        for ((((vi, &a0), &a1), &a2), &a3) in v[below..]
            .iter_mut()
            .zip(&c0[below..])
            .zip(&c1[below..])
            .zip(&c2[below..])
            .zip(&c3[below..])
        {
            *vi = *vi - a0 * v0 - a1 * v1 - a2 * v2 - a3 * v3;
        }
        j += B;
    }
    // The last N mod 4 columns, one at a time.
    while j < n {
        let col = &l[j * n..(j + 1) * n];
        let vj = v[j] * inv_diagonal[j];
        v[j] = vj;
        vtv += vj * vj;
        for (vi, &a) in v[j + 1..].iter_mut().zip(&col[j + 1..]) {
            *vi -= a * vj;
        }
        j += 1;
    }
    vtv
}

/// K_ij = k(x̃_i, x̃_j) for normalised inputs stored one point per column.
fn kernel_matrix<T: Real, const N: usize, const D: usize>(
    x: &SMatrix<T, D, N>,
    signal_variance: T,
    length_scales: &SVector<T, D>,
) -> SMatrix<T, N, N> {
    let mut k = SMatrix::<T, N, N>::zeros();
    let cols = x.as_slice();
    let ell = length_scales.as_slice();
    for (j, xj) in cols.chunks_exact(D).enumerate() {
        for (i, xi) in cols.chunks_exact(D).enumerate().skip(j) {
            let kij = squared_exponential(signal_variance, xi, xj, ell);
            k[(i, j)] = kij;
            k[(j, i)] = kij;
        }
    }
    k
}
