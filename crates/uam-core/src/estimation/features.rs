//! The named inputs of the GP estimator (one list, the core's: `Feature::ALL`).

use crate::Real;
use crate::estimation::EstimatorInput;
use nalgebra::Vector3;

/// An input of a disturbance GP: which measured or commanded quantity. `#[repr(u8)]`
/// with `VelocityU = 0`, so that a zero byte is a valid value (see [`GpEstimator`](crate::estimation::GpEstimator) on
/// zeroed storage).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Feature {
    /// Body velocity u, v, w (m/s).
    VelocityU = 0,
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
    /// The body rate of the GP's own axis (p, q or r) (rad/s).
    AxisRate,
    /// Roll moment L acting now as the model sees it (N·m): the moments allocated up to
    /// the previous control step passed through the rotor lag (see
    /// [`GpEstimator::with_actuator_lag`](crate::estimation::GpEstimator::with_actuator_lag)); one step late, so the estimate does not
    /// depend on itself.
    MomentRoll,
    /// Pitch moment M acting now as the model sees it (N·m), as [`Feature::MomentRoll`].
    MomentPitch,
    /// Yaw moment N acting now as the model sees it (N·m), as [`Feature::MomentRoll`].
    MomentYaw,
    /// The moment of the GP's own axis acting now as the model sees it (N·m): with an
    /// inertia error the lumped disturbance d + M (1/I − 1/Î) depends on it.
    AxisMoment,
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
    pub const ALL: [Feature; 18] = [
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
        Feature::AxisRate,
        Feature::MomentRoll,
        Feature::MomentPitch,
        Feature::MomentYaw,
        Feature::AxisMoment,
    ];

    /// The short name used by the Python data sets: u, v, w, phi, theta, psi, p, q, r,
    /// phi_c, theta_c, psi_c, command, rate, moment_l, moment_m, moment_n, moment.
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
            Feature::AxisRate => "rate",
            Feature::MomentRoll => "moment_l",
            Feature::MomentPitch => "moment_m",
            Feature::MomentYaw => "moment_n",
            Feature::AxisMoment => "moment",
        }
    }

    /// The feature called `name` (see [`Feature::name`]).
    pub fn from_name(name: &str) -> Option<Feature> {
        Feature::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The value of this feature for `axis` (0, 1, 2 = p, q, r) given this step's input
    /// and the moment acting (the allocated moments through the rotor lag, up to the
    /// previous step).
    pub fn value<T: Real>(
        self,
        input: &EstimatorInput<T>,
        axis: usize,
        previous_moment: &Vector3<T>,
    ) -> T {
        let m = &input.measurement;
        let axis = axis.min(2);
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
            Feature::AxisCommand => input.command[axis],
            Feature::AxisRate => m.rates[axis],
            Feature::MomentRoll => previous_moment.x,
            Feature::MomentPitch => previous_moment.y,
            Feature::MomentYaw => previous_moment.z,
            Feature::AxisMoment => previous_moment[axis],
        }
    }
}
