//! Kernels, hyperparameters, normalisation and the jitter schedule (shared with the
//! trainer, `uam-train`, so that both sides compute bit-identical values).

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
/// so that a zero byte is a valid value (see [`GaussianProcess`](crate::gp::GaussianProcess) on zeroed storage).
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
    pub(crate) next: Option<T>,
    pub(crate) first: T,
    pub(crate) max: T,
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

pub(crate) fn check_data<T: Real, const D: usize>(
    inputs: &[[T; D]],
    targets: &[T],
) -> Result<(), Error> {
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
