#![doc = include_str!("../README.md")]
//!
//! # Design
//!
//! * Instances are independent: `fmi2Instantiate` returns a heap-allocated instance
//!   (Rust's allocator: modelDescription.xml declares
//!   `canNotUseMemoryManagementFunctions="true"`) that owns its configuration, its
//!   controller (the C ABI's 135 KB storage for GPR) and its variables; nothing is
//!   global, so one process can hold any number of instances of any number of FMUs.
//! * Bad input never crashes the master. Every pointer is checked for null and
//!   alignment, every call runs inside `catch_unwind` (a caught panic marks the instance
//!   failed and returns `fmi2Error`), every refusal is logged with the function, the
//!   variable or argument by name, and what to do. A refused call has no effect.
//! * A wrong communication step (other than the `dt` parameter, to [`STEP_TOLERANCE`]
//!   of it), a call out of phase, an unknown value reference, or a read of a Real as an
//!   Integer: `fmi2Error`. A bad input value (NaN or infinite measurement or command, a
//!   rotor health the allocator refuses, an attitude beyond 85 deg): `fmi2Discard`, the
//!   outputs the C ABI's safe output, `status` its code, `fmi2Terminated` true; the next
//!   step with valid inputs goes on, as a flight computer would.
//! * The logger is C-variadic: it is always called with the format `"%s"` and the
//!   message as its one argument.
//!
//! Timing: `fmi2DoStep(t, h)` runs one control step at time t with the inputs set
//! before it (the measurement at t) and the period `dt` (h must equal it); the outputs
//! it leaves are that step's commands, which the master reads at t + h.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![warn(missing_docs)]

pub mod controller;
pub mod fmi2;
pub mod instance;
pub mod log;
pub mod resource;
pub mod unsupported;
pub mod variables;

pub use fmi2::*;
pub use instance::{
    CATEGORIES, Fmi2CallbackFunctions, Fmi2CallbackLogger, Fmi2Status, STEP_TOLERANCE,
};
pub use resource::{
    ControllerConfig, FORMAT_VERSION, FmuConfig, GprConfig, MAGIC, ModelData, RESOURCE_FILE,
};
pub use unsupported::*;

/// Every function of the FMI 2.0 standard's `fmi2Functions.h` (the common, co-simulation
/// and model-exchange ones), all exported by this library.
pub const FMI2_FUNCTIONS: [&str; 44] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];
