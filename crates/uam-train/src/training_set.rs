//! The training set: a data set standardised as the core model standardises it, and the
//! trainer's options.

use uam_core::error::{Error, Problem};
use uam_core::gp::standardise_values;

/// Options of the trainer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainOptions {
    /// Added to σ_n² on the diagonal of K_y (normalised output units², ≥ 0). Default 1e-6.
    pub noise_floor: f64,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions { noise_floor: 1e-6 }
    }
}

impl TrainOptions {
    pub(crate) fn validated(&self) -> Result<Self, Error> {
        if uam_core::error::finite("noise_floor", self.noise_floor)? < 0.0 {
            return Err(Error::invalid("noise_floor", Problem::Negative));
        }
        Ok(*self)
    }
}

/// A normalised training set: `n` points of dimension `d`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSet {
    pub(crate) n: usize,
    pub(crate) d: usize,
    /// Normalised inputs, row-major n × d.
    pub(crate) inputs: Vec<f64>,
    /// Normalised targets.
    pub(crate) targets: Vec<f64>,
    pub(crate) input_offset: Vec<f64>,
    pub(crate) input_scale: Vec<f64>,
    pub(crate) output_offset: f64,
    pub(crate) output_scale: f64,
}

impl TrainingSet {
    /// Standardise `inputs` (row-major, `d` columns) and `targets` to zero mean and unit
    /// standard deviation, as [`uam_core::gp::Normalisation::standardise`].
    ///
    /// Errors: `"inputs"` or `"targets"` [`Problem::WrongSize`] (no points, `d` = 0, a
    /// length that is not n·d or n) or [`Problem::NotFinite`].
    pub fn new(inputs: &[f64], targets: &[f64], d: usize) -> Result<Self, Error> {
        let n = check_sizes(inputs, targets, d)?;
        let mut input_offset = vec![0.0; d];
        let mut input_scale = vec![1.0; d];
        for k in 0..d {
            let (m, s) = standardise_values(inputs.iter().skip(k).step_by(d).copied());
            input_offset[k] = m;
            input_scale[k] = s;
        }
        let (output_offset, output_scale) = standardise_values(targets.iter().copied());
        Self::build(
            inputs,
            targets,
            n,
            d,
            input_offset,
            input_scale,
            output_offset,
            output_scale,
        )
    }

    /// Use the given normalisation instead (e.g. offsets 0 and scales 1 for none).
    ///
    /// Errors as [`Self::new`], plus `"input_offset"`/`"input_scale"` of the wrong length
    /// and the checks of [`uam_core::gp::Normalisation::validated`].
    pub fn with_normalisation(
        inputs: &[f64],
        targets: &[f64],
        d: usize,
        input_offset: &[f64],
        input_scale: &[f64],
        output_offset: f64,
        output_scale: f64,
    ) -> Result<Self, Error> {
        let n = check_sizes(inputs, targets, d)?;
        if input_offset.len() != d {
            return Err(Error::invalid("input_offset", Problem::WrongSize));
        }
        if input_scale.len() != d {
            return Err(Error::invalid("input_scale", Problem::WrongSize));
        }
        for &o in input_offset {
            uam_core::error::finite("input_offset", o)?;
        }
        for &s in input_scale {
            uam_core::error::positive("input_scale", s)?;
        }
        uam_core::error::finite("output_offset", output_offset)?;
        uam_core::error::positive("output_scale", output_scale)?;
        Self::build(
            inputs,
            targets,
            n,
            d,
            input_offset.to_vec(),
            input_scale.to_vec(),
            output_offset,
            output_scale,
        )
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn build(
        inputs: &[f64],
        targets: &[f64],
        n: usize,
        d: usize,
        input_offset: Vec<f64>,
        input_scale: Vec<f64>,
        output_offset: f64,
        output_scale: f64,
    ) -> Result<Self, Error> {
        let normalised: Vec<f64> = inputs
            .iter()
            .enumerate()
            .map(|(idx, &v)| (v - input_offset[idx % d]) / input_scale[idx % d])
            .collect();
        let y: Vec<f64> = targets
            .iter()
            .map(|&t| (t - output_offset) / output_scale)
            .collect();
        Ok(TrainingSet {
            n,
            d,
            inputs: normalised,
            targets: y,
            input_offset,
            input_scale,
            output_offset,
            output_scale,
        })
    }

    /// Number of points n.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: a training set has at least one point.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Input dimension d.
    pub fn dim(&self) -> usize {
        self.d
    }

    /// Normalised inputs, row-major n × d.
    pub fn normalised_inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// Normalised targets.
    pub fn normalised_targets(&self) -> &[f64] {
        &self.targets
    }

    /// Per-input offsets.
    pub fn input_offset(&self) -> &[f64] {
        &self.input_offset
    }

    /// Per-input scales.
    pub fn input_scale(&self) -> &[f64] {
        &self.input_scale
    }

    /// Output offset.
    pub fn output_offset(&self) -> f64 {
        self.output_offset
    }

    /// Output scale.
    pub fn output_scale(&self) -> f64 {
        self.output_scale
    }

    pub(crate) fn row(&self, i: usize) -> &[f64] {
        &self.inputs[i * self.d..(i + 1) * self.d]
    }
}

pub(crate) fn check_sizes(inputs: &[f64], targets: &[f64], d: usize) -> Result<usize, Error> {
    let n = targets.len();
    if n == 0 {
        return Err(Error::invalid("targets", Problem::WrongSize));
    }
    if d == 0 || n.checked_mul(d) != Some(inputs.len()) {
        return Err(Error::invalid("inputs", Problem::WrongSize));
    }
    for &v in inputs {
        uam_core::error::finite("inputs", v)?;
    }
    for &v in targets {
        uam_core::error::finite("targets", v)?;
    }
    Ok(n)
}
