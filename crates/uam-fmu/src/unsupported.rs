//! The functions of `fmi2Functions.h` the FMU exports but does not support: each returns
//! `fmi2Error` with a message through the logger saying what is not supported and why
//! (modelDescription.xml declares the capability flags false). FMU state, directional
//! derivatives, input interpolation, output derivatives, asynchronous steps, and Model
//! Exchange (the FMU is co-simulation only; the Model Exchange functions are exported so
//! that a tool that loads every symbol of the standard's header finds them).
#![allow(unsafe_code)] // the C boundary
#![allow(non_snake_case)] // the standard's names

use core::ffi::{c_char, c_int, c_void};

use crate::fmi2::{Fmi2Component, with_instance};
use crate::instance::Fmi2Status;

/// `fmi2FMUstate`.
pub type Fmi2FmuState = *mut c_void;

/// # Safety
/// `c` from `fmi2Instantiate` (or null: `fmi2Error`, nothing logged).
unsafe fn refuse(c: Fmi2Component, function: &str, why: &str) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, function, |i| {
            i.log.error(&format!("{function}: not supported: {why}"))
        })
    }
}

macro_rules! unsupported {
    ($($name:ident ($($arg:ident : $ty:ty),*) => $why:expr;)*) => {$(
        #[doc = "Not supported: `fmi2Error`, with the reason through the logger (module docs)."]
        #[doc = ""]
        #[doc = "# Safety"]
        #[doc = "`c` from `fmi2Instantiate`; no other argument is read."]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: Fmi2Component, $($arg: $ty),*) -> Fmi2Status {
            $(let _ = $arg;)*
            // SAFETY: the caller's contract.
            unsafe { refuse(c, stringify!($name), $why) }
        }
    )*};
}

const STATE: &str = "the FMU state cannot be saved or restored (canGetAndSetFMUstate=\"false\")";
const SERIAL: &str = "the FMU state cannot be serialized (canSerializeFMUstate=\"false\")";
const ME: &str = "this FMU is co-simulation only (no <ModelExchange> in modelDescription.xml)";

unsupported! {
    fmi2GetFMUstate(state: *mut Fmi2FmuState) => STATE;
    fmi2SetFMUstate(state: Fmi2FmuState) => STATE;
    fmi2FreeFMUstate(state: *mut Fmi2FmuState) => STATE;
    fmi2SerializedFMUstateSize(state: Fmi2FmuState, size: *mut usize) => SERIAL;
    fmi2SerializeFMUstate(state: Fmi2FmuState, bytes: *mut c_char, size: usize) => SERIAL;
    fmi2DeSerializeFMUstate(bytes: *const c_char, size: usize, state: *mut Fmi2FmuState) => SERIAL;
    fmi2GetDirectionalDerivative(
        unknowns: *const u32, n_unknowns: usize, knowns: *const u32, n_knowns: usize,
        dv_known: *const f64, dv_unknown: *mut f64
    ) => "no directional derivatives (providesDirectionalDerivative=\"false\")";
    fmi2SetRealInputDerivatives(vr: *const u32, nvr: usize, order: *const c_int, value: *const f64)
        => "inputs are held over a step, not interpolated (canInterpolateInputs=\"false\")";
    fmi2GetRealOutputDerivatives(vr: *const u32, nvr: usize, order: *const c_int, value: *mut f64)
        => "no output derivatives (maxOutputDerivativeOrder=\"0\")";
    fmi2CancelStep() => "fmi2DoStep never returns fmi2Pending: there is no step to cancel";
    fmi2GetStatus(kind: c_int, value: *mut c_int)
        => "fmi2DoStep never returns fmi2Pending: there is no asynchronous status";
    fmi2GetIntegerStatus(kind: c_int, value: *mut c_int)
        => "there is no Integer status kind in FMI 2.0";
    fmi2GetStringStatus(kind: c_int, value: *mut *const c_char)
        => "fmi2DoStep never returns fmi2Pending: there is no pending status";
    fmi2EnterEventMode() => ME;
    fmi2NewDiscreteStates(event_info: *mut c_void) => ME;
    fmi2EnterContinuousTimeMode() => ME;
    fmi2CompletedIntegratorStep(no_set_prior: c_int, enter_event_mode: *mut c_int, terminate: *mut c_int) => ME;
    fmi2SetTime(time: f64) => ME;
    fmi2SetContinuousStates(x: *const f64, nx: usize) => ME;
    fmi2GetDerivatives(derivatives: *mut f64, nx: usize) => ME;
    fmi2GetEventIndicators(indicators: *mut f64, ni: usize) => ME;
    fmi2GetContinuousStates(x: *mut f64, nx: usize) => ME;
    fmi2GetNominalsOfContinuousStates(x_nominal: *mut f64, nx: usize) => ME;
}
