//! The C ABI from Rust: sizes, version and null checks (the golden vectors are flown by a C
//! program in tests/test_ffi_golden.py).
use uam_ffi::*;

#[test]
fn storage_is_large_enough_and_documented() {
    let bytes = uamgpr_state_bytes();
    println!("state bytes {bytes}");
    assert!(bytes <= UAMGPR_AUTOPILOT_BYTES);
    assert_eq!(
        core::mem::size_of::<UamgprAutopilot>(),
        UAMGPR_AUTOPILOT_BYTES
    );
    assert_eq!(uamgpr_abi_version(), UAMGPR_ABI_VERSION);
}

#[test]
fn f32_storage_is_large_enough_and_documented() {
    let bytes = uamgpr_state_bytes_f32();
    println!("f32 state bytes {bytes}");
    assert!(bytes <= UAMGPR_AUTOPILOT_F32_BYTES);
    // The f32 state is about half the f64 one (the models are nearly all of it).
    assert!(2 * bytes < uamgpr_state_bytes() + 4096);
    assert_eq!(
        core::mem::size_of::<UamgprAutopilotF32>(),
        UAMGPR_AUTOPILOT_F32_BYTES
    );
}

#[test]
fn every_status_has_its_own_message() {
    let messages: Vec<String> = (0..=15)
        .map(|s| {
            // SAFETY: a static NUL-terminated string.
            #[allow(unsafe_code)]
            let m = unsafe { std::ffi::CStr::from_ptr(uamgpr_status_message(s)) };
            m.to_string_lossy().into_owned()
        })
        .collect();
    let unique: std::collections::HashSet<&String> = messages.iter().collect();
    assert_eq!(unique.len(), messages.len());
    assert!(messages[14].contains("rotor health"));
    assert!(messages[15].contains("do not hash to config.sha256"));
    // SAFETY: as above.
    #[allow(unsafe_code)]
    let unknown = unsafe { std::ffi::CStr::from_ptr(uamgpr_status_message(16)) };
    assert_eq!(unknown.to_str(), Ok("unknown status"));
}
