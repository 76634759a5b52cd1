//! The baseline two-loop autopilot (section 3.1): feedback linearisation with first-order
//! desired error dynamics, outer loop on the Euler angles (eqs. 10-21) and inner loop on
//! the body rates (eqs. 22-36, errata corrected), with an input for a disturbance
//! estimate, a collective thrust that holds altitude, and control allocation.

use crate::control::{Allocation, AllocationMethod, Allocator, Wrench};
use crate::error::{Error, Problem, finite, invertible};
use crate::vehicle::{Measurement, NUM_ROTORS, VehicleParams};
use crate::{Real, c};
use nalgebra::Vector3;

pub use crate::error::EULER_LIMIT_DEG;

/// Time constants of the desired first-order error dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutopilotGains<T: Real> {
    /// (τ_φ, τ_θ, τ_ψ) of eqs. 10-12 (s). Eq. 55: 0.5 s each.
    pub tau_outer: Vector3<T>,
    /// (τ_p, τ_q, τ_r) of eqs. 25-27 (s). Eq. 56: 0.1 s each.
    pub tau_inner: Vector3<T>,
}

impl<T: Real> AutopilotGains<T> {
    /// The paper's design values, eqs. 55-56.
    pub fn paper() -> Self {
        AutopilotGains {
            tau_outer: Vector3::repeat(c(0.5)),
            tau_inner: Vector3::repeat(c(0.1)),
        }
    }

    /// Check every time constant is finite and positive, with a finite reciprocal.
    pub fn validated(self) -> Result<Self, Error> {
        const OUTER: [&str; 3] = ["tau_outer[0]", "tau_outer[1]", "tau_outer[2]"];
        const INNER: [&str; 3] = ["tau_inner[0]", "tau_inner[1]", "tau_inner[2]"];
        for i in 0..3 {
            // The laws use 1/τ (eqs. 13-15, 28-30).
            invertible(OUTER[i], self.tau_outer[i])?;
            invertible(INNER[i], self.tau_inner[i])?;
        }
        Ok(self)
    }
}

/// Everything one autopilot step computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutopilotOutput<T: Real> {
    /// Body-rate command (p_c, q_c, r_c) from the outer loop (rad/s), eqs. 13-15.
    pub rate_command: Vector3<T>,
    /// Moment command (L_c, M_c, N_c) from the inner loop (N·m), eqs. 28-30.
    pub moment_command: Vector3<T>,
    /// Collective force command ΣF_z,c (N, negative is up).
    pub thrust_command: T,
    /// The allocation of that wrench to the rotors.
    pub allocation: Allocation<T>,
}

/// The two-loop autopilot: the controller's model of the vehicle, the gains and the
/// allocator. Stateless: a step is a pure function of measurement and command.
///
/// # Example
///
/// Level, at rest and on the command, with no disturbance estimate: no rate and no
/// moment are commanded, and the collective holds the weight m g (negative is up in the
/// FRD body frame), which the allocator produces. A roll error e gives the first-order
/// rate command p_c = e / τ_φ of eq. 13.
///
/// ```
/// use nalgebra::Vector3;
/// use uam_core::{AllocationMethod, Autopilot, AutopilotGains, Measurement, VehicleParams};
///
/// fn main() -> Result<(), uam_core::Error> {
///     let vehicle = VehicleParams::<f64>::paper();
///     let gains = AutopilotGains::paper();
///     let autopilot = Autopilot::new(vehicle, gains, AllocationMethod::default(), [false; 8])?;
///     let zero = Vector3::zeros();
///     let level = Measurement { euler: zero, rates: zero, velocity: zero };
///     let hover = autopilot.step(&level, &zero, &zero)?;
///     assert_eq!((hover.rate_command, hover.moment_command), (zero, zero));
///     let weight = vehicle.mass * vehicle.gravity; // 320 kg · 9.81 m/s² = 3139.2 N
///     assert!((hover.thrust_command + weight).abs() < 1e-9);
///     assert!((hover.allocation.achieved.thrust + weight).abs() < 1e-9);
///
///     let roll_error = 0.1; // rad
///     let step = autopilot.step(&level, &Vector3::new(roll_error, 0.0, 0.0), &zero)?;
///     assert!((step.rate_command.x - roll_error / gains.tau_outer.x).abs() < 1e-12);
///     Ok(())
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Autopilot<T: Real> {
    model: VehicleParams<T>,
    gains: AutopilotGains<T>,
    allocator: Allocator<T>,
    /// 1/τ of both loops (K_φ of eq. 16 and K_p, K_q, K_r of eqs. 31-33), precomputed.
    inverse_tau_outer: Vector3<T>,
    inverse_tau_inner: Vector3<T>,
}

impl<T: Real> Autopilot<T> {
    /// An autopilot for the vehicle `model` (what the controller believes), with `gains`,
    /// allocating with `method` around the `failed` rotors.
    pub fn new(
        model: VehicleParams<T>,
        gains: AutopilotGains<T>,
        method: AllocationMethod,
        failed: [bool; NUM_ROTORS],
    ) -> Result<Self, Error> {
        let model = model.validated()?;
        let gains = gains.validated()?;
        Ok(Autopilot {
            model,
            gains,
            allocator: Allocator::new(&model, method, failed)?,
            inverse_tau_outer: gains.tau_outer.map(|t| T::one() / t),
            inverse_tau_inner: gains.tau_inner.map(|t| T::one() / t),
        })
    }

    /// The controller's vehicle model.
    pub fn model(&self) -> &VehicleParams<T> {
        &self.model
    }

    /// The gains.
    pub fn gains(&self) -> &AutopilotGains<T> {
        &self.gains
    }

    /// The allocator.
    pub fn allocator(&self) -> &Allocator<T> {
        &self.allocator
    }

    /// Tell the allocator the health of every rotor (see [`Allocator::set_health`]);
    /// allocation-free, for a fault reported in flight.
    pub fn set_rotor_health(&mut self, health: &[T; NUM_ROTORS]) -> Result<(), Error> {
        self.allocator.set_health(health)
    }

    /// Outer loop, eqs. 13-21: body-rate command from the Euler-angle error.
    /// The yaw error is wrapped to (-π, π].
    pub fn rate_command(
        &self,
        euler: &Vector3<T>,
        rates: &Vector3<T>,
        command: &Vector3<T>,
    ) -> Result<Vector3<T>, Error> {
        self.outer_loop(euler, rates, command)
            .map(|(rate_command, _)| rate_command)
    }

    /// The outer loop and the tilt factor cos φ cos θ, sharing one evaluation of the
    /// trigonometric functions.
    fn outer_loop(
        &self,
        euler: &Vector3<T>,
        rates: &Vector3<T>,
        command: &Vector3<T>,
    ) -> Result<(Vector3<T>, T), Error> {
        euler_in_range(euler)?;
        let (q, r) = (rates.y, rates.z);
        let (sin_phi, cos_phi) = euler.x.sin_cos();
        let (sin_theta, cos_theta) = euler.y.sin_cos();
        let tan_theta = sin_theta / cos_theta;
        let k = &self.inverse_tau_outer;
        let inv_cos_phi = T::one() / cos_phi;
        let error = attitude_error(command, euler);
        // Eqs. 16-18: K_φ = 1/τ_φ, K_θ = 1/(τ_θ cos φ), K_ψ = cos θ / (τ_ψ cos φ).
        let gain = Vector3::new(k.x, k.y * inv_cos_phi, k.z * cos_theta * inv_cos_phi);
        // Eqs. 19-21: bias terms holding the trim.
        let tan_phi = sin_phi * inv_cos_phi;
        let bias = Vector3::new(
            -q * sin_phi * tan_theta - r * cos_phi * tan_theta,
            r * tan_phi,
            -q * tan_phi,
        );
        Ok((gain.component_mul(&error) + bias, cos_phi * cos_theta))
    }

    /// Inner loop, eqs. 28-36 (corrected): moment command from the rate error, with the
    /// disturbance estimate d̂ (rad/s²) subtracted:
    /// L_c = I_xx (K_p (p_c − p) − d̂_p) + L_b, with L_b = −(I_yy − I_zz) q r, etc.
    pub fn moment_command(
        &self,
        rates: &Vector3<T>,
        rate_command: &Vector3<T>,
        disturbance_estimate: &Vector3<T>,
    ) -> Vector3<T> {
        let i = &self.model.inertia;
        let (p, q, r) = (rates.x, rates.y, rates.z);
        let accel = self
            .inverse_tau_inner
            .component_mul(&(rate_command - rates))
            - disturbance_estimate;
        let bias = Vector3::new(
            -(i.y - i.z) * q * r,
            -(i.z - i.x) * p * r,
            -(i.x - i.y) * p * q,
        );
        i.component_mul(&accel) + bias
    }

    /// Collective force that holds altitude while tilted: ΣF_z,c = −m g / (cos φ cos θ).
    pub fn thrust_command(&self, euler: &Vector3<T>) -> T {
        self.thrust_for_tilt(euler.x.cos() * euler.y.cos())
    }

    fn thrust_for_tilt(&self, cos_phi_cos_theta: T) -> T {
        -self.model.mass * self.model.gravity / cos_phi_cos_theta
    }

    /// One full control step: outer loop, inner loop with the disturbance estimate,
    /// collective, allocation.
    pub fn step(
        &self,
        measurement: &Measurement<T>,
        command: &Vector3<T>,
        disturbance_estimate: &Vector3<T>,
    ) -> Result<AutopilotOutput<T>, Error> {
        let m = measurement.validated()?;
        for i in 0..3 {
            finite("command", command[i])?;
            finite("disturbance_estimate", disturbance_estimate[i])?;
        }
        let (rate_command, tilt) = self.outer_loop(&m.euler, &m.rates, command)?;
        let moment_command = self.moment_command(&m.rates, &rate_command, disturbance_estimate);
        let thrust_command = self.thrust_for_tilt(tilt);
        self.allocated(rate_command, moment_command, thrust_command)
            .map_err(|e| {
                let inputs = [
                    ("rates", m.rates),
                    ("command", *command),
                    ("disturbance_estimate", *disturbance_estimate),
                ];
                self.culprit(e, &inputs)
            })
    }

    /// A command that came out NaN or infinite from finite inputs (the allocator's
    /// `"moment_command"` / `"thrust_command"` [`Problem::NotFinite`]) is the overflow of
    /// the largest of them: `error` becomes that input's [`Problem::Overflow`], naming
    /// it, or `"tau_outer"` / `"tau_inner"` when a gain 1/τ is larger still. Runs only on
    /// the error path; any other error is returned as it is.
    #[cold]
    fn culprit(&self, error: Error, inputs: &[(&'static str, Vector3<T>)]) -> Error {
        let derived = matches!(
            error,
            Error::Invalid {
                field: "moment_command" | "thrust_command",
                problem: Problem::NotFinite
            }
        );
        if !derived {
            return error;
        }
        let gains = [
            ("tau_outer", self.inverse_tau_outer),
            ("tau_inner", self.inverse_tau_inner),
        ];
        let mut worst = ("moment_command", T::zero());
        for &(field, v) in inputs.iter().chain(gains.iter()) {
            let size = v.amax();
            if size > worst.1 {
                worst = (field, size);
            }
        }
        Error::invalid(worst.0, Problem::Overflow)
    }

    /// The output of a step whose commands are these: the wrench allocated to throttles.
    fn allocated(
        &self,
        rate_command: Vector3<T>,
        moment_command: Vector3<T>,
        thrust_command: T,
    ) -> Result<AutopilotOutput<T>, Error> {
        let allocation = self.allocator.allocate(&Wrench {
            thrust: thrust_command,
            moment: moment_command,
        })?;
        Ok(AutopilotOutput {
            rate_command,
            moment_command,
            thrust_command,
            allocation,
        })
    }
}

/// The attitude error of the outer loop, command minus attitude (rad), the yaw error
/// wrapped to (−π, π].
pub fn attitude_error<T: Real>(command: &Vector3<T>, euler: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        command.x - euler.x,
        command.y - euler.y,
        wrap_pi(command.z - euler.z),
    )
}

/// [`Error::EulerSingularity`] for |roll| or |pitch| beyond [`EULER_LIMIT_DEG`], the
/// attitudes the Euler-angle autopilot cannot fly (its loss-of-control bound).
pub fn euler_in_range<T: Real>(euler: &Vector3<T>) -> Result<(), Error> {
    let limit = c::<T>(EULER_LIMIT_DEG.to_radians());
    if euler.x.abs() > limit {
        return Err(Error::EulerSingularity { axis: "roll" });
    }
    if euler.y.abs() > limit {
        return Err(Error::EulerSingularity { axis: "pitch" });
    }
    Ok(())
}

/// A command an external controller gives in place of one of the autopilot's loops (a
/// reinforcement-learning agent, a user's own law): the loops below it stay ours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExternalCommand<T: Real> {
    /// None: both loops are ours, from the attitude command.
    None,
    /// The body-rate command (p_c, q_c, r_c) (rad/s) in place of the outer loop; the inner
    /// loop (with the disturbance estimate), the collective and the allocation are ours.
    Rates(Vector3<T>),
    /// The moment command (L, M, N) (N·m) in place of both loops; the collective and the
    /// allocation are ours, and the disturbance estimate is not added.
    Moments(Vector3<T>),
    /// The rotor throttles in [0, 1] (rotors 1..8) in place of the whole autopilot.
    Throttles([T; NUM_ROTORS]),
}

impl<T: Real> Autopilot<T> {
    /// [`Autopilot::step`] with `external` in place of the loops it replaces. The output's
    /// `rate_command` is zero where the outer loop was replaced by moments or throttles;
    /// with throttles, `moment_command` and `thrust_command` are what the throttles give
    /// through the allocator's effectiveness Ψ (all of it achieved, none unallocated).
    /// Errors as [`Autopilot::step`], and `"external.rates"`, `"external.moments"` or
    /// `"external.throttles"` not finite (throttles also outside [0, 1]).
    pub fn step_with(
        &self,
        measurement: &Measurement<T>,
        command: &Vector3<T>,
        disturbance_estimate: &Vector3<T>,
        external: &ExternalCommand<T>,
    ) -> Result<AutopilotOutput<T>, Error> {
        // What the moment command is computed from, for an error's culprit.
        let (rate_command, moment_command, inputs) = match external {
            ExternalCommand::None => {
                return self.step(measurement, command, disturbance_estimate);
            }
            ExternalCommand::Rates(rates) => {
                let m = measurement.validated()?;
                for i in 0..3 {
                    finite("external.rates", rates[i])?;
                    finite("disturbance_estimate", disturbance_estimate[i])?;
                }
                (
                    *rates,
                    self.moment_command(&m.rates, rates, disturbance_estimate),
                    [
                        ("rates", m.rates),
                        ("external.rates", *rates),
                        ("disturbance_estimate", *disturbance_estimate),
                    ],
                )
            }
            ExternalCommand::Moments(moments) => {
                measurement.validated()?;
                for i in 0..3 {
                    finite("external.moments", moments[i])?;
                }
                let none = ("external.moments", Vector3::zeros());
                (
                    Vector3::zeros(),
                    *moments,
                    [("external.moments", *moments), none, none],
                )
            }
            ExternalCommand::Throttles(throttles) => {
                for &t in throttles {
                    if !(finite("external.throttles", t)? >= T::zero() && t <= T::one()) {
                        return Err(Error::invalid("external.throttles", Problem::OutOfRange));
                    }
                }
                let w = Wrench::from_vector(
                    &(self.allocator.effectiveness()
                        * nalgebra::SVector::<T, NUM_ROTORS>::from(*throttles)),
                );
                let none = Wrench {
                    thrust: T::zero(),
                    moment: Vector3::zeros(),
                };
                return Ok(AutopilotOutput {
                    rate_command: Vector3::zeros(),
                    moment_command: w.moment,
                    thrust_command: w.thrust,
                    allocation: Allocation {
                        throttle: *throttles,
                        achieved: w,
                        unallocated: none,
                    },
                });
            }
        };
        // The tilt-compensated collective, singular where the outer loop is.
        euler_in_range(&measurement.euler)?;
        let thrust_command = self.thrust_command(&measurement.euler);
        self.allocated(rate_command, moment_command, thrust_command)
            .map_err(|e| self.culprit(e, &inputs))
    }
}

/// Wrap an angle to (−π, π].
pub fn wrap_pi<T: Real>(angle: T) -> T {
    let two_pi = T::two_pi();
    let wrapped = angle - two_pi * ((angle + T::pi()) / two_pi).floor();
    if wrapped <= -T::pi() {
        wrapped + two_pi
    } else {
        wrapped
    }
}
