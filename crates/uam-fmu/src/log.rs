//! The FMI 2.0 types the boundary passes (`fmi2Status`, `fmi2CallbackFunctions` with its
//! C-variadic logger) and the instance's [`Log`]: where its messages go.

use core::ffi::{c_char, c_int, c_void};
use std::ffi::CString;

/// `fmi2Status`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fmi2Status {
    /// `fmi2OK`.
    Ok = 0,
    /// `fmi2Warning`.
    Warning = 1,
    /// `fmi2Discard`.
    Discard = 2,
    /// `fmi2Error`.
    Error = 3,
    /// `fmi2Fatal`.
    Fatal = 4,
    /// `fmi2Pending`.
    Pending = 5,
}

/// `fmi2CallbackLogger`: C-variadic. The FMU always calls it with the format `"%s"` and
/// its message as the one argument, so a `%` in a message is never read as a conversion.
pub type Fmi2CallbackLogger = unsafe extern "C" fn(
    component_environment: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
    ...
);

/// `fmi2CallbackFunctions`. The FMU copies it at `fmi2Instantiate`; it allocates with
/// Rust's allocator, not `allocateMemory` (modelDescription.xml declares
/// `canNotUseMemoryManagementFunctions="true"`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct Fmi2CallbackFunctions {
    /// The logger (may be null: then nothing is logged).
    pub logger: Option<Fmi2CallbackLogger>,
    /// Not used.
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// Not used.
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// Not used (no asynchronous step).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    /// Passed back to the logger.
    pub component_environment: *mut c_void,
}

/// The log categories of modelDescription.xml.
pub const CATEGORIES: [&str; 3] = ["logStatusError", "logStatusDiscard", "logEvents"];

/// Where messages go.
#[derive(Debug)]
pub struct Log {
    name: CString,
    callbacks: Option<Fmi2CallbackFunctions>,
    /// Debug logging on (`loggingOn`, `fmi2SetDebugLogging`) and for which categories.
    pub(crate) debug: [bool; 3],
}

fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', "\\0")).unwrap_or_default()
}

impl Log {
    /// A logger for instance `name`.
    pub fn new(name: &str, callbacks: Option<Fmi2CallbackFunctions>, logging_on: bool) -> Self {
        Log {
            name: c_string(name),
            callbacks,
            debug: [logging_on; 3],
        }
    }

    /// Send `message` with `status`: errors and discards always, events when debug
    /// logging is on for `logEvents`.
    #[allow(unsafe_code)] // the master's C callback
    pub fn send(&self, status: Fmi2Status, message: &str) {
        let category = match status {
            Fmi2Status::Ok | Fmi2Status::Warning | Fmi2Status::Pending => 2,
            Fmi2Status::Discard => 1,
            Fmi2Status::Error | Fmi2Status::Fatal => 0,
        };
        if category == 2 && !self.debug[2] {
            return;
        }
        let Some(callbacks) = self.callbacks else {
            return;
        };
        let Some(logger) = callbacks.logger else {
            return;
        };
        let category = c_string(CATEGORIES[category]);
        let message = c_string(message);
        // SAFETY: the master's logger, called as fmi2CallbackLogger with the format "%s"
        // and one NUL-terminated string argument; every pointer lives across the call.
        unsafe {
            logger(
                callbacks.component_environment,
                self.name.as_ptr(),
                status as c_int,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }

    /// Log `message` as an error and return `fmi2Error`.
    pub fn error(&self, message: &str) -> Fmi2Status {
        self.send(Fmi2Status::Error, message);
        Fmi2Status::Error
    }
}
