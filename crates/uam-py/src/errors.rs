//! Core errors to the Python exceptions of `uamgpr.errors` (one mapping).

use crate::convert::*;

use pyo3::prelude::*;
use uam_core::sim::RunError;
use uam_core::{Error, NUM_ROTORS};

pyo3::import_exception!(uamgpr.errors, SingularityError);
pyo3::import_exception!(uamgpr.errors, DivergenceError);

/// Map a core error to the matching Python exception, `suffix` appended to the problem.
pub(crate) fn error_to_py(err: Error, suffix: &str) -> PyErr {
    match err {
        Error::Invalid { field, problem } => {
            invalid(field, &format!("{}{suffix}", problem.describe()))
        }
        Error::EulerSingularity { axis } => SingularityError::new_err((
            axis,
            format!(
                "angle beyond ±{} deg{suffix}: the Euler-angle autopilot is singular there",
                uam_core::control::EULER_LIMIT_DEG
            ),
        )),
        Error::AllocationRankDeficient => invalid(
            "rotor health",
            &format!(
                "leaves rotors that cannot control thrust, roll, pitch and yaw independently{suffix}"
            ),
        ),
        Error::Diverged { .. } => DivergenceError::new_err(format!("{err}{suffix}")),
    }
}

/// Map a core error to the matching Python exception.
pub(crate) fn to_py(err: Error) -> PyErr {
    error_to_py(err, "")
}

/// [`to_py`] for an estimator's step outside a simulation: the truth estimator's missing
/// true disturbance is the choice of estimator, which is what the caller gave.
pub(crate) fn estimator_err(err: Error) -> PyErr {
    match err {
        Error::Invalid {
            field: "true_disturbance",
            problem: uam_core::Problem::Missing,
        } => invalid(
            "estimator",
            "is Estimator.truth(), which needs the true disturbance that only a simulation knows \
             (uamgpr.simulate hands it over each step): give disturbance_estimate= or another estimator",
        ),
        other => to_py(other),
    }
}

/// [`to_py`] for building an allocator for `params` from the mask `failed` of failed
/// rotors: a rank deficiency is the failed rotors' when the vehicle allocates with every
/// rotor working, else the vehicle's own.
pub(crate) fn failed_rotors_err<'a>(
    params: &'a uam_core::VehicleParams<f64>,
    failed: &'a [bool; NUM_ROTORS],
) -> impl Fn(Error) -> PyErr + 'a {
    move |err| match err {
        Error::AllocationRankDeficient
            if failed.iter().any(|&f| f)
                && uam_core::Allocator::new(params, Default::default(), [false; NUM_ROTORS])
                    .is_ok() =>
        {
            invalid(
                "failed_rotors",
                "leave rotors that cannot control thrust, roll, pitch and yaw independently",
            )
        }
        Error::AllocationRankDeficient => invalid(
            "params",
            "give an effectiveness matrix (eq. 52: arm, thrust_max, coaxial_efficiency, torque_coefficient) \
             that cannot control thrust, roll, pitch and yaw independently even with every rotor working: \
             one axis's authority is below 1e-6 of another's",
        ),
        other => to_py(other),
    }
}

/// Map a flight's error to a Python exception that says when it happened.
pub(crate) fn run_to_py(err: RunError<f64>) -> PyErr {
    error_to_py(err.error, &format!(" (at t = {:.4} s)", err.time))
}
