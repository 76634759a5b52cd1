//! Aerodynamic loads from the air-relative velocity: per-rotor induced drag (H-force) and
//! blade-flapping moment proportional to the in-plane air-relative velocity at each rotor
//! (the rotor-drag model of Faessler et al., RA-L 2018, and of RotorPy's `k_d` /
//! `k_flap`), and parasitic body drag. The plant evaluates them at the start of each
//! integration step and holds them over it ([`crate::Plant::step`]).
//!
//! For rotor i at ρ_i (body FRD, from the centre of gravity, hub in the rotor plane):
//!
//! * air-relative velocity v_i = v_a + ω × ρ_i, with v_a = v_B − C_I^B w_I the body's
//!   velocity through the air (w_I the wind, NED) and v_⊥,i = (v_i,x, v_i,y, 0) its
//!   in-plane part;
//! * rotor-speed factor s_i = √(T_i / T_ref): both terms scale with the rotor speed
//!   Ω ∝ √T (RotorPy's k_d Ω and k_flap Ω), normalised at the reference thrust T_ref;
//! * H-force H_i = −k_d s_i v_⊥,i at the hub, moment ρ_i × H_i about the CG;
//! * flapping moment M_i = k_flap s_i (e_z × v_⊥,i): the disk tilts away from the
//!   relative wind, pitching the nose up when the air comes from ahead (v_a,x > 0) and
//!   rolling left when it comes from the right;
//! * body drag D = −½ ρ |v_a| (C_D A) ∘ v_a at the centre of pressure ρ_cp, moment ρ_cp × D.
//!
//! Neglected (documented assumptions): the change of thrust with inflow (RotorPy's k_z,
//! k_h) and rotor-rotor interference.
//!
//! Defaults ([`RotorAero::air_taxi`]) for the paper's 320 kg octa-rotor:
//!
//! * k_d = 6.3 N/(m/s) per rotor at T_ref = 392.4 N (hover, m g / 8): scaled from
//!   RotorPy's AscTec Hummingbird (k_d Ω_hover / T_hover = 0.0455 s/m, hover induced
//!   velocity v_h = 4.0 m/s) by momentum theory, which makes H/(T v) ∝ 1/v_h. A co-axial
//!   pair carries 785 N on one 0.9 m-radius disk, v_h = √(T/(2ρA)) = 11.2 m/s, so
//!   H/(T v) = 0.0455 · 4.0/11.2 = 0.0163 s/m: 6.3 N/(m/s) per rotor at hover and
//!   50 N/(m/s) for the vehicle;
//! * k_flap = 0.5 N·m/(m/s) per rotor: chosen so that 10 m/s of in-plane airspeed gives a
//!   flapping moment of 40 N·m for the vehicle (a tenth of the H-force moment);
//! * rotor plane 0.25 m above the CG (ρ_i,z = −0.25 m), so 10 m/s from ahead pitches the
//!   nose up with 126 + 40 = 166 N·m (0.69 rad/s² on I_yy = 240 kg·m², about the
//!   paper's 50 deg/s²) and 10 m/s from the side rolls with 166 N·m (4.2 rad/s² on
//!   I_xx = 40);
//! * C_D A = (1.5, 2.0, 5.0) m² (front, side, top), ρ = 1.225 kg/m³, centre of pressure
//!   at the geometric centre: 92 N of drag at 10 m/s from ahead.

use crate::error::{Error, each3, finite, non_negative, positive};
use crate::vehicle::NUM_ROTORS;
use crate::{Real, c};
use nalgebra::Vector3;

/// Coefficients of the aerodynamic model (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorAero<T: Real> {
    /// Rotor drag coefficient k_d per rotor at the reference thrust (N per m/s).
    pub rotor_drag: T,
    /// Flapping-moment coefficient k_flap per rotor at the reference thrust (N·m per m/s).
    pub flapping: T,
    /// Rotor thrust T_ref at which the coefficients hold (N).
    pub reference_thrust: T,
    /// Height of the rotor plane along body z above the geometric centre (m; positive is
    /// above, i.e. the hubs sit at z = −rotor_height in FRD).
    pub rotor_height: T,
    /// C_D A along body x, y, z (m²).
    pub drag_area: Vector3<T>,
    /// Centre of pressure of the body drag, from the geometric centre, body FRD (m).
    pub centre_of_pressure: Vector3<T>,
    /// Air density ρ (kg/m³).
    pub air_density: T,
}

/// Forces and moments of the aerodynamic model, body frame, about the CG.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroLoads<T: Real> {
    /// Force (N).
    pub force: Vector3<T>,
    /// Moment about the centre of gravity (N·m).
    pub moment: Vector3<T>,
}

impl<T: Real> RotorAero<T> {
    /// The defaults for the paper's air taxi (module docs).
    pub fn air_taxi() -> Self {
        RotorAero {
            rotor_drag: c(6.3),
            flapping: c(0.5),
            reference_thrust: c(320.0 * 9.81 / 8.0),
            rotor_height: c(0.25),
            drag_area: Vector3::new(c(1.5), c(2.0), c(5.0)),
            centre_of_pressure: Vector3::zeros(),
            air_density: c(1.225),
        }
    }

    /// No aerodynamic loads at all (the paper's vehicle).
    pub fn none() -> Self {
        RotorAero {
            rotor_drag: T::zero(),
            flapping: T::zero(),
            reference_thrust: T::one(),
            rotor_height: T::zero(),
            drag_area: Vector3::zeros(),
            centre_of_pressure: Vector3::zeros(),
            air_density: T::zero(),
        }
    }

    /// True when every load is zero whatever the airspeed.
    pub fn is_none(&self) -> bool {
        self.rotor_drag == T::zero()
            && self.flapping == T::zero()
            && (self.air_density == T::zero() || self.drag_area == Vector3::zeros())
    }

    /// Check every field, the one place they are checked (errors name the bare field:
    /// `"rotor_drag"`, `"drag_area[1]"`, ...): coefficients, areas and density finite
    /// and ≥ 0, the reference thrust > 0, lengths finite.
    pub fn validated(self) -> Result<Self, Error> {
        non_negative("rotor_drag", self.rotor_drag)?;
        non_negative("flapping", self.flapping)?;
        positive("reference_thrust", self.reference_thrust)?;
        finite("rotor_height", self.rotor_height)?;
        each3(
            crate::components!("drag_area"),
            &self.drag_area,
            non_negative,
        )?;
        each3(
            crate::components!("centre_of_pressure"),
            &self.centre_of_pressure,
            finite,
        )?;
        non_negative("air_density", self.air_density)?;
        Ok(self)
    }

    /// The loads for air-relative CG velocity `air_velocity` (body, m/s), body rates
    /// `rates`, rotor hubs at `hubs` (body, from the CG, m: x, y and z of each rotor),
    /// rotor thrusts `thrust` (N) and the centre of pressure at `pressure_centre` (body,
    /// from the CG).
    pub fn loads(
        &self,
        air_velocity: &Vector3<T>,
        rates: &Vector3<T>,
        hubs: &RotorHubs<T>,
        thrust: &[T; NUM_ROTORS],
        pressure_centre: &Vector3<T>,
    ) -> AeroLoads<T> {
        let inv_ref = T::one() / self.reference_thrust;
        let s: [T; NUM_ROTORS] =
            core::array::from_fn(|i| (thrust[i].max(T::zero()) * inv_ref).sqrt());
        let (a, w) = (air_velocity, rates);
        let (kd, kf) = (self.rotor_drag, self.flapping);
        let mut f = [T::zero(); 2];
        let mut m = [T::zero(); 3];
        for (((&x, &y), &z), &s) in hubs.x.iter().zip(&hubs.y).zip(&hubs.z).zip(&s) {
            // In-plane air velocity at the hub, scaled by the rotor-speed factor.
            let vx = (a.x + w.y * z - w.z * y) * s;
            let vy = (a.y + w.z * x - w.x * z) * s;
            let (hx, hy) = (-kd * vx, -kd * vy);
            f[0] += hx;
            f[1] += hy;
            // ρ × H with H = (hx, hy, 0), plus the flapping moment k_flap (e_z × v_⊥).
            m[0] += -z * hy - kf * vy;
            m[1] += z * hx + kf * vx;
            m[2] += x * hy - y * hx;
        }
        let speed = air_velocity.norm();
        let drag =
            air_velocity.component_mul(&self.drag_area) * (-c::<T>(0.5) * self.air_density * speed);
        AeroLoads {
            force: Vector3::new(f[0], f[1], T::zero()) + drag,
            moment: Vector3::new(m[0], m[1], m[2]) + pressure_centre.cross(&drag),
        }
    }
}

/// Rotor hub positions from the centre of gravity, body FRD (m), one array per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorHubs<T: Real> {
    /// x of each hub.
    pub x: [T; NUM_ROTORS],
    /// y of each hub.
    pub y: [T; NUM_ROTORS],
    /// z of each hub.
    pub z: [T; NUM_ROTORS],
}
