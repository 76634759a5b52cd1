//! Disturbance estimators that plug into the inner loop (eqs. 28-30) through one small
//! interface, [`DisturbanceEstimator`]. All are allocation-free and fit for a flight
//! computer.
//!
//! * [`NoEstimate`]: the baseline autopilot, d̂ = 0.
//! * [`Oracle`]: the injected disturbance, for reference only.
//! * [`DisturbanceObserver`]: the nonlinear disturbance observer of Chen (2004).
//! * [`GpEstimator`]: one Gaussian process per axis (section 3.2); posterior mean as d̂,
//!   posterior variance alongside.

use crate::Real;
use crate::autopilot::Measurement;
use crate::error::{Error, finite, positive};
use crate::gp::{GaussianProcess, VarianceKind};
use crate::params::VehicleParams;
use nalgebra::{SVector, Vector3};

/// What an estimator sees each control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorInput<T: Real> {
    /// Time (s).
    pub time: T,
    /// The measurement the autopilot uses.
    pub measurement: Measurement<T>,
    /// The attitude command (rad).
    pub command: Vector3<T>,
}

/// An estimate of the disturbance on the rate dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate<T: Real> {
    /// d̂ (rad/s²).
    pub mean: Vector3<T>,
    /// Variance of d̂ ((rad/s²)²) where the estimator has one, else zero.
    pub variance: Vector3<T>,
}

impl<T: Real> Estimate<T> {
    /// A point estimate without variance.
    pub fn point(mean: Vector3<T>) -> Self {
        Estimate {
            mean,
            variance: Vector3::zeros(),
        }
    }
}

/// A disturbance estimator for the inner loop. Each control step: [`estimate`] for this
/// step's measurement (it changes nothing: calling it twice gives the same answer), then,
/// after allocation, [`update`], which advances the estimator's state.
///
/// [`estimate`]: DisturbanceEstimator::estimate
/// [`update`]: DisturbanceEstimator::update
pub trait DisturbanceEstimator<T: Real> {
    /// The estimate to use in this control step; no side effect.
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error>;

    /// After allocation: advance the state with this step's input and the moment the
    /// allocator actually produced (not the one requested, so that an observer does not
    /// wind up while the rotors saturate).
    fn update(
        &mut self,
        _input: &EstimatorInput<T>,
        _allocated_moment: &Vector3<T>,
        _dt: T,
    ) -> Result<(), Error> {
        Ok(())
    }
}

impl<T: Real, E: DisturbanceEstimator<T> + ?Sized> DisturbanceEstimator<T> for &mut E {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        (**self).estimate(input)
    }
    fn update(&mut self, input: &EstimatorInput<T>, m: &Vector3<T>, dt: T) -> Result<(), Error> {
        (**self).update(input, m, dt)
    }
}

/// No compensation: the baseline autopilot.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoEstimate;

impl<T: Real> DisturbanceEstimator<T> for NoEstimate {
    fn estimate(&self, _input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        Ok(Estimate::point(Vector3::zeros()))
    }
}

/// The injected disturbance itself (rad/s²): a reference for what perfect knowledge of
/// the disturbance achieves. With an inertia error it is *not* the whole lumped
/// disturbance the model sees.
#[derive(Debug, Clone, Copy)]
pub struct Oracle<T: Real>(pub Vector3<T>);

impl<T: Real> DisturbanceEstimator<T> for Oracle<T> {
    fn estimate(&self, _input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        Ok(Estimate::point(self.0))
    }
}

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
    model: VehicleParams<T>,
    gain: Vector3<T>,
    state: Option<ObserverState<T>>,
    estimate: Vector3<T>,
}

#[derive(Debug, Clone, Copy)]
struct ObserverState<T: Real> {
    rates: Vector3<T>,
    moment: Vector3<T>,
    dt: T,
}

/// Default observer gain L (1/s) on each axis: a 0.1 s time constant, as fast as the
/// inner loop (an assumption; the paper does not give Chen's gain).
pub const OBSERVER_GAIN: f64 = 10.0;

impl<T: Real> DisturbanceObserver<T> {
    /// An observer for the autopilot's vehicle `model` with gain `gain` = (L_p, L_q, L_r).
    pub fn new(model: &VehicleParams<T>, gain: Vector3<T>) -> Result<Self, Error> {
        const FIELDS: [&str; 3] = ["observer_gain[0]", "observer_gain[1]", "observer_gain[2]"];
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
    fn advanced(&self, rates: &Vector3<T>) -> Vector3<T> {
        match self.state {
            Some(prev) => {
                let modelled = self.model.angular_acceleration(&prev.rates, &prev.moment);
                let y = (rates - prev.rates) / prev.dt - modelled;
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

    fn update(&mut self, input: &EstimatorInput<T>, m: &Vector3<T>, dt: T) -> Result<(), Error> {
        positive("dt", dt)?;
        let rates = input.measurement.rates;
        for i in 0..3 {
            finite("rates", rates[i])?;
            finite("allocated_moment", m[i])?;
        }
        self.estimate = self.advanced(&rates);
        self.state = Some(ObserverState {
            rates,
            moment: *m,
            dt,
        });
        Ok(())
    }
}

/// An input of a disturbance GP: which measured or commanded quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// Body velocity u, v, w (m/s).
    VelocityU,
    /// Body velocity v (m/s).
    VelocityV,
    /// Body velocity w (m/s).
    VelocityW,
    /// Roll φ (rad).
    Roll,
    /// Pitch θ (rad).
    Pitch,
    /// Yaw ψ (rad).
    Yaw,
    /// Body rate p (rad/s).
    RateP,
    /// Body rate q (rad/s).
    RateQ,
    /// Body rate r (rad/s).
    RateR,
    /// Roll command φ_c (rad).
    RollCommand,
    /// Pitch command θ_c (rad).
    PitchCommand,
    /// Yaw command ψ_c (rad).
    YawCommand,
    /// The attitude command of the GP's own axis (φ_c, θ_c or ψ_c) (rad).
    AxisCommand,
}

/// The inputs of eq. 38: (u, v, w, φ, θ, ψ, that axis's command).
pub const PAPER_FEATURES: [Feature; 7] = [
    Feature::VelocityU,
    Feature::VelocityV,
    Feature::VelocityW,
    Feature::Roll,
    Feature::Pitch,
    Feature::Yaw,
    Feature::AxisCommand,
];

impl Feature {
    /// Every feature, in the order of [`Feature::name`]'s names.
    pub const ALL: [Feature; 13] = [
        Feature::VelocityU,
        Feature::VelocityV,
        Feature::VelocityW,
        Feature::Roll,
        Feature::Pitch,
        Feature::Yaw,
        Feature::RateP,
        Feature::RateQ,
        Feature::RateR,
        Feature::RollCommand,
        Feature::PitchCommand,
        Feature::YawCommand,
        Feature::AxisCommand,
    ];

    /// The short name used by the Python data sets: u, v, w, phi, theta, psi, p, q, r,
    /// phi_c, theta_c, psi_c, command.
    pub const fn name(self) -> &'static str {
        match self {
            Feature::VelocityU => "u",
            Feature::VelocityV => "v",
            Feature::VelocityW => "w",
            Feature::Roll => "phi",
            Feature::Pitch => "theta",
            Feature::Yaw => "psi",
            Feature::RateP => "p",
            Feature::RateQ => "q",
            Feature::RateR => "r",
            Feature::RollCommand => "phi_c",
            Feature::PitchCommand => "theta_c",
            Feature::YawCommand => "psi_c",
            Feature::AxisCommand => "command",
        }
    }

    /// The feature called `name` (see [`Feature::name`]).
    pub fn from_name(name: &str) -> Option<Feature> {
        Feature::ALL.into_iter().find(|f| f.name() == name)
    }

    fn value<T: Real>(self, input: &EstimatorInput<T>, axis: usize) -> T {
        let m = &input.measurement;
        match self {
            Feature::VelocityU => m.velocity.x,
            Feature::VelocityV => m.velocity.y,
            Feature::VelocityW => m.velocity.z,
            Feature::Roll => m.euler.x,
            Feature::Pitch => m.euler.y,
            Feature::Yaw => m.euler.z,
            Feature::RateP => m.rates.x,
            Feature::RateQ => m.rates.y,
            Feature::RateR => m.rates.z,
            Feature::RollCommand => input.command.x,
            Feature::PitchCommand => input.command.y,
            Feature::YawCommand => input.command.z,
            Feature::AxisCommand => input.command[axis.min(2)],
        }
    }
}

/// GPR disturbance estimation (section 3.2): one GP per axis (p, q, r) with `N` training
/// points of `D` inputs each; d̂ is the posterior mean (eq. 50), and, when asked for, the
/// latent posterior variance (eq. 51) is reported alongside.
#[derive(Debug, Clone, Copy)]
pub struct GpEstimator<T: Real, const N: usize, const D: usize> {
    models: [GaussianProcess<T, N, D>; 3],
    features: [Feature; D],
    with_variance: bool,
}

impl<T: Real, const N: usize, const D: usize> GpEstimator<T, N, D> {
    /// Three fitted models (p, q, r axes) sharing the input `features`.
    pub fn new(
        models: [GaussianProcess<T, N, D>; 3],
        features: [Feature; D],
        with_variance: bool,
    ) -> Self {
        GpEstimator {
            models,
            features,
            with_variance,
        }
    }

    /// The input vector of `axis` for this step.
    pub fn inputs(&self, input: &EstimatorInput<T>, axis: usize) -> SVector<T, D> {
        SVector::<T, D>::from_fn(|k, _| self.features[k].value(input, axis))
    }
}

impl<T: Real, const N: usize, const D: usize> DisturbanceEstimator<T> for GpEstimator<T, N, D> {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        let mut out = Estimate::point(Vector3::zeros());
        for axis in 0..3 {
            let x = self.inputs(input, axis);
            for &v in x.iter() {
                finite("gp input", v)?;
            }
            let model = &self.models[axis];
            if self.with_variance {
                let (mean, var) = model.mean_and_variance(&x, VarianceKind::Latent);
                out.mean[axis] = mean;
                out.variance[axis] = var;
            } else {
                out.mean[axis] = model.mean(&x);
            }
        }
        Ok(out)
    }
}
