//! The FMI 2.0 functions the co-simulation interface uses (`fmi2Functions.h`), as
//! unmangled C symbols: the raw-pointer boundary. Every pointer is checked for null (and
//! alignment) before use, every body runs inside `catch_unwind` (no panic crosses into the
//! master: a caught one marks the instance failed and returns `fmi2Error`), and the work
//! is done by the safe [`Instance`]. The functions the FMU does not support are in
//! `unsupported.rs`.
#![allow(unsafe_code)] // the C boundary
#![allow(non_snake_case)] // the standard's names

use core::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::instance::{Fmi2CallbackFunctions, Fmi2Status, Instance, Log};

/// `fmi2Component`: an instance, opaque to the master.
pub type Fmi2Component = *mut c_void;

/// Marks a live instance (checked on every call, cleared on free: a best-effort guard
/// against a stale or foreign pointer).
const MAGIC: u64 = 0x7561_6d67_7072_464d; // "uamgprFM"

/// What `fmi2Instantiate` returns: the magic number first.
#[repr(C)]
struct Boxed {
    magic: u64,
    instance: Instance,
}

/// `text` of a C string argument, or `None` for null.
///
/// # Safety
/// A non-null `ptr` must point to a NUL-terminated string.
pub(crate) unsafe fn text(ptr: *const c_char) -> Option<String> {
    if ptr.is_null() {
        return None;
    }
    // SAFETY: non-null and NUL-terminated (caller).
    Some(
        unsafe { CStr::from_ptr(ptr) }
            .to_string_lossy()
            .into_owned(),
    )
}

/// The live instance behind `c`, if it is one.
///
/// # Safety
/// A non-null `c` must be a pointer `fmi2Instantiate` returned (or readable memory).
unsafe fn boxed<'a>(c: Fmi2Component) -> Option<&'a mut Boxed> {
    let b = c.cast::<Boxed>();
    if b.is_null() || !b.is_aligned() {
        return None;
    }
    // SAFETY: non-null, aligned; the caller's contract makes it a Boxed, whose first
    // field is a plain u64.
    if unsafe { core::ptr::addr_of!((*b).magic).read() } != MAGIC {
        return None;
    }
    // SAFETY: a live Boxed (magic), used by one thread at a time (FMI's rule).
    Some(unsafe { &mut *b })
}

/// Run `f` on the instance `c`, panics caught; `fmi2Error` for a null or unknown `c`.
///
/// # Safety
/// As [`boxed`].
pub(crate) unsafe fn with_instance(
    c: Fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Instance) -> Fmi2Status,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    let Some(b) = (unsafe { boxed(c) }) else {
        return Fmi2Status::Error;
    };
    let b: *mut Boxed = b;
    // SAFETY: `b` is live for the call; after a panic the instance's fields are still
    // valid values (a panic unwinds, it does not leave memory uninitialised).
    match catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut (*b).instance }))) {
        Ok(status) => status,
        Err(_) => {
            let again = catch_unwind(AssertUnwindSafe(|| {
                // SAFETY: as above.
                unsafe { &mut (*b).instance }.panicked(function)
            }));
            again.unwrap_or(Fmi2Status::Error)
        }
    }
}

/// `nvr` values at `ptr` (none for `nvr` = 0, whatever `ptr`), or None for a null or
/// misaligned `ptr` with `nvr` > 0.
///
/// # Safety
/// A non-null aligned `ptr` must point to `nvr` values (writable for `_mut`).
unsafe fn slice<'a, T>(ptr: *const T, nvr: usize) -> Option<&'a [T]> {
    if nvr == 0 {
        return Some(&[]);
    }
    if ptr.is_null() || !ptr.is_aligned() {
        return None;
    }
    // SAFETY: the caller's contract.
    Some(unsafe { core::slice::from_raw_parts(ptr, nvr) })
}

/// # Safety
/// As [`slice`], writable.
unsafe fn slice_mut<'a, T>(ptr: *mut T, nvr: usize) -> Option<&'a mut [T]> {
    if nvr == 0 {
        return Some(&mut []);
    }
    if ptr.is_null() || !ptr.is_aligned() {
        return None;
    }
    // SAFETY: the caller's contract.
    Some(unsafe { core::slice::from_raw_parts_mut(ptr, nvr) })
}

/// `"default"`: the standard's fmi2TypesPlatform.h (double, int, unsigned int, char).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `"2.0"`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// Debug logging (the `logEvents` category: initialisation, rotor health changes) on or
/// off, for the named categories (none: all). Errors and discards are always logged.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `categories` points to `n` NUL-terminated strings.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: c_int,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, "fmi2SetDebugLogging", |i| {
            let Some(list) = slice(categories, n) else {
                return i
                    .log
                    .error("fmi2SetDebugLogging: categories is null with n > 0");
            };
            let mut names = Vec::with_capacity(n);
            for &p in list {
                // SAFETY: NUL-terminated strings (caller).
                match text(p) {
                    Some(t) => names.push(t),
                    None => return i.log.error("fmi2SetDebugLogging: a category is null"),
                }
            }
            i.set_debug_logging(logging_on != 0, &names)
        })
    }
}

/// A new instance, configured from `resources/uamgpr_config.bin` in the directory that
/// `fmu_resource_location` names (a `file://` URI), or null with an error logged: a
/// kind other than co-simulation (1), a GUID other than the file's, a missing, corrupt or
/// hash-mismatched file, a configuration the C ABI or the core refuses. Instances are
/// independent (each on the heap, nothing shared).
///
/// # Safety
/// The strings are null or NUL-terminated; `functions` is null or points to an
/// `fmi2CallbackFunctions`, whose logger (if any) stays callable until
/// [`fmi2FreeInstance`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    fmu_resource_location: *const c_char,
    functions: *const Fmi2CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> Fmi2Component {
    let made = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: null or NUL-terminated (caller).
        let name = unsafe { text(instance_name) };
        // SAFETY: null or an fmi2CallbackFunctions (caller); copied.
        let callbacks =
            (!functions.is_null() && functions.is_aligned()).then(|| unsafe { functions.read() });
        let log = Log::new(name.as_deref().unwrap_or(""), callbacks, logging_on != 0);
        let fail = |log: &Log, why: &str| {
            log.error(&format!("fmi2Instantiate: {why}"));
            core::ptr::null_mut()
        };
        if name.as_deref().is_none_or(str::is_empty) {
            return fail(&log, "instanceName is null or empty");
        }
        if fmu_type != 1 {
            return fail(
                &log,
                &format!(
                    "fmuType {fmu_type}: this FMU is co-simulation only (fmi2CoSimulation = 1)"
                ),
            );
        }
        // SAFETY: as above.
        let (Some(guid), Some(location)) = (unsafe { text(fmu_guid) }, unsafe {
            text(fmu_resource_location)
        }) else {
            return fail(&log, "fmuGUID or fmuResourceLocation is null");
        };
        match Instance::new(log, &guid, &location) {
            Ok(instance) => {
                instance.log.send(Fmi2Status::Ok, "instantiated");
                Box::into_raw(Box::new(Boxed {
                    magic: MAGIC,
                    instance,
                }))
                .cast::<c_void>()
            }
            Err((log, why)) => fail(&log, &why),
        }
    }));
    made.unwrap_or(core::ptr::null_mut())
}

/// Free the instance (null: nothing).
///
/// # Safety
/// `c` from [`fmi2Instantiate`], not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    // SAFETY: the caller's contract.
    if let Some(b) = unsafe { boxed(c) } {
        b.magic = 0;
        let b: *mut Boxed = b;
        // SAFETY: made by Box::into_raw in fmi2Instantiate; freed once (magic cleared).
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(b) })));
    }
}

/// The start time (`tolerance` and `stop_time` are not used: the controller has one step).
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { with_instance(c, "fmi2SetupExperiment", |i| i.setup_experiment(start_time)) }
}

/// Enter initialization mode.
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(
            c,
            "fmi2EnterInitializationMode",
            Instance::enter_initialization,
        )
    }
}

/// Leave initialization mode: `dt` and the rotor health take effect, the outputs are the
/// safe output (hover trim) and `status` 0.
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(
            c,
            "fmi2ExitInitializationMode",
            Instance::exit_initialization,
        )
    }
}

/// End the simulation.
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { with_instance(c, "fmi2Terminate", Instance::terminate) }
}

/// Back to the state after [`fmi2Instantiate`].
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { with_instance(c, "fmi2Reset", Instance::reset) }
}

/// Read Reals: `dt`, the inputs, the outputs.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` and `value` point to `nvr` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, "fmi2GetReal", |i| {
            match (slice(vr, nvr), slice_mut(value, nvr)) {
                (Some(vrs), Some(values)) => i.get_real(vrs, values),
                _ => i.log.error("fmi2GetReal: vr or value is null with nvr > 0"),
            }
        })
    }
}

/// Read the Integer `status`.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` and `value` point to `nvr` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, "fmi2GetInteger", |i| {
            match (slice(vr, nvr), slice_mut(value, nvr)) {
                (Some(vrs), Some(values)) => i.get_integer(vrs, values),
                _ => i
                    .log
                    .error("fmi2GetInteger: vr or value is null with nvr > 0"),
            }
        })
    }
}

/// No Boolean variables: `nvr` = 0 succeeds, any reference is refused by name.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` points to `nvr` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    _value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { no_variables(c, "fmi2GetBoolean", "Boolean", vr, nvr) }
}

/// No String variables.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` points to `nvr` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { no_variables(c, "fmi2GetString", "String", vr, nvr) }
}

/// Set Reals: the inputs, and `dt` before [`fmi2ExitInitializationMode`].
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` and `value` point to `nvr` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, "fmi2SetReal", |i| {
            match (slice(vr, nvr), slice(value, nvr)) {
                (Some(vrs), Some(values)) => i.set_real(vrs, values),
                _ => i.log.error("fmi2SetReal: vr or value is null with nvr > 0"),
            }
        })
    }
}

/// No Integer inputs.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` points to `nvr` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    _value: *const c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, "fmi2SetInteger", |i| match slice(vr, nvr) {
            Some(vrs) => i.set_integer(vrs),
            None => i.log.error("fmi2SetInteger: vr is null with nvr > 0"),
        })
    }
}

/// No Boolean variables.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` points to `nvr` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    _value: *const c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { no_variables(c, "fmi2SetBoolean", "Boolean", vr, nvr) }
}

/// No String variables.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` points to `nvr` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { no_variables(c, "fmi2SetString", "String", vr, nvr) }
}

/// # Safety
/// `c` from [`fmi2Instantiate`]; `vr` points to `nvr` values.
unsafe fn no_variables(
    c: Fmi2Component,
    function: &'static str,
    kind: &'static str,
    vr: *const u32,
    nvr: usize,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, function, |i| match slice(vr, nvr) {
            Some(vrs) => i.no_variables_of(function, kind, vrs),
            None => i.log.error(&format!("{function}: vr is null with nvr > 0")),
        })
    }
}

/// One control step at `current_communication_point` with the inputs set; the step size
/// must be the period `dt`. `fmi2OK`, `fmi2Discard` for an input the C ABI refuses (the
/// outputs then hold its safe output), `fmi2Error` for a wrong step size or phase.
///
/// # Safety
/// `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, "fmi2DoStep", |i| {
            i.do_step(current_communication_point, communication_step_size)
        })
    }
}

/// `fmi2LastSuccessfulTime` (kind 2).
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `value` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut f64,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, "fmi2GetRealStatus", |i| match slice_mut(value, 1) {
            Some([v]) => i.real_status(kind, v),
            _ => i.log.error("fmi2GetRealStatus: value is null"),
        })
    }
}

/// `fmi2Terminated` (kind 3): true after a discarded step.
///
/// # Safety
/// `c` from [`fmi2Instantiate`]; `value` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        with_instance(c, "fmi2GetBooleanStatus", |i| match slice_mut(value, 1) {
            Some([v]) => i.boolean_status(kind, v),
            _ => i.log.error("fmi2GetBooleanStatus: value is null"),
        })
    }
}
