//! What the flight computer measures: the true state through a gyro with white noise and
//! a random-walk bias, an attitude estimate with white noise and a bias, and a delay of a
//! whole number of control steps. Configuration ([`SensorConfig`]) apart from state
//! ([`Sensors`]: bias, generator, delay line); seeded and allocation-free.
//!
//! Per control step of length Δt (data-sheet conventions, Allan-deviation sense):
//!
//! * gyro: ω_m = ω + b + (N / √Δt) n, b ← b + K √Δt n', with the noise density N
//!   (rad/s/√Hz, the angle random walk) and the bias random walk K (rad/s/√s), so that
//!   the Allan deviation is N/√τ for white noise and K √(τ/3) for the bias walk;
//! * attitude: φ_m = φ + b_φ + σ n per Euler angle (rad);
//! * delay: the measurement used at step k is the one taken at step k − d (the first
//!   one while k < d).
//!
//! Body velocity is passed through unchanged.

use crate::error::{Error, Problem, each3, finite, non_negative};
use crate::rng::Rng;
use crate::{Real, c};
use nalgebra::Vector3;

/// What the autopilot measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<T: Real> {
    /// Euler angles (φ, θ, ψ) (rad).
    pub euler: Vector3<T>,
    /// Body rates (p, q, r) (rad/s).
    pub rates: Vector3<T>,
    /// Body velocity (u, v, w) (m/s); not used by the baseline law, but by estimators.
    pub velocity: Vector3<T>,
}

impl<T: Real> Measurement<T> {
    /// Check that every value is finite (fields `"euler"`, `"rates"`, `"velocity"`).
    pub fn validated(self) -> Result<Self, Error> {
        for i in 0..3 {
            finite("euler", self.euler[i])?;
            finite("rates", self.rates[i])?;
            finite("velocity", self.velocity[i])?;
        }
        Ok(self)
    }
}

/// Largest sensor error a configuration may give, in its field's SI unit (rad, rad/s,
/// rad/s/√Hz, rad/s/√s): 1, that is 57.3 deg (/s, /s/√Hz, /s/√s). The ADIS16470's noise
/// density is 7 000 times smaller; a sensor that errs by more measures nothing the
/// autopilot could fly on, and its noise would overflow the rates it measures.
pub const MAX_SENSOR_ERROR: f64 = 1.0;

/// `value` finite and of magnitude at most [`MAX_SENSOR_ERROR`] ([`Problem::OutOfRange`]).
fn within_sensor_bound<T: Real>(field: &'static str, value: T) -> Result<T, Error> {
    if finite(field, value)?.abs() > c(MAX_SENSOR_ERROR) {
        return Err(Error::invalid(field, Problem::OutOfRange));
    }
    Ok(value)
}

/// Longest measurement delay (control steps) the delay line holds.
pub const MAX_DELAY_STEPS: usize = 64;

/// Sensor errors (SI units; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorConfig<T: Real> {
    /// Gyro noise density N (rad/s/√Hz).
    pub gyro_noise_density: T,
    /// Gyro bias random walk K (rad/s/√s).
    pub gyro_bias_random_walk: T,
    /// Gyro bias at the start (rad/s).
    pub gyro_bias: Vector3<T>,
    /// Attitude-estimate white noise, standard deviation per sample (rad).
    pub attitude_noise: T,
    /// Attitude-estimate bias (rad).
    pub attitude_bias: Vector3<T>,
    /// Measurement delay d (control steps), at most [`MAX_DELAY_STEPS`].
    pub delay_steps: usize,
    /// Seed of the noise.
    pub seed: u64,
}

impl<T: Real> SensorConfig<T> {
    /// Perfect sensors.
    pub fn perfect() -> Self {
        SensorConfig {
            gyro_noise_density: T::zero(),
            gyro_bias_random_walk: T::zero(),
            gyro_bias: Vector3::zeros(),
            attitude_noise: T::zero(),
            attitude_bias: Vector3::zeros(),
            delay_steps: 0,
            seed: 0,
        }
    }

    fn perfect_with_seed(seed: u64) -> Self {
        SensorConfig {
            seed,
            ..Self::perfect()
        }
    }

    /// Check every field, the one place they are checked (errors name the bare field:
    /// `"gyro_noise_density"`, `"gyro_bias[2]"`, `"delay_steps"`, ...): noise densities,
    /// random walk and attitude noise finite and ≥ 0, biases finite, each of magnitude at
    /// most [`MAX_SENSOR_ERROR`], the delay at most [`MAX_DELAY_STEPS`].
    pub fn validated(self) -> Result<Self, Error> {
        for (field, value) in [
            ("gyro_noise_density", self.gyro_noise_density),
            ("gyro_bias_random_walk", self.gyro_bias_random_walk),
            ("attitude_noise", self.attitude_noise),
        ] {
            within_sensor_bound(field, non_negative(field, value)?)?;
        }
        each3(
            crate::components!("gyro_bias"),
            &self.gyro_bias,
            within_sensor_bound,
        )?;
        each3(
            crate::components!("attitude_bias"),
            &self.attitude_bias,
            within_sensor_bound,
        )?;
        if self.delay_steps > MAX_DELAY_STEPS {
            return Err(Error::invalid("delay_steps", Problem::OutOfRange));
        }
        Ok(self)
    }
}

/// Sensors in flight: the configuration and the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensors<T: Real> {
    config: SensorConfig<T>,
    rng: Rng,
    bias: Vector3<T>,
    line: [Measurement<T>; MAX_DELAY_STEPS + 1],
    /// Measurements taken so far.
    taken: usize,
    /// True when the sensors add no error and no delay (the measurement is the truth).
    perfect: bool,
}

impl<T: Real> Sensors<T> {
    /// Validate the configuration and start (bias at its initial value).
    pub fn new(config: SensorConfig<T>) -> Result<Self, Error> {
        let config = config.validated()?;
        let zero = Measurement {
            euler: Vector3::zeros(),
            rates: Vector3::zeros(),
            velocity: Vector3::zeros(),
        };
        Ok(Sensors {
            config,
            rng: Rng::new(config.seed),
            bias: config.gyro_bias,
            line: [zero; MAX_DELAY_STEPS + 1],
            taken: 0,
            perfect: config == SensorConfig::perfect_with_seed(config.seed),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig<T> {
        &self.config
    }

    /// The gyro bias now (rad/s).
    pub fn gyro_bias(&self) -> Vector3<T> {
        self.bias
    }

    /// Back to the start: the same noise again.
    pub fn reset(&mut self) {
        self.rng = Rng::new(self.config.seed);
        self.bias = self.config.gyro_bias;
        self.taken = 0;
    }

    /// Measure the true state `truth` at one control step of length `dt` (s) and return
    /// what the flight computer sees now (delayed by [`SensorConfig::delay_steps`]).
    pub fn measure(&mut self, truth: &Measurement<T>, dt: T) -> Measurement<T> {
        if self.perfect {
            return *truth;
        }
        let cfg = &self.config;
        let white = cfg.gyro_noise_density / dt.sqrt();
        let walk = cfg.gyro_bias_random_walk * dt.sqrt();
        let mut rates = truth.rates + self.bias;
        let mut euler = truth.euler + cfg.attitude_bias;
        for k in 0..3 {
            if white > T::zero() {
                rates[k] += white * self.rng.normal();
            }
            if cfg.attitude_noise > T::zero() {
                euler[k] += cfg.attitude_noise * self.rng.normal();
            }
        }
        if walk > T::zero() {
            for k in 0..3 {
                self.bias[k] += walk * self.rng.normal();
            }
        }
        let now = Measurement {
            euler,
            rates,
            velocity: truth.velocity,
        };
        let len = MAX_DELAY_STEPS + 1;
        self.line[self.taken % len] = now;
        self.taken += 1;
        let back = cfg.delay_steps.min(self.taken - 1);
        self.line[(self.taken - 1 - back) % len]
    }
}
