//! Vehicle parameters: Table 1 of the paper plus the defaults of the project's paper notes.

use crate::error::{Error, Problem, finite, finite_product, invertible, positive};
use crate::{Real, c};
use nalgebra::{SMatrix, SVector, Vector3, Vector4};

/// Number of rotors of the octa-rotor (four arms, a co-axial pair on each).
pub const NUM_ROTORS: usize = 8;

/// Physical parameters of the octa-rotor. Plain data: every consumer
/// ([`crate::Plant`], [`crate::Autopilot`], [`crate::Allocator`]) calls
/// [`VehicleParams::validated`] when it is built, so invalid values are rejected as an
/// [`Error`] before they are used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleParams<T> {
    /// Mass m (kg). Table 1: 320.
    pub mass: T,
    /// Principal moments of inertia (I_xx, I_yy, I_zz) (kg·m²). Table 1: (40, 240, 220).
    pub inertia: Vector3<T>,
    /// Rotor arm offsets (L_x, L_y) (m); rotors sit at (±L_x, ±L_y). Table 1: (2, 1).
    pub arm: [T; 2],
    /// First-order rotor lag τ_a (s). Table 1: 0.01.
    pub actuator_time_constant: T,
    /// Maximum thrust of one rotor T_max (N). Assumption: 925 (hover near u = 0.5).
    pub thrust_max: T,
    /// Co-axial efficiency η in (0, 1]. Assumption: 0.85.
    pub coaxial_efficiency: T,
    /// Counter-torque coefficient C_q (m): yaw moment s_i C_q T_i (eq. 9). Assumption: 0.05.
    pub torque_coefficient: T,
    /// Gravity g (m/s²). 9.81.
    pub gravity: T,
}

impl<T: Real> VehicleParams<T> {
    /// The paper's vehicle (Table 1) with the project's documented assumptions.
    pub fn paper() -> Self {
        VehicleParams {
            mass: c(320.0),
            inertia: Vector3::new(c(40.0), c(240.0), c(220.0)),
            arm: [c(2.0), c(1.0)],
            actuator_time_constant: c(0.01),
            thrust_max: c(925.0),
            coaxial_efficiency: c(0.85),
            torque_coefficient: c(0.05),
            gravity: c(9.81),
        }
    }

    /// Check every field; returns the parameters unchanged when they are valid.
    pub fn validated(self) -> Result<Self, Error> {
        // The plant and the laws divide by the mass, the inertia and τ_a: their
        // reciprocals must be finite too.
        invertible("mass", self.mass)?;
        invertible("inertia[0]", self.inertia.x)?;
        invertible("inertia[1]", self.inertia.y)?;
        invertible("inertia[2]", self.inertia.z)?;
        positive("arm[0]", self.arm[0])?;
        positive("arm[1]", self.arm[1])?;
        invertible("actuator_time_constant", self.actuator_time_constant)?;
        positive("thrust_max", self.thrust_max)?;
        if positive("coaxial_efficiency", self.coaxial_efficiency)? > T::one() {
            return Err(Error::invalid("coaxial_efficiency", Problem::OutOfRange));
        }
        if finite("torque_coefficient", self.torque_coefficient)? < T::zero() {
            return Err(Error::invalid("torque_coefficient", Problem::Negative));
        }
        if finite("gravity", self.gravity)? < T::zero() {
            return Err(Error::invalid("gravity", Problem::Negative));
        }
        // The weight, the total thrust and Ψ's moment arms (eq. 52) must be numbers.
        finite_product(("mass", self.mass), ("gravity", self.gravity))?;
        let rotor = finite_product(
            ("thrust_max", self.thrust_max),
            ("coaxial_efficiency", self.coaxial_efficiency),
        )?;
        finite_product(("thrust_max", rotor), ("rotors", c(NUM_ROTORS as f64)))?;
        for (field, arm) in [
            ("arm[0]", self.arm[0]),
            ("arm[1]", self.arm[1]),
            ("torque_coefficient", self.torque_coefficient),
        ] {
            finite_product(("thrust_max", rotor), (field, arm))?;
        }
        Ok(self)
    }

    /// The same vehicle with every moment of inertia multiplied by `factor`
    /// (the paper's case 2 uses 1.3 and 0.7 for the plant).
    pub fn with_inertia_scaled(mut self, factor: T) -> Self {
        self.inertia *= factor;
        self
    }

    /// Thrust of one rotor at full throttle, η T_max (N), eq. 7.
    pub fn rotor_thrust_max(&self) -> T {
        self.coaxial_efficiency * self.thrust_max
    }

    /// Eq. 2 without disturbance: ω̇ = I⁻¹(−ω × Iω + M) for body rates `rates` and body
    /// moment `moment`, with this vehicle's inertia.
    pub fn angular_acceleration(&self, rates: &Vector3<T>, moment: &Vector3<T>) -> Vector3<T> {
        let h = rates.component_mul(&self.inertia);
        (moment - rates.cross(&h)).component_div(&self.inertia)
    }

    /// Position (x, y) in the body frame of rotor `i` (0-based), and its spin sign s_i.
    ///
    /// Rotors 1,2 at (+L_x,+L_y), 3,4 at (+,-), 5,6 at (-,-), 7,8 at (-,+) (1-based, as
    /// the notes); spin sign (-1)^(i+1) for the 1-based index, so each co-axial pair has
    /// one rotor of each sign.
    pub fn rotor_geometry(&self, i: usize) -> (T, T, T) {
        let (sx, sy) = match i / 2 {
            0 => (T::one(), T::one()),
            1 => (T::one(), -T::one()),
            2 => (-T::one(), -T::one()),
            _ => (-T::one(), T::one()),
        };
        let spin = if i % 2 == 0 { T::one() } else { -T::one() };
        (sx * self.arm[0], sy * self.arm[1], spin)
    }

    /// The effectiveness matrix Ψ of eq. 52: column i is the wrench [ΣF_z, L, M, N]
    /// that rotor i produces at full throttle (eqs. 6-9), zero for a `failed` rotor.
    ///
    /// With T_i = η T_max u_i (eq. 7) and F_i = [0, 0, −T_i]: x̄_i × F_i = [−y_i T_i,
    /// x_i T_i, 0] and R_i = [0, 0, s_i C_q T_i] (eq. 9).
    pub fn effectiveness(&self, failed: &[bool; NUM_ROTORS]) -> SMatrix<T, 4, NUM_ROTORS> {
        let k = self.rotor_thrust_max();
        let mut psi = SMatrix::<T, 4, NUM_ROTORS>::zeros();
        for (i, &dead) in failed.iter().enumerate() {
            if !dead {
                let (x, y, spin) = self.rotor_geometry(i);
                psi.set_column(
                    i,
                    &(Vector4::new(-T::one(), -y, x, spin * self.torque_coefficient) * k),
                );
            }
        }
        psi
    }
}

/// Effectiveness matrix Ψ: rows [ΣF_z, L, M, N], one column per rotor.
pub type Effectiveness<T> = SMatrix<T, 4, NUM_ROTORS>;
/// Throttle vector, one entry per rotor.
pub type Throttle<T> = SVector<T, NUM_ROTORS>;
