//! The 6-DOF octa-rotor plant, eqs. 1-9, with rotor lag and saturation, integrated by
//! fixed-step RK4. Attitude is a unit quaternion (no gimbal lock); Euler angles are
//! derived from it for the autopilot.

use crate::error::{Error, Problem, each3, finite, positive};
use crate::vehicle::{AeroLoads, RotorAero, RotorHubs};
use crate::vehicle::{NUM_ROTORS, VehicleParams};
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
    /// Total rotor moment ΣM_B about the centre of gravity (N·m), eq. 8.
    pub moment: Vector3<T>,
}

/// A payload added or released in flight: a point mass `mass` (kg; negative releases it)
/// at `position` (body FRD, from the geometric centre, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadChange<T: Real> {
    /// Mass added (kg); negative for a release.
    pub mass: T,
    /// Where it is, from the geometric centre (body FRD, m).
    pub position: Vector3<T>,
}

impl<T: Real> PayloadChange<T> {
    /// Check every field, the one place a payload change is checked (bare fields
    /// `"mass"`, `"position[k]"`: finite).
    pub fn validated(self) -> Result<Self, Error> {
        finite("mass", self.mass)?;
        each3(crate::components!("position"), &self.position, finite)?;
        Ok(self)
    }
}

/// The plant: its true parameters (mass, inertia about the centre of gravity), where the
/// centre of gravity is, its aerodynamics, and the health of each rotor.
///
/// Rotor i sits at (x_i, y_i) of [`VehicleParams::rotor_geometry`] in the rotor plane, at
/// −`rotor_height` along body z (see [`RotorAero`]), all from the geometric centre; the
/// dynamics are about the centre of gravity at `cg_offset` from it, so rotor thrust gives
/// the moment (r_i − r_cg) × F_i and gravity none. Inertia is principal and about the CG
/// (products of inertia are neglected, also after a payload change). A rotor of health
/// h ∈ [0, 1] gives h times its thrust and counter-torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant<T: Real> {
    params: VehicleParams<T>,
    cg_offset: Vector3<T>,
    aero: RotorAero<T>,
    health: [T; NUM_ROTORS],
    /// Ψ of eq. 52 about the CG, each column scaled by its rotor's health.
    effectiveness: SMatrix<T, 4, NUM_ROTORS>,
    /// Rotor hubs from the CG (body, m).
    hubs: RotorHubs<T>,
    /// Per-rotor thrust at full throttle, η T_max h_i (N).
    rotor_thrust: [T; NUM_ROTORS],
    /// 1/m and 1/τ_a, so that the RK4 derivative divides less.
    inverse_mass: T,
    inverse_tau: T,
    with_aero: bool,
}

impl<T: Real> Plant<T> {
    /// A plant with the given true parameters (validated) and failed rotors (no thrust),
    /// its centre of gravity at the geometric centre, without aerodynamic loads.
    pub fn new(params: VehicleParams<T>, failed: [bool; NUM_ROTORS]) -> Result<Self, Error> {
        let params = params.validated()?;
        let health = failed.map(|f| if f { T::zero() } else { T::one() });
        let mut plant = Plant {
            params,
            cg_offset: Vector3::zeros(),
            aero: RotorAero::none(),
            health,
            effectiveness: SMatrix::zeros(),
            hubs: RotorHubs {
                x: [T::zero(); NUM_ROTORS],
                y: [T::zero(); NUM_ROTORS],
                z: [T::zero(); NUM_ROTORS],
            },
            rotor_thrust: [T::zero(); NUM_ROTORS],
            inverse_mass: T::one() / params.mass,
            inverse_tau: T::one() / params.actuator_time_constant,
            with_aero: false,
        };
        plant.rebuild();
        Ok(plant)
    }

    /// The same plant with its centre of gravity at `offset` from the geometric centre
    /// (body FRD, m; field `"cg_offset"`, finite).
    pub fn with_cg_offset(mut self, offset: Vector3<T>) -> Result<Self, Error> {
        for k in 0..3 {
            finite("cg_offset", offset[k])?;
        }
        self.cg_offset = offset;
        self.rebuild();
        Ok(self)
    }

    /// The same plant with the aerodynamic model `aero` (validated).
    pub fn with_aero(mut self, aero: RotorAero<T>) -> Result<Self, Error> {
        self.aero = aero.validated()?;
        self.with_aero = !self.aero.is_none();
        self.rebuild();
        Ok(self)
    }

    fn rebuild(&mut self) {
        let p = &self.params;
        let k = p.rotor_thrust_max();
        let z = -self.aero.rotor_height;
        for i in 0..NUM_ROTORS {
            let (x, y, spin) = p.rotor_geometry(i);
            let hub = Vector3::new(x, y, z) - self.cg_offset;
            let h = self.health[i];
            self.hubs.x[i] = hub.x;
            self.hubs.y[i] = hub.y;
            self.hubs.z[i] = hub.z;
            self.rotor_thrust[i] = k * h;
            // F_i = [0, 0, −T_i]: (r_i − r_cg) × F_i = [−ρ_y T_i, ρ_x T_i, 0]; R_i of eq. 9.
            self.effectiveness.set_column(
                i,
                &(nalgebra::Vector4::new(-T::one(), -hub.y, hub.x, spin * p.torque_coefficient)
                    * (k * h)),
            );
        }
        self.inverse_mass = T::one() / p.mass;
    }

    /// The plant's true parameters (after any payload change).
    pub fn params(&self) -> &VehicleParams<T> {
        &self.params
    }

    /// The centre of gravity, from the geometric centre (body FRD, m).
    pub fn cg_offset(&self) -> Vector3<T> {
        self.cg_offset
    }

    /// The aerodynamic model.
    pub fn aero(&self) -> &RotorAero<T> {
        &self.aero
    }

    /// Which rotors have failed completely (health 0).
    pub fn failed(&self) -> [bool; NUM_ROTORS] {
        self.health.map(|h| h == T::zero())
    }

    /// The health of each rotor, in [0, 1].
    pub fn health(&self) -> &[T; NUM_ROTORS] {
        &self.health
    }

    /// Rotor `rotor` (0-based) from now on gives `health` ∈ [0, 1] times its thrust
    /// (fields `"rotor"`, `"health"`). Allocation-free.
    pub fn set_rotor_health(&mut self, rotor: usize, health: T) -> Result<(), Error> {
        if rotor >= NUM_ROTORS {
            return Err(Error::invalid("rotor", Problem::OutOfRange));
        }
        if !(finite("health", health)? >= T::zero() && health <= T::one()) {
            return Err(Error::invalid("health", Problem::OutOfRange));
        }
        self.health[rotor] = health;
        self.rebuild();
        Ok(())
    }

    /// Add (or with a negative mass release) a point payload: the mass, the centre of
    /// gravity and the principal moments of inertia about the new CG change (parallel-axis
    /// theorem for both parts; products of inertia neglected). Errors name the bare
    /// field: those of [`PayloadChange::validated`], `"mass"` (a release that leaves no
    /// positive mass) or `"position"` (a release whose mass, at that position, carries
    /// more moment of inertia than the vehicle has: none would be left), both
    /// [`Problem::OutOfRange`]; the plant is left as it was.
    pub fn apply_payload(&mut self, change: &PayloadChange<T>) -> Result<(), Error> {
        change.validated()?;
        let m0 = self.params.mass;
        let m1 = m0 + change.mass;
        if m1 <= T::zero() {
            return Err(Error::invalid("mass", Problem::OutOfRange));
        }
        let cg = (self.cg_offset * m0 + change.position * change.mass) / m1;
        // Principal moments about an axis through the new CG: I_xx = Σ m (y² + z²), etc.
        let shift = |d: Vector3<T>, m: T| {
            Vector3::new(
                d.y * d.y + d.z * d.z,
                d.x * d.x + d.z * d.z,
                d.x * d.x + d.y * d.y,
            ) * m
        };
        let inertia = self.params.inertia
            + shift(self.cg_offset - cg, m0)
            + shift(change.position - cg, change.mass);
        if inertia.iter().any(|&v| !v.is_finite() || v <= T::zero()) {
            return Err(Error::invalid("position", Problem::OutOfRange));
        }
        self.params.mass = m1;
        self.params.inertia = inertia;
        self.cg_offset = cg;
        self.rebuild();
        Ok(())
    }

    /// Rotor force and moment (about the CG) for rotor states `rotors`, eqs. 6-9.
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

    /// Aerodynamic loads in state `state` with wind `wind` (NED, m/s).
    pub fn aero_loads(&self, state: &PlantState<T>, wind: &Vector3<T>) -> AeroLoads<T> {
        let air = state.velocity - state.attitude.inverse_transform_vector(wind);
        let thrust = core::array::from_fn(|i| self.rotor_thrust[i] * state.rotors[i]);
        let cp = self.aero.centre_of_pressure - self.cg_offset;
        self.aero
            .loads(&air, &state.rates, &self.hubs, &thrust, &cp)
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

    /// The state derivative; `EXTRA`: with the other forces (as an acceleration) and
    /// moments, which the plain flight (no aerodynamics, no extra loads) skips.
    fn derivative<const EXTRA: bool>(
        &self,
        x: &Raw<T>,
        throttle_command: &SVector<T, NUM_ROTORS>,
        acceleration: &Vector3<T>,
        moment: &Vector3<T>,
        angular_acceleration: &Vector3<T>,
    ) -> Raw<T> {
        let p = &self.params;
        let forces = self.forces_of(&x.rotors);
        // Inside an RK4 step the quaternion is off unit length by O(dt⁵) at most; the
        // rotation uses it as is and the step renormalises at its end.
        let attitude = UnitQuaternion::new_unchecked(x.quaternion);
        let g_body =
            attitude.inverse_transform_vector(&Vector3::new(T::zero(), T::zero(), p.gravity));
        let mut f_body = Vector3::new(T::zero(), T::zero(), forces.thrust * self.inverse_mass);
        let mut total_moment = forces.moment;
        if EXTRA {
            f_body += acceleration;
            total_moment += moment;
        }
        let moment = total_moment;
        Raw {
            // ṗ_I = C_B^I v_B.
            position: attitude.transform_vector(&x.velocity),
            // Eq. 1: v̇_B = −ω × v_B + C_I^B g_I + ΣF_B / m (rotors and the other forces).
            velocity: -x.rates.cross(&x.velocity) + g_body + f_body,
            // q̇ = ½ q ⊗ (0, ω).
            quaternion: (x.quaternion * Quaternion::from_parts(T::zero(), x.rates)) * c::<T>(0.5),
            // Eq. 2 with the disturbance of eqs. 22-24.
            rates: self.angular_acceleration(&x.rates, &moment, angular_acceleration),
            // Rotor lag: τ_a u̇ = clip(u_c, 0, 1) − u.
            rotors: (throttle_command - x.rotors) * self.inverse_tau,
        }
    }

    /// The loads held over a step from `state`: the exogenous force and moment, and the
    /// aerodynamic ones evaluated at the start of the step.
    fn loads(&self, state: &PlantState<T>, exogenous: &Exogenous<T>) -> Loads<T> {
        let (mut force, mut moment) = (exogenous.force, exogenous.moment);
        if self.with_aero {
            let aero = self.aero_loads(state, &exogenous.wind);
            force += aero.force;
            moment += aero.moment;
        }
        Loads {
            acceleration: force * self.inverse_mass,
            moment,
            angular_acceleration: exogenous.angular_acceleration,
            extra: self.with_aero || force != Vector3::zeros() || moment != Vector3::zeros(),
        }
    }

    fn derivative_with(
        &self,
        x: &Raw<T>,
        command: &SVector<T, NUM_ROTORS>,
        loads: &Loads<T>,
    ) -> Raw<T> {
        let (a, m, d) = (
            &loads.acceleration,
            &loads.moment,
            &loads.angular_acceleration,
        );
        if loads.extra {
            self.derivative::<true>(x, command, a, m, d)
        } else {
            self.derivative::<false>(x, command, a, m, d)
        }
    }

    /// The true angular acceleration ω̇ (rad/s²) in `state` with the exogenous inputs
    /// `exogenous` (eq. 2 with the rotors' moment for their states, the aerodynamic and
    /// other loads, and the disturbance of eqs. 22-24): what [`Plant::step`] returns from
    /// the same state, without stepping. Errors: `exogenous`'s fields not finite.
    pub fn rate_derivative(
        &self,
        state: &PlantState<T>,
        exogenous: &Exogenous<T>,
    ) -> Result<Vector3<T>, Error> {
        exogenous.validated()?;
        let loads = self.loads(state, exogenous);
        let hold = SVector::from(state.rotors);
        Ok(self.derivative_with(&Raw::of(state), &hold, &loads).rates)
    }

    /// Advance `state` by `dt` with one classical RK4 step, holding the throttle command,
    /// the exogenous inputs and the aerodynamic loads (evaluated at the start of the step)
    /// constant: a zero-order hold, first-order accurate in those loads, which change on
    /// time scales (seconds) far longer than a step; refine with shorter steps. The
    /// throttle command is clipped to [0, 1]; the quaternion is renormalised after the
    /// step. Returns the true angular acceleration ω̇ at the start of the step (RK4's
    /// first stage).
    pub fn step(
        &self,
        state: &mut PlantState<T>,
        throttle_command: &[T; NUM_ROTORS],
        exogenous: &Exogenous<T>,
        dt: T,
    ) -> Result<Vector3<T>, Error> {
        positive("dt", dt)?;
        for &u in throttle_command {
            finite("throttle_command", u)?;
        }
        exogenous.validated()?;
        let command = SVector::from(*throttle_command).map(clip_unit);
        let loads = self.loads(state, exogenous);
        let x = Raw::of(state);
        let half = c::<T>(0.5) * dt;
        let stage = |x: &Raw<T>| self.derivative_with(x, &command, &loads);
        let k1 = stage(&x);
        let k2 = stage(&x.plus(&k1, half));
        let k3 = stage(&x.plus(&k2, half));
        let k4 = stage(&x.plus(&k3, dt));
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
        Ok(k1.rates)
    }
}

/// The loads a step holds (see [`Plant::step`]); `extra`: any besides the rotors' and the
/// rate disturbance.
struct Loads<T: Real> {
    acceleration: Vector3<T>,
    moment: Vector3<T>,
    angular_acceleration: Vector3<T>,
    extra: bool,
}

/// The first part of `state` that is NaN or infinite, if any: `"position"`,
/// `"velocity"`, `"attitude"`, `"rates"` or `"rotors"`.
pub fn first_non_finite<T: Real>(state: &PlantState<T>) -> Option<&'static str> {
    // Fast path: a NaN or infinity anywhere makes the sum non-finite. The rotor states
    // follow finite, clipped commands through a stable lag and stay finite.
    let q = &state.attitude.coords;
    let (p, v, w) = (&state.position, &state.velocity, &state.rates);
    let sum = (p.x + p.y + p.z) + (v.x + v.y + v.z) + (q.x + q.y + q.z + q.w) + (w.x + w.y + w.z);
    if sum.is_finite() {
        return None;
    }
    let bad = |v: &[T]| v.iter().any(|x| !x.is_finite());
    if bad(state.position.as_slice()) {
        Some("position")
    } else if bad(state.velocity.as_slice()) {
        Some("velocity")
    } else if bad(state.attitude.coords.as_slice()) {
        Some("attitude")
    } else if bad(state.rates.as_slice()) {
        Some("rates")
    } else if bad(&state.rotors) {
        Some("rotors")
    } else {
        // Finite parts whose sum overflowed: the state is about to diverge.
        Some("velocity")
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

/// The exogenous inputs of one integration substep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exogenous<T: Real> {
    /// Wind velocity at the vehicle, NED (m/s); it acts through the plant's aerodynamics.
    pub wind: Vector3<T>,
    /// Angular acceleration added to the rate dynamics (rad/s²), the paper's d.
    pub angular_acceleration: Vector3<T>,
    /// Extra body-frame force at the centre of gravity (N).
    pub force: Vector3<T>,
    /// Extra body-frame moment about the centre of gravity (N·m).
    pub moment: Vector3<T>,
}

impl<T: Real> Exogenous<T> {
    /// Nothing from outside.
    pub fn none() -> Self {
        Exogenous {
            wind: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
        }
    }

    /// Only an angular acceleration d on the rate dynamics (rad/s²).
    pub fn angular_acceleration(d: Vector3<T>) -> Self {
        Exogenous {
            angular_acceleration: d,
            ..Self::none()
        }
    }

    /// Only a wind (NED, m/s).
    pub fn wind(wind: Vector3<T>) -> Self {
        Exogenous {
            wind,
            ..Self::none()
        }
    }

    /// Component-wise sum.
    pub fn plus(&self, other: &Self) -> Self {
        Exogenous {
            wind: self.wind + other.wind,
            angular_acceleration: self.angular_acceleration + other.angular_acceleration,
            force: self.force + other.force,
            moment: self.moment + other.moment,
        }
    }

    /// Every component finite (field `"disturbance"` otherwise).
    pub fn validated(self) -> Result<Self, Error> {
        let sum = self.wind.sum()
            + self.angular_acceleration.sum()
            + self.force.sum()
            + self.moment.sum();
        if sum.is_finite() {
            return Ok(self);
        }
        for v in [
            &self.wind,
            &self.angular_acceleration,
            &self.force,
            &self.moment,
        ] {
            for i in 0..3 {
                finite("disturbance", v[i])?;
            }
        }
        Err(Error::invalid("disturbance", Problem::OutOfRange))
    }
}
