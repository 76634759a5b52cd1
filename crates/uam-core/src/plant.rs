//! The 6-DOF octa-rotor plant, eqs. 1-9, with rotor lag and saturation, integrated by
//! fixed-step RK4. Attitude is a unit quaternion (no gimbal lock); Euler angles are
//! derived from it for the autopilot.

use crate::error::{Error, finite, positive};
use crate::params::{NUM_ROTORS, VehicleParams};
use crate::{Real, c};
use nalgebra::{Quaternion, SMatrix, SVector, UnitQuaternion, Vector3};

/// The plant's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState<T: Real> {
    /// Position in the NED inertial frame (m).
    pub position: Vector3<T>,
    /// Velocity in the body frame (u, v, w) (m/s).
    pub velocity: Vector3<T>,
    /// Attitude, rotating body-frame vectors into the inertial frame.
    pub attitude: UnitQuaternion<T>,
    /// Body rates (p, q, r) (rad/s).
    pub rates: Vector3<T>,
    /// Rotor throttle states u_i in [0, 1] (after the actuator lag).
    pub rotors: [T; NUM_ROTORS],
}

impl<T: Real> PlantState<T> {
    /// At rest at the origin, level, rotors at `throttle`.
    pub fn at_rest(throttle: T) -> Self {
        PlantState {
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            rates: Vector3::zeros(),
            rotors: [throttle; NUM_ROTORS],
        }
    }

    /// Euler angles (φ, θ, ψ) of the 3-2-1 sequence (rad).
    pub fn euler(&self) -> Vector3<T> {
        let (roll, pitch, yaw) = self.attitude.euler_angles();
        Vector3::new(roll, pitch, yaw)
    }
}

/// The time derivative of a [`PlantState`] (and RK4's intermediate states, whose
/// quaternion is not yet renormalised).
#[derive(Clone, Copy)]
struct Raw<T: Real> {
    position: Vector3<T>,
    velocity: Vector3<T>,
    quaternion: Quaternion<T>,
    rates: Vector3<T>,
    rotors: SVector<T, NUM_ROTORS>,
}

impl<T: Real> Raw<T> {
    fn of(s: &PlantState<T>) -> Self {
        Raw {
            position: s.position,
            velocity: s.velocity,
            quaternion: *s.attitude.quaternion(),
            rates: s.rates,
            rotors: SVector::from(s.rotors),
        }
    }

    /// self + h k
    fn plus(&self, k: &Raw<T>, h: T) -> Self {
        Raw {
            position: self.position + k.position * h,
            velocity: self.velocity + k.velocity * h,
            quaternion: self.quaternion + k.quaternion * h,
            rates: self.rates + k.rates * h,
            rotors: self.rotors + k.rotors * h,
        }
    }
}

/// Forces and moments on the plant at one instant (for logging and for estimators).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantForces<T: Real> {
    /// Total body-z rotor force ΣF_z (N, negative is up).
    pub thrust: T,
    /// Total rotor moment ΣM_B (N·m), eq. 8.
    pub moment: Vector3<T>,
}

/// The plant: its (true) parameters and which rotors have failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant<T: Real> {
    params: VehicleParams<T>,
    failed: [bool; NUM_ROTORS],
    /// Ψ of eq. 52 with the failed rotors' columns zero.
    effectiveness: SMatrix<T, 4, NUM_ROTORS>,
    /// 1/m and 1/τ_a, so that the RK4 derivative divides less.
    inverse_mass: T,
    inverse_tau: T,
}

impl<T: Real> Plant<T> {
    /// A plant with the given true parameters (validated) and failed rotors (no thrust).
    pub fn new(params: VehicleParams<T>, failed: [bool; NUM_ROTORS]) -> Result<Self, Error> {
        let params = params.validated()?;
        Ok(Plant {
            params,
            failed,
            effectiveness: params.effectiveness(&failed),
            inverse_mass: T::one() / params.mass,
            inverse_tau: T::one() / params.actuator_time_constant,
        })
    }

    /// The plant's true parameters.
    pub fn params(&self) -> &VehicleParams<T> {
        &self.params
    }

    /// Which rotors have failed.
    pub fn failed(&self) -> [bool; NUM_ROTORS] {
        self.failed
    }

    /// Rotor force and moment for rotor states `rotors`, eqs. 6-9.
    pub fn forces(&self, rotors: &[T; NUM_ROTORS]) -> PlantForces<T> {
        self.forces_of(&SVector::from(*rotors))
    }

    fn forces_of(&self, rotors: &SVector<T, NUM_ROTORS>) -> PlantForces<T> {
        let w = self.effectiveness * rotors;
        PlantForces {
            thrust: w.x,
            moment: Vector3::new(w.y, w.z, w.w),
        }
    }

    /// Angular acceleration from eq. 2 plus the disturbance on the rate dynamics (eqs. 22-24).
    pub fn angular_acceleration(
        &self,
        rates: &Vector3<T>,
        moment: &Vector3<T>,
        disturbance: &Vector3<T>,
    ) -> Vector3<T> {
        self.params.angular_acceleration(rates, moment) + disturbance
    }

    fn derivative(
        &self,
        x: &Raw<T>,
        throttle_command: &SVector<T, NUM_ROTORS>,
        disturbance: &Vector3<T>,
    ) -> Raw<T> {
        let p = &self.params;
        let forces = self.forces_of(&x.rotors);
        // Inside an RK4 step the quaternion is off unit length by O(dt⁵) at most; the
        // rotation uses it as is and the step renormalises at its end.
        let attitude = UnitQuaternion::new_unchecked(x.quaternion);
        let g_body =
            attitude.inverse_transform_vector(&Vector3::new(T::zero(), T::zero(), p.gravity));
        let f_body = Vector3::new(T::zero(), T::zero(), forces.thrust * self.inverse_mass);
        Raw {
            // ṗ_I = C_B^I v_B.
            position: attitude.transform_vector(&x.velocity),
            // Eq. 1: v̇_B = −ω × v_B + C_I^B g_I + ΣF_B / m.
            velocity: -x.rates.cross(&x.velocity) + g_body + f_body,
            // q̇ = ½ q ⊗ (0, ω).
            quaternion: (x.quaternion * Quaternion::from_parts(T::zero(), x.rates)) * c::<T>(0.5),
            // Eq. 2 with the disturbance of eqs. 22-24.
            rates: self.angular_acceleration(&x.rates, &forces.moment, disturbance),
            // Rotor lag: τ_a u̇ = clip(u_c, 0, 1) − u.
            rotors: (throttle_command - x.rotors) * self.inverse_tau,
        }
    }

    /// Advance `state` by `dt` with one classical RK4 step, holding the throttle command
    /// and the disturbance constant (zero-order hold). The throttle command is clipped
    /// to [0, 1]; the quaternion is renormalised after the step.
    pub fn step(
        &self,
        state: &mut PlantState<T>,
        throttle_command: &[T; NUM_ROTORS],
        disturbance: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        positive("dt", dt)?;
        for &u in throttle_command {
            finite("throttle_command", u)?;
        }
        for i in 0..3 {
            finite("disturbance", disturbance[i])?;
        }
        let command = SVector::from(*throttle_command).map(clip_unit);
        let x = Raw::of(state);
        let half = c::<T>(0.5) * dt;
        let k1 = self.derivative(&x, &command, disturbance);
        let k2 = self.derivative(&x.plus(&k1, half), &command, disturbance);
        let k3 = self.derivative(&x.plus(&k2, half), &command, disturbance);
        let k4 = self.derivative(&x.plus(&k3, dt), &command, disturbance);
        let sixth = dt / c::<T>(6.0);
        let two = c::<T>(2.0);
        let next = x
            .plus(&k1, sixth)
            .plus(&k2, sixth * two)
            .plus(&k3, sixth * two)
            .plus(&k4, sixth);
        let mut rotors = [T::zero(); NUM_ROTORS];
        for (u, &v) in rotors.iter_mut().zip(next.rotors.iter()) {
            *u = v;
        }
        *state = PlantState {
            position: next.position,
            velocity: next.velocity,
            attitude: UnitQuaternion::from_quaternion(next.quaternion),
            rates: next.rates,
            rotors,
        };
        Ok(())
    }
}

/// Clip a throttle to [0, 1]; NaN maps to 0.
pub(crate) fn clip_unit<T: Real>(u: T) -> T {
    if u > T::one() {
        T::one()
    } else if u > T::zero() {
        u
    } else {
        T::zero()
    }
}
