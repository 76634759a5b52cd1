//! Chen's nonlinear disturbance observer on the rate dynamics.

use crate::Real;
use crate::error::{Error, finite, positive};
use crate::estimation::DisturbanceEstimator;
use crate::estimation::Estimate;
use crate::estimation::EstimatorInput;
use crate::vehicle::VehicleParams;
use nalgebra::Vector3;

/// The nonlinear disturbance observer of Chen (2004) on the rate dynamics
/// ω̇ = f(ω) + I⁻¹M + d, with f(ω) = −I⁻¹(ω × Iω) from the autopilot's model:
///
/// d̂ = z + p(ω), ż = −L z − L(p(ω) + f(ω) + I⁻¹M), p(ω) = L ω,
///
/// so that the estimation error obeys d̂̇ = L (d − d̂): d̂ = L/(s + L) · d per axis.
/// Implemented in that error form, discretised exactly over each control period:
/// d̂ₖ = d̂ₖ₋₁ + (1 − e^{−L Δt}) (yₖ − d̂ₖ₋₁), with yₖ = (ωₖ − ωₖ₋₁)/Δt − f(ωₖ₋₁) − I⁻¹Mₖ₋₁
/// from the measured rates and the moment actually allocated. Configuration (model, gain)
/// is separate from the state (previous rates and moment, estimate), which
/// [`DisturbanceObserver::reset`] clears. [`DisturbanceEstimator::estimate`] returns the
/// d̂ₖ that this step's rates give without storing it; [`DisturbanceEstimator::update`]
/// integrates it and records the step's rates and allocated moment.
#[derive(Debug, Clone, Copy)]
pub struct DisturbanceObserver<T: Real> {
    pub(crate) model: VehicleParams<T>,
    pub(crate) gain: Vector3<T>,
    pub(crate) state: Option<ObserverState<T>>,
    pub(crate) estimate: Vector3<T>,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct ObserverState<T: Real> {
    pub(crate) rates: Vector3<T>,
    pub(crate) moment: Vector3<T>,
    pub(crate) dt: T,
    /// The part of the disturbance over the last step that is already known (the GP's
    /// feed-forward of a [`HybridEstimator`](crate::estimation::HybridEstimator)); the observer estimates the rest.
    pub(crate) known: Vector3<T>,
}

/// Default observer gain L (1/s) on each axis: a 0.1 s time constant, as fast as the
/// inner loop (an assumption; the paper does not give Chen's gain).
pub const OBSERVER_GAIN: f64 = 10.0;

impl<T: Real> DisturbanceObserver<T> {
    /// An observer for the autopilot's vehicle `model` with gain `gain` = (L_p, L_q, L_r).
    pub fn new(model: &VehicleParams<T>, gain: Vector3<T>) -> Result<Self, Error> {
        const FIELDS: [&str; 3] = ["gain[0]", "gain[1]", "gain[2]"];
        for i in 0..3 {
            positive(FIELDS[i], gain[i])?;
        }
        let model = model.validated()?;
        Ok(DisturbanceObserver {
            model,
            gain,
            state: None,
            estimate: Vector3::zeros(),
        })
    }

    /// Forget the history: the next estimate starts from zero.
    pub fn reset(&mut self) {
        self.state = None;
        self.estimate = Vector3::zeros();
    }
}

impl<T: Real> DisturbanceObserver<T> {
    /// d̂ after this step's measured rates: the discrete update of the error form
    /// (see the type's docs), not stored.
    pub(crate) fn advanced(&self, rates: &Vector3<T>) -> Vector3<T> {
        match self.state {
            Some(prev) => {
                let modelled = self.model.angular_acceleration(&prev.rates, &prev.moment);
                let y = (rates - prev.rates) / prev.dt - modelled - prev.known;
                let blend = (self.gain * (-prev.dt)).map(|x| T::one() - x.exp());
                self.estimate + blend.component_mul(&(y - self.estimate))
            }
            None => self.estimate,
        }
    }
}

impl<T: Real> DisturbanceEstimator<T> for DisturbanceObserver<T> {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        Ok(Estimate::point(self.advanced(&input.measurement.rates)))
    }

    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        _estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        self.update_with_known(input, m, dt, &Vector3::zeros())
    }
}

impl<T: Real> DisturbanceObserver<T> {
    /// [`DisturbanceEstimator::update`] when the part `known` (rad/s²) of the disturbance
    /// over the coming step is compensated by other means: the observer then estimates
    /// the rest, d − known (the residual observer of [`HybridEstimator`](crate::estimation::HybridEstimator)).
    pub fn update_with_known(
        &mut self,
        input: &EstimatorInput<T>,
        m: &Vector3<T>,
        dt: T,
        known: &Vector3<T>,
    ) -> Result<(), Error> {
        positive("dt", dt)?;
        let rates = input.measurement.rates;
        for i in 0..3 {
            finite("rates", rates[i])?;
            finite("allocated_moment", m[i])?;
            finite("known", known[i])?;
        }
        self.estimate = self.advanced(&rates);
        self.state = Some(ObserverState {
            rates,
            moment: *m,
            dt,
            known: *known,
        });
        Ok(())
    }

    /// The known part grew by `delta` (rad/s²) after the last update: the estimate of the
    /// rest gives it up, so that known + estimate stays as it was.
    pub(crate) fn transfer(&mut self, delta: &Vector3<T>) {
        self.estimate -= delta;
        if let Some(state) = self.state.as_mut() {
            state.known += delta;
        }
    }

    /// The current estimate d̂ (after the last update).
    pub fn current(&self) -> Vector3<T> {
        self.estimate
    }
}
