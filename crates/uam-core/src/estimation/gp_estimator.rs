//! One Gaussian process per axis on named features (section 3.2).

use crate::Real;
use crate::error::{Error, Problem, finite, positive};
use crate::estimation::DisturbanceEstimator;
use crate::estimation::Estimate;
use crate::estimation::EstimatorInput;
use crate::estimation::Feature;
use crate::gp::{GaussianProcess, VarianceKind};
use nalgebra::{SVector, Vector3};

/// GPR disturbance estimation (section 3.2): one GP per axis (p, q, r) holding up to
/// `CAP` training points of up to `D` inputs; d̂ is the posterior mean (eq. 50), and, when
/// asked for, the latent posterior variance (eq. 51) is reported alongside. The only state
/// is the moment acting, for the moment features: m ← c + (m − c) e^{−Δt/τ} after each
/// step with the allocated moment c (held over the step) and the rotor time constant τ
/// (τ = 0: the moment allocated in the previous step); zero at the start.
///
/// With a prediction interval of k control steps ([`GpEstimator::with_prediction_interval`],
/// 1 by default) the GP predicts every k-th step and the estimate is held in between (a
/// zero-order hold). The held mean μ(x_h) then differs from the mean at the current
/// input x by at most [`GaussianProcess::mean_change_bound`]`(x, x_h)`.
///
/// Zeroed storage: all-zero bytes are a valid value (three empty models, which
/// [`GpEstimator::load`] then fills in place); keep every field an integer, scalar, bool,
/// array of those, [`GaussianProcess`] or [`Feature`].
#[derive(Debug, Clone)]
pub struct GpEstimator<T: Real, const CAP: usize, const D: usize> {
    pub(crate) models: [GaussianProcess<T, CAP, D>; 3],
    pub(crate) features: [Feature; D],
    pub(crate) with_variance: bool,
    pub(crate) actuator_time_constant: T,
    pub(crate) previous_moment: Vector3<T>,
    pub(crate) hold: PredictionHold<T>,
}

/// A zero-order hold of a GP's prediction (per axis, a mean or feed-forward and its
/// variance) over `interval` control steps (0 and 1: every step, so zeroed storage is
/// valid): the prediction of the step at which `remaining` is zero is kept for the next
/// `interval − 1` steps. The variance is predicted afresh only at a prediction step at
/// least `variance_interval` steps after its last one (0 and 1: at every prediction
/// step), and held in between.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PredictionHold<T: Real> {
    pub(crate) interval: u32,
    pub(crate) remaining: u32,
    pub(crate) variance_interval: u32,
    pub(crate) variance_remaining: u32,
    pub(crate) mean: Vector3<T>,
    pub(crate) variance: Vector3<T>,
}

impl<T: Real> PredictionHold<T> {
    pub(crate) fn every_step() -> Self {
        PredictionHold {
            interval: 1,
            remaining: 0,
            variance_interval: 1,
            variance_remaining: 0,
            mean: Vector3::zeros(),
            variance: Vector3::zeros(),
        }
    }

    /// The held prediction, if this step does not predict afresh.
    #[inline(always)]
    pub(crate) fn held(&self) -> Option<Estimate<T>> {
        (self.remaining > 0).then_some(Estimate {
            mean: self.mean,
            variance: self.variance,
        })
    }

    /// Whether a prediction step predicts the variance afresh (else it takes the held one).
    #[inline(always)]
    pub(crate) fn variance_due(&self) -> bool {
        self.variance_remaining == 0
    }

    /// After the step's update: keep what the step predicted (`mean`, `variance`) when it
    /// predicted afresh, and count the step.
    #[inline(always)]
    pub(crate) fn advance(&mut self, mean: &Vector3<T>, variance: &Vector3<T>) {
        if self.remaining == 0 {
            self.mean = *mean;
            if self.variance_remaining == 0 {
                self.variance = *variance;
                self.variance_remaining = self.variance_interval;
            }
            self.remaining = self.interval;
        }
        self.remaining = self.remaining.saturating_sub(1);
        self.variance_remaining = self.variance_remaining.saturating_sub(1);
    }

    /// The next step predicts mean and variance afresh.
    pub(crate) fn restart(&mut self) {
        self.remaining = 0;
        self.variance_remaining = 0;
    }
}

impl<T: Real, const CAP: usize, const D: usize> GpEstimator<T, CAP, D> {
    /// Three fitted models (p, q, r axes) sharing the input `features`, one per model
    /// input. Errors: `"features"` [`Problem::WrongSize`] when their number differs from
    /// a model's input count.
    pub fn new(
        models: [GaussianProcess<T, CAP, D>; 3],
        features: &[Feature],
        with_variance: bool,
    ) -> Result<Self, Error> {
        let mut estimator = GpEstimator {
            models,
            features: [Feature::AxisCommand; D],
            with_variance,
            actuator_time_constant: T::zero(),
            previous_moment: Vector3::zeros(),
            hold: PredictionHold::every_step(),
        };
        estimator.configure(features, with_variance)?;
        Ok(estimator)
    }

    /// The same estimator with the moment features passed through the rotors'
    /// first-order lag of time constant `tau` (s, ≥ 0; the model's
    /// [`VehicleParams`](crate::VehicleParams)`::actuator_time_constant`), as the training data were.
    pub fn with_actuator_lag(mut self, tau: T) -> Result<Self, Error> {
        self.set_actuator_lag(tau)?;
        Ok(self)
    }

    /// [`Self::new`] and [`Self::with_actuator_lag`] in place, into this estimator's
    /// storage: no model-sized value on the stack (for storage of its own, e.g. a C
    /// caller's, zero-filled first: all-zero bytes are a valid `GpEstimator`, as for
    /// [`GaussianProcess`]). `load(axis, model)` loads the model of axis 0, 1, 2 (p, q, r)
    /// into its slot, typically with [`GaussianProcess::load_parts`]; then `features`,
    /// `with_variance` and `actuator_time_constant` are checked and set as `new` and
    /// `with_actuator_lag` do, and the moment state starts from zero. Errors: the first of
    /// `load`'s, then those of `new` and `with_actuator_lag`; the estimator must then be
    /// loaded again before use.
    pub fn load(
        &mut self,
        features: &[Feature],
        with_variance: bool,
        actuator_time_constant: T,
        mut load: impl FnMut(usize, &mut GaussianProcess<T, CAP, D>) -> Result<(), Error>,
    ) -> Result<(), Error> {
        for (axis, model) in self.models.iter_mut().enumerate() {
            load(axis, model)?;
        }
        self.configure(features, with_variance)?;
        self.set_actuator_lag(actuator_time_constant)
    }

    /// The same estimator predicting every `steps`-th control step and holding the
    /// prediction in between (1: every step, the default), its variance at the first
    /// prediction step at least `variance_steps` steps after the last (1: at every
    /// prediction step, the default). Errors: `"prediction_interval"` or
    /// `"variance_interval"` [`Problem::OutOfRange`] for 0.
    pub fn with_prediction_interval(
        mut self,
        steps: u32,
        variance_steps: u32,
    ) -> Result<Self, Error> {
        self.set_prediction_interval(steps, variance_steps)?;
        Ok(self)
    }

    /// [`Self::with_prediction_interval`] in place (in flight: the next step predicts
    /// afresh). No allocation.
    pub fn set_prediction_interval(
        &mut self,
        steps: u32,
        variance_steps: u32,
    ) -> Result<(), Error> {
        if steps == 0 {
            return Err(Error::invalid("prediction_interval", Problem::OutOfRange));
        }
        if variance_steps == 0 {
            return Err(Error::invalid("variance_interval", Problem::OutOfRange));
        }
        self.hold.interval = steps;
        self.hold.variance_interval = variance_steps;
        self.hold.restart();
        Ok(())
    }

    /// Control steps between two predictions (1: every step).
    pub fn prediction_interval(&self) -> u32 {
        self.hold.interval.max(1)
    }

    /// Fewest control steps between two predictions of the variance (1: at every
    /// prediction step).
    pub fn variance_interval(&self) -> u32 {
        self.hold.variance_interval.max(1)
    }

    /// This step's prediction: afresh (the variance too when it is due, else the held
    /// one), or the held one between two prediction steps.
    #[inline(always)]
    pub(crate) fn held_or_predict(
        &self,
        input: &EstimatorInput<T>,
        with_variance: bool,
    ) -> Result<Estimate<T>, Error> {
        if let Some(held) = self.hold.held() {
            return Ok(held);
        }
        if !with_variance || self.hold.variance_due() {
            return self.predict(input, with_variance);
        }
        let mut p = self.predict(input, false)?;
        p.variance = self.hold.variance;
        Ok(p)
    }

    /// Check `features` against the models and set them, `with_variance`, and a zero
    /// moment state.
    pub(crate) fn configure(
        &mut self,
        features: &[Feature],
        with_variance: bool,
    ) -> Result<(), Error> {
        if features.is_empty()
            || features.len() > D
            || self.models.iter().any(|m| m.dim() != features.len())
        {
            return Err(Error::invalid("features", Problem::WrongSize));
        }
        self.features = [Feature::AxisCommand; D];
        self.features[..features.len()].copy_from_slice(features);
        self.with_variance = with_variance;
        self.previous_moment = Vector3::zeros();
        self.hold.restart();
        Ok(())
    }

    pub(crate) fn set_actuator_lag(&mut self, tau: T) -> Result<(), Error> {
        if finite("actuator_time_constant", tau)? < T::zero() {
            return Err(Error::invalid("actuator_time_constant", Problem::Negative));
        }
        self.actuator_time_constant = tau;
        Ok(())
    }

    /// Back to the start of a flight: the moment state zero, the next step predicts
    /// afresh; the models and settings are kept.
    pub fn reset(&mut self) {
        self.previous_moment = Vector3::zeros();
        self.hold.restart();
    }

    /// The input features.
    pub fn features(&self) -> &[Feature] {
        &self.features[..self.models[0].dim()]
    }

    /// The three models (p, q, r).
    pub fn models(&self) -> &[GaussianProcess<T, CAP, D>; 3] {
        &self.models
    }

    /// The input vector of `axis` for this step (zero beyond the features).
    pub fn inputs(&self, input: &EstimatorInput<T>, axis: usize) -> SVector<T, D> {
        let dim = self.models[0].dim();
        SVector::<T, D>::from_fn(|k, _| {
            if k < dim {
                self.features[k].value(input, axis, &self.previous_moment)
            } else {
                T::zero()
            }
        })
    }

    /// Mean and (if `with_variance`, else zero) latent variance on every axis.
    pub(crate) fn predict(
        &self,
        input: &EstimatorInput<T>,
        with_variance: bool,
    ) -> Result<Estimate<T>, Error> {
        let mut out = Estimate::point(Vector3::zeros());
        for axis in 0..3 {
            let x = self.inputs(input, axis);
            for &v in x.iter() {
                finite("gp input", v)?;
            }
            let model = &self.models[axis];
            if with_variance {
                let (mean, var) = model.mean_and_variance(&x, VarianceKind::Latent);
                out.mean[axis] = mean;
                out.variance[axis] = var;
            } else {
                out.mean[axis] = model.mean(&x);
            }
        }
        Ok(out)
    }

    pub(crate) fn record_moment(&mut self, m: &Vector3<T>, dt: T) -> Result<(), Error> {
        for i in 0..3 {
            finite("allocated_moment", m[i])?;
        }
        let tau = self.actuator_time_constant;
        self.previous_moment = if tau > T::zero() {
            m + (self.previous_moment - m) * (-dt / tau).exp()
        } else {
            *m
        };
        Ok(())
    }
}

impl<T: Real, const CAP: usize, const D: usize> DisturbanceEstimator<T> for GpEstimator<T, CAP, D> {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        self.held_or_predict(input, self.with_variance)
    }

    fn update(
        &mut self,
        _input: &EstimatorInput<T>,
        estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        positive("dt", dt)?;
        self.record_moment(m, dt)?;
        self.hold.advance(&estimate.mean, &estimate.variance);
        Ok(())
    }
}
