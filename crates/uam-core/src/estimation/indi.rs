//! Incremental nonlinear dynamic inversion (INDI) in its disturbance-estimate form, and
//! the second-order Butterworth low-pass it filters with.
//!
//! INDI (Sieberling, Chu & Mulder 2010; Smeur, Chu & de Croon 2016) commands the moment
//! increment that turns the filtered measured angular acceleration into the one wanted:
//! M_c = F(M) + I(ν − F(ω̇)), with F a low-pass applied alike to ω̇ and to the moment the
//! rotors produce (synchronised filtering). The autopilot's law M_c = I(ν − f(ω) − d̂) + …
//! with the estimate d̂ = F(ω̇ − f(ω) − I⁻¹M) is the same law: d̂ is everything the model
//! does not explain in the measured acceleration, low-passed. [`IndiEstimator`] computes
//! it; the rotors' speeds are not measured, so M is the allocated moment through the
//! rotor lag of the model (an actuator model, as Smeur et al. do without RPM feedback).

use crate::Real;
use crate::c;
use crate::error::{Error, Problem, finite, positive};
use crate::estimation::{DisturbanceEstimator, Estimate, EstimatorInput, ResidualEstimator};
use crate::vehicle::VehicleParams;
use nalgebra::Vector3;

/// A second-order Butterworth low-pass for a fixed sample period: the configuration (its
/// coefficients); [`Butterworth2State`] holds a channel's state. Designed by the bilinear
/// transform with the cutoff prewarped, so the digital filter has exactly −3 dB at
/// `cutoff_hz`: with K = tan(π f_c Δt) and n = 1 + √2 K + K²,
/// b = (K², 2K², K²)/n, a = (2(K² − 1), 1 − √2 K + K²)/n (a₀ = 1), unit gain at DC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2<T: Real> {
    b: [T; 3],
    a: [T; 2],
}

/// The state of one channel of a [`Butterworth2`] (transposed direct form II).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Butterworth2State<T: Real> {
    s: [T; 2],
}

impl<T: Real> Butterworth2<T> {
    /// The filter of cutoff `cutoff_hz` (Hz) for samples `dt` (s) apart. Errors:
    /// `"cutoff_hz"` not finite, not positive or not below the Nyquist frequency
    /// 1/(2 `dt`) ([`Problem::AboveNyquist`]); `"dt"` not finite or not positive.
    pub fn new(cutoff_hz: T, dt: T) -> Result<Self, Error> {
        finite("dt", dt)?;
        positive("dt", dt)?;
        finite("cutoff_hz", cutoff_hz)?;
        positive("cutoff_hz", cutoff_hz)?;
        if cutoff_hz * dt >= c(0.5) {
            return Err(Error::invalid("cutoff_hz", Problem::AboveNyquist));
        }
        let k = (T::pi() * cutoff_hz * dt).tan();
        let (k2, r2k) = (k * k, c::<T>(2.0).sqrt() * k);
        let n = T::one() + r2k + k2;
        let b0 = k2 / n;
        Ok(Butterworth2 {
            b: [b0, b0 + b0, b0],
            a: [c::<T>(2.0) * (k2 - T::one()) / n, (T::one() - r2k + k2) / n],
        })
    }

    /// The coefficients (b₀, b₁, b₂) and (a₁, a₂) of
    /// y_k = b₀x_k + b₁x_{k−1} + b₂x_{k−2} − a₁y_{k−1} − a₂y_{k−2}.
    pub fn coefficients(&self) -> ([T; 3], [T; 2]) {
        (self.b, self.a)
    }

    /// The state of a channel that has seen `x` for ever (its output is `x`).
    pub fn settled(&self, x: T) -> Butterworth2State<T> {
        // y = x in steady state: s₀ = (1 − b₀) x, s₁ = (b₂ − a₂) x.
        Butterworth2State {
            s: [(T::one() - self.b[0]) * x, (self.b[2] - self.a[1]) * x],
        }
    }

    /// The output for the next input `x`, advancing `state`.
    pub fn step(&self, state: &mut Butterworth2State<T>, x: T) -> T {
        let y = self.b[0] * x + state.s[0];
        state.s = [
            self.b[1] * x - self.a[0] * y + state.s[1],
            self.b[2] * x - self.a[1] * y,
        ];
        y
    }
}

/// Default cutoff of [`IndiEstimator`]'s filter (Hz), for a 1 kHz loop.
///
/// Chosen by the sweep of `benches/classical_sweep.py` over the named scenarios flown with
/// the ADIS16470 gyro and attitude noise and a one-step delay, cutoffs 2 to 100 Hz, on the
/// tilt RMSE against the disturbance-free flight: at 50 Hz it is at most 1.10× (median
/// 1.00×) that of the best cutoff of each scenario whose actuator activity stays within
/// 1.25× that of the L = 30/s observer, and 50 Hz is within that budget in every scenario
/// (its throttle-rate RMS is 0.85-0.90× the observer's); 30 Hz gives up to 1.34×, and 70 Hz
/// is over the budget in 10 of the 12 scenarios. Lower cutoffs lag the disturbance; higher
/// ones pass the differentiated gyro noise to the rotors.
pub const INDI_CUTOFF_HZ: f64 = 50.0;

/// INDI's disturbance estimate (see the [module](self) docs):
///
/// d̂_k = F(y)_k, y_k = (ω_k − ω_{k−1})/Δt − f(ω_{k−1}) − I⁻¹M̄_k,
///
/// F a [`Butterworth2`] on each axis, f(ω) = −I⁻¹(ω × Iω) from the autopilot's model and
/// M̄_k the mean over the last period of the moment the rotors produce: the allocated
/// moment M_{k−1}, held, through the model's rotor lag τ_a,
/// M̄_k = M_{k−1} + (M̃_{k−1} − M_{k−1}) (τ_a/Δt)(1 − e^{−Δt/τ_a}),
/// M̃_k = M_{k−1} + (M̃_{k−1} − M_{k−1}) e^{−Δt/τ_a} (exact for a first-order lag; M̃₀ = 0,
/// the rotors in hover trim as a flight from [`crate::sim::ClosedLoop::hover_state`]
/// starts). So the mean acceleration over a
/// period and the mean moment over the same period meet in y, and y = d exactly for a
/// constant d on the model's own plant. The first estimate is 0, the second y₂ with the
/// filter settled on it. The configuration (model, filter, Δt) is separate from the state,
/// which [`IndiEstimator::reset`] clears; [`DisturbanceEstimator::estimate`] has no side
/// effect, [`DisturbanceEstimator::update`] advances the state and refuses another Δt.
#[derive(Debug, Clone, Copy)]
pub struct IndiEstimator<T: Real> {
    model: VehicleParams<T>,
    filter: Butterworth2<T>,
    dt: T,
    /// e^{−Δt/τ_a} and (τ_a/Δt)(1 − e^{−Δt/τ_a}).
    lag: (T, T),
    state: Option<IndiState<T>>,
}

#[derive(Debug, Clone, Copy)]
struct IndiState<T: Real> {
    rates: Vector3<T>,
    /// M_{k−1}: the moment allocated last, held over this period.
    allocated: Vector3<T>,
    /// M̃_{k−1}: the moment the rotors produced at the last sample.
    acting: Vector3<T>,
    /// The filter's channels, once there is a first y.
    filter: Option<[Butterworth2State<T>; 3]>,
    /// The part of the disturbance over this period compensated by other means (a
    /// [`HybridEstimator`](crate::estimation::HybridEstimator)'s feed-forward): INDI then
    /// estimates the rest.
    known: Vector3<T>,
}

impl<T: Real> IndiEstimator<T> {
    /// INDI for the autopilot's vehicle `model` (its inertia, and its rotor lag as the
    /// actuator model), filter cutoff `cutoff_hz` (Hz), control period `dt` (s). Errors:
    /// those of [`VehicleParams::validated`] and [`Butterworth2::new`].
    pub fn new(model: &VehicleParams<T>, cutoff_hz: T, dt: T) -> Result<Self, Error> {
        let model = model.validated()?;
        let filter = Butterworth2::new(cutoff_hz, dt)?;
        let decay = (-dt / model.actuator_time_constant).exp();
        let mean = model.actuator_time_constant / dt * (T::one() - decay);
        Ok(IndiEstimator {
            model,
            filter,
            dt,
            lag: (decay, mean),
            state: None,
        })
    }

    /// The filter.
    pub fn filter(&self) -> &Butterworth2<T> {
        &self.filter
    }

    /// The control period it was designed for (s).
    pub fn dt(&self) -> T {
        self.dt
    }

    /// Forget the history: the next estimate is 0.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// This step's y (before filtering) and the filter's state after it, from the measured
    /// `rates`; None before the first update.
    fn advanced(&self, rates: &Vector3<T>) -> Option<(Vector3<T>, [Butterworth2State<T>; 3])> {
        let prev = self.state.as_ref()?;
        let mean = prev.allocated + (prev.acting - prev.allocated) * self.lag.1;
        let y = (rates - prev.rates) / self.dt
            - self.model.angular_acceleration(&prev.rates, &mean)
            - prev.known;
        let mut channels = prev
            .filter
            .unwrap_or_else(|| [0, 1, 2].map(|i| self.filter.settled(y[i])));
        let out = Vector3::from_fn(|i, _| self.filter.step(&mut channels[i], y[i]));
        Some((out, channels))
    }
}

impl<T: Real> DisturbanceEstimator<T> for IndiEstimator<T> {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        let rates = &input.measurement.rates;
        for i in 0..3 {
            finite("rates", rates[i])?;
        }
        Ok(Estimate::point(
            self.advanced(rates).map_or(Vector3::zeros(), |(d, _)| d),
        ))
    }

    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        _estimate: &Estimate<T>,
        allocated_moment: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        self.update_with_known(input, allocated_moment, dt, &Vector3::zeros())
    }
}

impl<T: Real> ResidualEstimator<T> for IndiEstimator<T> {
    fn residual(&self, input: &EstimatorInput<T>) -> Result<Vector3<T>, Error> {
        Ok(self.estimate(input)?.mean)
    }

    fn update_with_known(
        &mut self,
        input: &EstimatorInput<T>,
        allocated_moment: &Vector3<T>,
        dt: T,
        known: &Vector3<T>,
    ) -> Result<(), Error> {
        positive("dt", dt)?;
        if (dt - self.dt).abs() > self.dt * c(1e-9) {
            return Err(Error::invalid("dt", Problem::Changed));
        }
        let rates = input.measurement.rates;
        for i in 0..3 {
            finite("rates", rates[i])?;
            finite("allocated_moment", allocated_moment[i])?;
            finite("known", known[i])?;
        }
        self.state = Some(match self.state {
            None => IndiState {
                rates,
                allocated: *allocated_moment,
                acting: Vector3::zeros(),
                filter: None,
                known: *known,
            },
            Some(prev) => IndiState {
                rates,
                allocated: *allocated_moment,
                acting: prev.allocated + (prev.acting - prev.allocated) * self.lag.0,
                filter: self.advanced(&rates).map(|(_, f)| f),
                known: *known,
            },
        });
        Ok(())
    }

    /// The filter's whole history shifted by −`delta` (the filter is linear, and a
    /// constant history c has the state [`Butterworth2::settled`]`(c)`), so the estimate
    /// drops by `delta`; the known part grows by it.
    fn transfer(&mut self, delta: &Vector3<T>) {
        if let Some(state) = self.state.as_mut() {
            if let Some(channels) = state.filter.as_mut() {
                for (i, ch) in channels.iter_mut().enumerate() {
                    let shift = self.filter.settled(delta[i]);
                    ch.s[0] -= shift.s[0];
                    ch.s[1] -= shift.s[1];
                }
            }
            state.known += delta;
        }
    }
}
