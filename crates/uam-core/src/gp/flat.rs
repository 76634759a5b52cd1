//! A model's parts as flat arrays over its `dim` inputs, the layout of a model file, of
//! an export and of the C ABI, and their one conversion to the core's padded
//! [`ModelParts`] (the Python binding and the C ABI both load and hash through it).

use crate::Real;
use crate::error::{Error, Problem};
use crate::gp::{Hyperparameters, Kernel, KernelKind, ModelParts, Normalisation};
use nalgebra::SVector;

/// A trained model as flat, borrowed arrays over its `dim` inputs (no padding).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatParts<'a, T: Real> {
    /// Inputs used, ≥ 1.
    pub dim: usize,
    /// Normalised training inputs, row-major n × dim.
    pub inputs: &'a [T],
    /// Lower Cholesky factor, row-major n × n.
    pub cholesky_factor: &'a [T],
    /// α (n values).
    pub alpha: &'a [T],
    /// The kernel.
    pub kernel: KernelKind,
    /// Length scales (dim values; the isotropic kernel uses the first).
    pub length_scales: &'a [T],
    /// σ_f².
    pub signal_variance: T,
    /// σ_n².
    pub noise_variance: T,
    /// Input offsets (dim values).
    pub input_offset: &'a [T],
    /// Input scales (dim values).
    pub input_scale: &'a [T],
    /// Output offset.
    pub output_offset: T,
    /// Output scale.
    pub output_scale: T,
    /// Diagonal jitter added before factoring.
    pub jitter: T,
}

impl<'a, T: Real> FlatParts<'a, T> {
    /// The parts as [`ModelParts`] of `D` inputs: each input row widened into `rows`
    /// (which must hold at least n rows; the first n are written), and the unused inputs
    /// padded with valid values: length scales and input scales 1, offsets and inputs 0.
    /// Nothing is validated beyond the sizes: [`crate::gp::GaussianProcess::from_parts`]
    /// checks the values.
    ///
    /// Errors: `"dim"` [`Problem::OutOfRange`] unless 1 ≤ dim ≤ D; [`Problem::WrongSize`]
    /// for `"inputs"` (not a whole number of rows, or more rows than `rows`),
    /// `"length_scales"`, `"input_offset"` or `"input_scale"` (not dim values).
    pub fn padded<'r, const D: usize>(
        &self,
        rows: &'r mut [[T; D]],
    ) -> Result<ModelParts<'r, T, D>, Error>
    where
        'a: 'r,
    {
        let dim = self.dim;
        if dim == 0 || dim > D {
            return Err(Error::invalid("dim", Problem::OutOfRange));
        }
        if self.inputs.len() % dim != 0 {
            return Err(Error::invalid("inputs", Problem::WrongSize));
        }
        let n = self.inputs.len() / dim;
        let rows = rows
            .get_mut(..n)
            .ok_or(Error::invalid("inputs", Problem::WrongSize))?;
        for (field, v) in [
            ("length_scales", self.length_scales),
            ("input_offset", self.input_offset),
            ("input_scale", self.input_scale),
        ] {
            if v.len() != dim {
                return Err(Error::invalid(field, Problem::WrongSize));
            }
        }
        for (row, src) in rows.iter_mut().zip(self.inputs.chunks_exact(dim)) {
            *row = [T::zero(); D];
            row[..dim].copy_from_slice(src);
        }
        let padded = |v: &[T], pad: T| {
            let mut out = SVector::<T, D>::repeat(pad);
            for (o, &x) in out.iter_mut().zip(v) {
                *o = x;
            }
            out
        };
        let kernel = match self.kernel {
            KernelKind::Isotropic => Kernel::Isotropic {
                length_scale: self.length_scales.first().copied().unwrap_or_else(T::one),
            },
            KernelKind::Ard => Kernel::Ard {
                length_scales: padded(self.length_scales, T::one()),
            },
        };
        Ok(ModelParts {
            dim,
            inputs: rows,
            cholesky_factor: self.cholesky_factor,
            alpha: self.alpha,
            hyperparameters: Hyperparameters {
                kernel,
                signal_variance: self.signal_variance,
                noise_variance: self.noise_variance,
            },
            normalisation: Normalisation {
                input_offset: padded(self.input_offset, T::zero()),
                input_scale: padded(self.input_scale, T::one()),
                output_offset: self.output_offset,
                output_scale: self.output_scale,
            },
            jitter: self.jitter,
        })
    }
}
