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
        Ok(())
    }

    pub(crate) fn set_actuator_lag(&mut self, tau: T) -> Result<(), Error> {
        if finite("actuator_time_constant", tau)? < T::zero() {
            return Err(Error::invalid("actuator_time_constant", Problem::Negative));
        }
        self.actuator_time_constant = tau;
        Ok(())
    }

    /// Back to the start of a flight: the moment state zero; the models and settings are
    /// kept.
    pub fn reset(&mut self) {
        self.previous_moment = Vector3::zeros();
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
        self.predict(input, self.with_variance)
    }

    fn update(
        &mut self,
        _input: &EstimatorInput<T>,
        _estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        positive("dt", dt)?;
        self.record_moment(m, dt)
    }
}
