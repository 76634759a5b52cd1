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
