//! Bindings of the Gaussian-process trainer and model (issue 3).

use pyo3::prelude::*;

/// Register this module's classes and functions.
pub(crate) fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
