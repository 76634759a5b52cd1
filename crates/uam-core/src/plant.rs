//! The 6-DOF octa-rotor plant, eqs. 1-9, with rotor lag and saturation, integrated by
//! fixed-step RK4. Attitude is a unit quaternion (no gimbal lock); Euler angles are
//! derived from it for the autopilot.

use crate::error::{Error, finite, positive};
use crate::params::{NUM_ROTORS, VehicleParams};
use crate::{Real, c};
use nalgebra::{Quaternion, SVector, UnitQuaternion, Vector3};

/// Length of the flat state vector: position 3, velocity 3, quaternion 4, rates 3, rotors 8.
const STATE_LEN: usize = 13 + NUM_ROTORS;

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

    fn to_vector(self) -> SVector<T, STATE_LEN> {
        let mut x = SVector::<T, STATE_LEN>::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&self.position);
        x.fixed_rows_mut::<3>(3).copy_from(&self.velocity);
        x.fixed_rows_mut::<4>(6).copy_from(&self.attitude.as_ref().coords);
        x.fixed_rows_mut::<3>(10).copy_from(&self.rates);
        for (xi, &u) in x.iter_mut().skip(13).zip(self.rotors.iter()) {
            *xi = u;
        }
        x
    }

    fn from_vector(x: &SVector<T, STATE_LEN>) -> Self {
        let mut rotors = [T::zero(); NUM_ROTORS];
        for (u, &xi) in rotors.iter_mut().zip(x.iter().skip(13)) {
            *u = xi;
        }
        PlantState {
            position: x.fixed_rows::<3>(0).into_owned(),
            velocity: x.fixed_rows::<3>(3).into_owned(),
            attitude: UnitQuaternion::from_quaternion(Quaternion::from(
                x.fixed_rows::<4>(6).into_owned(),
            )),
            rates: x.fixed_rows::<3>(10).into_owned(),
            rotors,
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
}

impl<T: Real> Plant<T> {
    /// A plant with the given true parameters (validated) and failed rotors (no thrust).
    pub fn new(params: VehicleParams<T>, failed: [bool; NUM_ROTORS]) -> Result<Self, Error> {
        Ok(Plant { params: params.validated()?, failed })
    }

    /// The plant's true parameters.
    pub fn params(&self) -> &VehicleParams<T> {
        &self.params
    }

    /// Rotor force and moment for rotor states `rotors`, eqs. 6-9.
    pub fn forces(&self, rotors: &[T; NUM_ROTORS]) -> PlantForces<T> {
        let k = self.params.rotor_thrust_max();
        let mut thrust = [T::zero(); NUM_ROTORS];
        for ((t, &u), &failed) in thrust.iter_mut().zip(rotors.iter()).zip(self.failed.iter()) {
            // T_i = η T_max u_i (eq. 7); a failed rotor produces nothing.
            *t = if failed { T::zero() } else { k * u };
        }
        let (fz, moment) = self.params.wrench_from_thrusts(&thrust);
        PlantForces { thrust: fz, moment }
    }

    /// Angular acceleration from eq. 2 plus the disturbance on the rate dynamics (eqs. 22-24).
    pub fn angular_acceleration(
        &self,
        rates: &Vector3<T>,
        moment: &Vector3<T>,
        disturbance: &Vector3<T>,
    ) -> Vector3<T> {
        let inertia = &self.params.inertia;
        let h = rates.component_mul(inertia);
        (moment - rates.cross(&h)).component_div(inertia) + disturbance
    }

    fn derivative(
        &self,
        x: &SVector<T, STATE_LEN>,
        throttle_command: &[T; NUM_ROTORS],
        disturbance: &Vector3<T>,
    ) -> SVector<T, STATE_LEN> {
        let s = PlantState::from_vector(x);
        // The raw quaternion, not renormalised inside a step, so RK4 keeps its order.
        let q = Quaternion::from(x.fixed_rows::<4>(6).into_owned());
        let forces = self.forces(&s.rotors);
        let p = &self.params;

        let mut dx = SVector::<T, STATE_LEN>::zeros();
        // Position: ṗ_I = C_B^I v_B.
        dx.fixed_rows_mut::<3>(0).copy_from(&(s.attitude * s.velocity));
        // Eq. 1: v̇_B = -ω × v_B + C_I^B g_I + ΣF_B / m.
        let g_body = s.attitude.inverse_transform_vector(&Vector3::new(
            T::zero(),
            T::zero(),
            p.gravity,
        ));
        let f_body = Vector3::new(T::zero(), T::zero(), forces.thrust / p.mass);
        dx.fixed_rows_mut::<3>(3).copy_from(&(-s.rates.cross(&s.velocity) + g_body + f_body));
        // q̇ = ½ q ⊗ (0, ω).
        let omega = Quaternion::from_parts(T::zero(), s.rates);
        let qdot = (q * omega) * c::<T>(0.5);
        dx.fixed_rows_mut::<4>(6).copy_from(&qdot.coords);
        // Eq. 2 with the disturbance of eqs. 22-24.
        dx.fixed_rows_mut::<3>(10)
            .copy_from(&self.angular_acceleration(&s.rates, &forces.moment, disturbance));
        // Rotor lag: τ_a u̇ = clip(u_c, 0, 1) - u.
        let tau = p.actuator_time_constant;
        for ((d, &u), &uc) in dx
            .iter_mut()
            .skip(13)
            .zip(s.rotors.iter())
            .zip(throttle_command.iter())
        {
            *d = (clip_unit(uc) - u) / tau;
        }
        dx
    }

    /// Advance `state` by `dt` with one classical RK4 step, holding the throttle command
    /// and the disturbance constant (zero-order hold). The quaternion is renormalised
    /// after the step.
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
        let x = state.to_vector();
        let half = c::<T>(0.5) * dt;
        let k1 = self.derivative(&x, throttle_command, disturbance);
        let k2 = self.derivative(&(x + k1 * half), throttle_command, disturbance);
        let k3 = self.derivative(&(x + k2 * half), throttle_command, disturbance);
        let k4 = self.derivative(&(x + k3 * dt), throttle_command, disturbance);
        let x_next = x + (k1 + (k2 + k3) * c::<T>(2.0) + k4) * (dt / c::<T>(6.0));
        *state = PlantState::from_vector(&x_next);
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
