//! PyO3 bindings of `uam-core`, the private native module `uamgpr._core`.
//!
//! Thin by design: this crate converts Python/numpy values to core types and back, and
//! maps [`uam_core::Error`] to the Python exceptions of `uamgpr.errors`. The maths is in
//! `uam-core` (and the trainer in `uam-train`).
//!
//! A module per topic, as the core's: `errors` (the one error mapping), `convert`
//! (Python values to core types), `vehicle`, `control`, `estimator`, `gp` (the trainer,
//! its posterior and the feature list), `core_gp` (the core model and the data hash),
//! `conditions` and `events` (the flight conditions' frozen classes), `sim` (flights),
//! `reduce` (the metrics reducer's conversion). This file only registers.

mod conditions;
mod control;
mod convert;
mod core_gp;
mod errors;
mod estimator;
mod estimator_args;
mod events;
mod gp;
mod reduce;
mod sim;
mod stepper;
mod vehicle;

use pyo3::prelude::*;

pub(crate) use convert::{finite_matrix, finite_vector, invalid};
pub(crate) use errors::to_py;

/// The native module; users import the `uamgpr` facade instead.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<vehicle::PyVehicleParams>()?;
    m.add_class::<vehicle::PyAutopilotGains>()?;
    m.add_class::<control::PyAllocator>()?;
    m.add_class::<control::Allocation>()?;
    m.add_class::<control::PyAutopilot>()?;
    m.add_class::<control::AutopilotOutput>()?;
    m.add_class::<estimator::Estimator>()?;
    conditions::register(m)?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_class::<stepper::FlightStepper>()?;
    m.add_function(wrap_pyfunction!(sim::turbulence_series, m)?)?;
    m.add_function(wrap_pyfunction!(sim::turbulence_scales, m)?)?;
    m.add_function(wrap_pyfunction!(sim::gyro_errors, m)?)?;
    m.add_function(wrap_pyfunction!(reduce::reduce_flight, m)?)?;
    m.add("MAX_GUSTS", sim::MAX_GUSTS)?;
    m.add("MAX_DELAY_STEPS", uam_core::vehicle::MAX_DELAY_STEPS)?;
    m.add("DEFAULT_MAX_SAMPLES", sim::DEFAULT_MAX_SAMPLES)?;
    m.add("MAX_BATCH_ROWS", control::MAX_BATCH_ROWS)?;
    m.add("NUM_ROTORS", uam_core::NUM_ROTORS)?;
    m.add("EULER_LIMIT_DEG", uam_core::control::EULER_LIMIT_DEG)?;
    // The estimators' defaults, written once in the core (`Estimator`'s static methods
    // use them when an argument is not given).
    let online = uam_core::estimation::LearningConfig::<f64>::default();
    m.add("DEFAULT_OBSERVER_GAIN", uam_core::estimation::OBSERVER_GAIN)?;
    m.add(
        "DEFAULT_INDI_CUTOFF_HZ",
        uam_core::estimation::INDI_CUTOFF_HZ,
    )?;
    m.add(
        "DEFAULT_HYBRID_OBSERVER_GAIN",
        uam_core::estimation::HYBRID_OBSERVER_GAIN,
    )?;
    m.add("DEFAULT_ONLINE_WINDOW", online.window)?;
    m.add("DEFAULT_ONLINE_ERROR_THRESHOLD", online.error_threshold)?;
    m.add("DEFAULT_ONLINE_MIN_INTERVAL", online.min_interval)?;
    m.add("DEFAULT_ONLINE_MAX_RATE", online.max_rate)?;
    gp::register(m)?;
    Ok(())
}
