//! Start-up check of an exported compensator: the SHA-256 that `uamgpr export` (and the
//! model files of format version 3) record over the model data, recomputed from the
//! `const` data a flight computer holds, then [`GaussianProcess::from_parts`] on each
//! axis. A corrupted, truncated or mismatched model (another data set, other features,
//! another scalar type) is refused with an error value, before anything flies.
//!
//! # Byte layout (what is hashed)
//!
//! For each model in turn (p, q, r): n, dim and the kernel (0 isotropic, 1 ARD) as
//! little-endian `u32`; then, as little-endian IEEE-754 numbers of the model's scalar type
//! (4-byte `f32` or 8-byte `f64`): the normalised inputs (n × dim, row-major, the first
//! `dim` entries of each row), the Cholesky factor (n × n, row-major), α (n), the length
//! scales (dim; all equal for the isotropic kernel), the input offsets (dim), the input
//! scales (dim), σ_f², σ_n², the jitter, the output offset and the output scale. Then the
//! feature codes (index in [`Feature::ALL`]) as little-endian `u32`. A model file's
//! `data_sha256` is this over its one model (f64) and its features; an export's is over
//! the three axis models in the exported type.
//!
//! No allocation, no panic: every size is checked and reported as an [`Error`].

use sha2::{Digest, Sha256};

use crate::Real;
use crate::error::{Error, Problem};
use crate::estimation::Feature;
use crate::gp::{GaussianProcess, KernelKind, ModelParts};

/// A scalar whose little-endian IEEE-754 bytes are hashed (`f32`: 4 bytes, `f64`: 8).
pub trait HashedScalar: Real {
    /// Feed the little-endian bytes of `self` to `sink`.
    fn feed(self, sink: &mut Sha256);
}

impl HashedScalar for f32 {
    fn feed(self, sink: &mut Sha256) {
        sink.update(self.to_le_bytes());
    }
}

impl HashedScalar for f64 {
    fn feed(self, sink: &mut Sha256) {
        sink.update(self.to_le_bytes());
    }
}

/// The code of a feature in the C ABI and in the hash: its index in [`Feature::ALL`].
pub fn feature_code(feature: Feature) -> u32 {
    let mut code = 0;
    for (i, f) in Feature::ALL.iter().enumerate() {
        if *f == feature {
            code = i as u32;
        }
    }
    code
}

fn feed_u32(sink: &mut Sha256, value: usize, field: &'static str) -> Result<(), Error> {
    let v = u32::try_from(value).map_err(|_| Error::invalid(field, Problem::OutOfRange))?;
    sink.update(v.to_le_bytes());
    Ok(())
}

/// The SHA-256 of a compensator built up model by model, for a caller that holds one
/// model's parts at a time (the C ABI loads each axis into its slot in turn):
/// [`Self::model`] for p, q and r in turn, then [`Self::finish`] with the features.
/// [`compensator_digest`] is this over a slice of models.
#[derive(Clone, Default)]
pub struct CompensatorDigest {
    sink: Sha256,
}

impl core::fmt::Debug for CompensatorDigest {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("CompensatorDigest { .. }")
    }
}

impl CompensatorDigest {
    /// An empty digest.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add one model in the layout of the module docs.
    ///
    /// Errors: `"dim"` [`Problem::OutOfRange`] when its dim is 0 or above D (its rows
    /// could not be read), `"inputs"` [`Problem::OutOfRange`] for more than `u32::MAX`
    /// points.
    pub fn model<T: HashedScalar, const D: usize>(
        &mut self,
        m: &ModelParts<'_, T, D>,
    ) -> Result<(), Error> {
        let h = &mut self.sink;
        let dim = m.dim;
        if dim == 0 || dim > D {
            return Err(Error::invalid("dim", Problem::OutOfRange));
        }
        feed_u32(h, m.inputs.len(), "inputs")?;
        feed_u32(h, dim, "dim")?;
        let kind = match m.hyperparameters.kernel.kind() {
            KernelKind::Isotropic => 0,
            KernelKind::Ard => 1,
        };
        feed_u32(h, kind, "kernel")?;
        for row in m.inputs {
            for &v in &row[..dim] {
                v.feed(h);
            }
        }
        for &v in m.cholesky_factor.iter().chain(m.alpha) {
            v.feed(h);
        }
        let ell = m.hyperparameters.kernel.length_scales();
        let norm = &m.normalisation;
        for v in [&ell, &norm.input_offset, &norm.input_scale] {
            for &x in &v.as_slice()[..dim] {
                x.feed(h);
            }
        }
        for x in [
            m.hyperparameters.signal_variance,
            m.hyperparameters.noise_variance,
            m.jitter,
            norm.output_offset,
            norm.output_scale,
        ] {
            x.feed(h);
        }
        Ok(())
    }

    /// Add the feature codes and return the SHA-256.
    pub fn finish(mut self, features: &[Feature]) -> [u8; 32] {
        for &f in features {
            self.sink.update(feature_code(f).to_le_bytes());
        }
        let mut out = [0u8; 32];
        out.copy_from_slice(self.sink.finalize().as_slice());
        out
    }
}

/// SHA-256 of `models` and `features` in the layout of the module docs. Errors: those of
/// [`CompensatorDigest::model`].
pub fn compensator_digest<T: HashedScalar, const D: usize>(
    models: &[ModelParts<'_, T, D>],
    features: &[Feature],
) -> Result<[u8; 32], Error> {
    let mut digest = CompensatorDigest::new();
    for m in models {
        digest.model(m)?;
    }
    Ok(digest.finish(features))
}

/// The 32 bytes of a SHA-256 written as 64 hexadecimal digits (either case).
///
/// Errors: `"sha256"` [`Problem::WrongSize`] unless 64 characters, [`Problem::OutOfRange`]
/// for a character that is not a hex digit.
pub fn parse_digest(hex: &str) -> Result<[u8; 32], Error> {
    let bytes = hex.as_bytes();
    if bytes.len() != 64 {
        return Err(Error::invalid("sha256", Problem::WrongSize));
    }
    let digit = |c: u8| -> Result<u8, Error> {
        match c {
            b'0'..=b'9' => Ok(c - b'0'),
            b'a'..=b'f' => Ok(c - b'a' + 10),
            b'A'..=b'F' => Ok(c - b'A' + 10),
            _ => Err(Error::invalid("sha256", Problem::OutOfRange)),
        }
    };
    let mut out = [0u8; 32];
    for (o, pair) in out.iter_mut().zip(bytes.chunks_exact(2)) {
        *o = (digit(pair[0])? << 4) | digit(pair[1])?;
    }
    Ok(out)
}

/// Recompute the SHA-256 of `models` and `features` and compare it with `sha256` (hex,
/// as exported). Errors: those of [`parse_digest`] and [`compensator_digest`], and
/// `"sha256"` [`Problem::Inconsistent`] when the data do not hash to it (a corrupted or
/// edited model, or data exported for other features or another scalar type).
pub fn check_compensator<T: HashedScalar, const D: usize>(
    models: &[ModelParts<'_, T, D>],
    features: &[Feature],
    sha256: &str,
) -> Result<(), Error> {
    let expected = parse_digest(sha256)?;
    if compensator_digest(models, features)? != expected {
        return Err(Error::invalid("sha256", Problem::Inconsistent));
    }
    Ok(())
}

/// The start-up check of a flight computer: [`check_compensator`], then
/// [`GaussianProcess::from_parts`] on each axis (which checks that each factor is the
/// factor of its inputs and hyperparameters). Errors: those, and `"features"`
/// [`Problem::WrongSize`] unless there is one feature per model input.
///
/// # Example
///
/// One training point per axis on one feature, σ_f² = 1 and no noise, so K = (1), its
/// factor L = (1) and α = (ỹ); with the SHA-256 an export records for these data
/// (computed here as `uamgpr export` computes it). They load, and predict their target
/// at the training point; one flipped bit (in the last place of one α) is refused before
/// anything flies.
///
/// ```
/// use nalgebra::SVector;
/// use uam_core::compensator::{compensator_digest, load_compensator};
/// use uam_core::estimation::Feature;
/// use uam_core::gp::{Hyperparameters, Kernel, ModelParts, Normalisation};
/// use uam_core::{Error, Problem};
///
/// fn main() -> Result<(), Error> {
///     let kernel = Kernel::Isotropic { length_scale: 1.0 };
///     let hyperparameters = Hyperparameters { kernel, signal_variance: 1.0, noise_variance: 0.0 };
///     let (cholesky_factor, normalisation) = (&[1.0][..], Normalisation::identity());
///     let axis = ModelParts { dim: 1, inputs: &[[0.0]], cholesky_factor, alpha: &[0.25],
///                             hyperparameters, normalisation, jitter: 0.0 };
///     let features = [Feature::AxisCommand];
///     // What `uamgpr export` writes beside the data: their digest, in hex.
///     let digest = compensator_digest(&[axis; 3], &features)?;
///     let sha256: String = digest.iter().map(|b| format!("{b:02x}")).collect();
///     let [p, _q, _r] = load_compensator::<f64, 4, 1>(&[axis; 3], &features, &sha256)?;
///     assert_eq!(p.mean(&SVector::from([0.0])), 0.25);
///
///     let flipped = [f64::from_bits(0.25f64.to_bits() ^ 1)];
///     let corrupted = [axis, ModelParts { alpha: &flipped, ..axis }, axis];
///     let refused = load_compensator::<f64, 4, 1>(&corrupted, &features, &sha256);
///     assert_eq!(refused.err(), Some(Error::invalid("sha256", Problem::Inconsistent)));
///     Ok(())
/// }
/// ```
pub fn load_compensator<T: HashedScalar, const CAP: usize, const D: usize>(
    models: &[ModelParts<'_, T, D>; 3],
    features: &[Feature],
    sha256: &str,
) -> Result<[GaussianProcess<T, CAP, D>; 3], Error> {
    if models.iter().any(|m| m.dim != features.len()) {
        return Err(Error::invalid("features", Problem::WrongSize));
    }
    check_compensator(models, features, sha256)?;
    Ok([
        GaussianProcess::from_parts(&models[0])?,
        GaussianProcess::from_parts(&models[1])?,
        GaussianProcess::from_parts(&models[2])?,
    ])
}

/// Where a model file's stored posterior part disagrees with the one refitted from its
/// training data and hyperparameters ([`check_stored`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StoredMismatch<T> {
    /// `"cholesky_factor"` or `"alpha"`.
    pub part: &'static str,
    /// The first stored value that disagrees.
    pub stored: T,
    /// The refitted value it should be.
    pub refitted: T,
}

/// The model-file check: the stored Cholesky factor and α agree with the refitted ones
/// to `rtol` relative to the largest refitted entry of each (a NaN disagrees). `Ok(None)`
/// when they agree, `Ok(Some(mismatch))` at the first disagreement (the factor first).
///
/// Errors: `"cholesky_factor"` or `"alpha"` [`Problem::WrongSize`] when a stored part
/// has another length than the refitted one.
pub fn check_stored<T: Real>(
    stored_factor: &[T],
    stored_alpha: &[T],
    refitted_factor: &[T],
    refitted_alpha: &[T],
    rtol: T,
) -> Result<Option<StoredMismatch<T>>, Error> {
    let compare = |part: &'static str, stored: &[T], ours: &[T]| {
        if stored.len() != ours.len() {
            return Err(Error::invalid(part, Problem::WrongSize));
        }
        let scale = ours
            .iter()
            .fold(T::zero(), |m, v| m.max(v.abs()))
            .max(crate::c(1e-300));
        for (&s, &o) in stored.iter().zip(ours) {
            // Written so that NaN fails.
            let agrees = (s - o).abs() <= rtol * scale;
            if !agrees {
                return Ok(Some(StoredMismatch {
                    part,
                    stored: s,
                    refitted: o,
                }));
            }
        }
        Ok(None)
    };
    match compare("cholesky_factor", stored_factor, refitted_factor)? {
        Some(m) => Ok(Some(m)),
        None => compare("alpha", stored_alpha, refitted_alpha),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::{Hyperparameters, Kernel, Normalisation};
    use nalgebra::SVector;

    const INPUTS: [[f64; 2]; 2] = [[0.5, -1.0], [-0.25, 2.0]];

    fn parts(factor: &[f64]) -> ModelParts<'_, f64, 2> {
        ModelParts {
            dim: 2,
            inputs: &INPUTS,
            cholesky_factor: factor,
            alpha: &[0.75, -0.5],
            hyperparameters: Hyperparameters {
                kernel: Kernel::Isotropic { length_scale: 2.0 },
                signal_variance: 1.5,
                noise_variance: 0.01,
            },
            normalisation: Normalisation {
                input_offset: SVector::from([1.0, 2.0]),
                input_scale: SVector::from([3.0, 4.0]),
                output_offset: 5.0,
                output_scale: 6.0,
            },
            jitter: 0.0,
        }
    }

    /// SHA-256 of the byte string written out by hand in the documented order.
    fn by_hand(factor: &[f64]) -> [u8; 32] {
        let mut bytes = [0u8; 12 + 8 * 21 + 4];
        let mut at = 0;
        let mut put = |b: &[u8]| {
            bytes[at..at + b.len()].copy_from_slice(b);
            at += b.len();
        };
        for v in [2u32, 2, 0] {
            put(&v.to_le_bytes());
        }
        let numbers = [0.5, -1.0, -0.25, 2.0]
            .into_iter()
            .chain(factor.iter().copied())
            .chain([
                0.75, -0.5, 2.0, 2.0, 1.0, 2.0, 3.0, 4.0, 1.5, 0.01, 0.0, 5.0, 6.0,
            ]);
        for v in numbers {
            put(&f64::to_le_bytes(v));
        }
        put(&12u32.to_le_bytes());
        let mut out = [0u8; 32];
        out.copy_from_slice(Sha256::digest(bytes).as_slice());
        out
    }

    #[test]
    fn digest_follows_the_documented_layout() {
        let factor = [1.0, 0.0, 0.5, 1.0];
        let got = compensator_digest(&[parts(&factor)], &[Feature::AxisCommand]);
        assert_eq!(got, Ok(by_hand(&factor)));
    }

    #[test]
    fn sha256_of_abc_is_the_fips_180_2_example() {
        let d = Sha256::digest(b"abc");
        let expected =
            parse_digest("ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        assert_eq!(Ok(d.as_slice()), expected.as_ref().map(|e| &e[..]));
    }

    #[test]
    fn a_flipped_bit_or_bad_hex_is_refused() {
        let factor = [1.0, 0.0, 0.5, 1.0];
        let mut hex = [0u8; 64];
        for (i, b) in by_hand(&factor).iter().enumerate() {
            let d = b"0123456789abcdef";
            hex[2 * i] = d[(b >> 4) as usize];
            hex[2 * i + 1] = d[(b & 15) as usize];
        }
        let hex = core::str::from_utf8(&hex).unwrap_or("");
        let features = [Feature::AxisCommand];
        assert_eq!(check_compensator(&[parts(&factor)], &features, hex), Ok(()));
        let flipped = [1.0, 0.0, f64::from_bits(0.5f64.to_bits() ^ 1), 1.0];
        assert_eq!(
            check_compensator(&[parts(&flipped)], &features, hex),
            Err(Error::invalid("sha256", Problem::Inconsistent))
        );
        assert_eq!(
            check_compensator(&[parts(&factor)], &[Feature::Roll], hex),
            Err(Error::invalid("sha256", Problem::Inconsistent))
        );
        assert_eq!(
            parse_digest(&hex[1..]),
            Err(Error::invalid("sha256", Problem::WrongSize))
        );
        let mut bad = [b'0'; 64];
        bad[7] = b'g';
        assert_eq!(
            parse_digest(core::str::from_utf8(&bad).unwrap_or("")),
            Err(Error::invalid("sha256", Problem::OutOfRange))
        );
    }
}
