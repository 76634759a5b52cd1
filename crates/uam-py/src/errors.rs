//! Core errors to the Python exceptions of `uamgpr.errors` (one mapping).

use crate::convert::*;

use pyo3::prelude::*;
use uam_core::Error;
use uam_core::sim::RunError;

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

/// [`to_py`] for building an allocator from a list of failed rotors.
pub(crate) fn failed_rotors_err(err: Error) -> PyErr {
    match err {
        Error::AllocationRankDeficient => invalid(
            "failed_rotors",
            "leave rotors that cannot control thrust, roll, pitch and yaw independently",
        ),
        other => to_py(other),
    }
}

/// Map a flight's error to a Python exception that says when it happened.
pub(crate) fn run_to_py(err: RunError<f64>) -> PyErr {
    error_to_py(err.error, &format!(" (at t = {:.4} s)", err.time))
}
