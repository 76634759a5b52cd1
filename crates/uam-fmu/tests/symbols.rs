//! The shared library (the FMU's binaries/linux64 file) loads on its own and exports
//! every function of the FMI 2.0 standard's `fmi2Functions.h` under its own name: loaded
//! with `dlopen`, each found with `dlsym`.
#![cfg(target_os = "linux")]
#![allow(unsafe_code)] // dlopen and dlsym
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::PathBuf;

unsafe extern "C" {
    fn dlopen(filename: *const c_char, flags: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    fn dlerror() -> *const c_char;
}

const RTLD_NOW: c_int = 2;
const RTLD_LOCAL: c_int = 0;

/// The cdylib cargo built beside this test (target/<profile>/, or its deps/).
fn library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    [
        deps.join("libuam_fmu.so"),
        deps.parent().unwrap().join("libuam_fmu.so"),
    ]
    .into_iter()
    .find(|p| p.is_file())
    .expect("libuam_fmu.so next to the test binary (cargo builds the cdylib with the tests)")
}

#[test]
fn every_fmi2_function_is_exported() {
    let path = CString::new(library().display().to_string()).unwrap();
    // SAFETY: a NUL-terminated path; the library's initialisers are Rust's (none).
    let handle = unsafe { dlopen(path.as_ptr(), RTLD_NOW | RTLD_LOCAL) };
    if handle.is_null() {
        // SAFETY: dlerror's message is a NUL-terminated string.
        panic!("dlopen failed: {:?}", unsafe { CStr::from_ptr(dlerror()) });
    }
    let missing: Vec<&str> = uam_fmu::FMI2_FUNCTIONS
        .iter()
        .copied()
        .filter(|name| {
            let symbol = CString::new(*name).unwrap();
            // SAFETY: a live handle and a NUL-terminated name.
            unsafe { dlsym(handle, symbol.as_ptr()) }.is_null()
        })
        .collect();
    assert!(missing.is_empty(), "not exported: {missing:?}");
    assert_eq!(uam_fmu::FMI2_FUNCTIONS.len(), 44);
    // The version and platform strings, through the loaded library.
    let version = CString::new("fmi2GetVersion").unwrap();
    // SAFETY: dlsym of a function `extern "C" fn() -> *const c_char`.
    let f = unsafe { dlsym(handle, version.as_ptr()) };
    let f: extern "C" fn() -> *const c_char = unsafe { std::mem::transmute(f) };
    // SAFETY: a static string.
    assert_eq!(unsafe { CStr::from_ptr(f()) }.to_str(), Ok("2.0"));
}
