#![doc = include_str!("../README.md")]
//!
//! # Design
//!
//! * Two precisions, one implementation (generic Rust inside): `double` through
//!   [`uamgpr_init`] and [`uamgpr_step`], `float` (a single-precision FPU, e.g. a
//!   Cortex-M4F/M7 flight controller) through [`uamgpr_init_f32`] and [`uamgpr_step_f32`],
//!   which run the whole autopilot and compensator in f32. Each has its own structs
//!   (`UamgprConfig` / `UamgprConfigF32`, …) and storage type.
//! * No allocation and a small stack: the caller provides the storage, a
//!   [`UamgprAutopilot`] of [`UAMGPR_AUTOPILOT_BYTES`] bytes (or a [`UamgprAutopilotF32`]
//!   of [`UAMGPR_AUTOPILOT_F32_BYTES`]; 8-byte aligned; a `static` in C), which
//!   [`uamgpr_init`] fills from a [`UamgprConfig`] (the arrays `uamgpr export` writes) in
//!   place: the models are zero-filled in the storage and loaded there
//!   (`GpEstimator::load`, `GaussianProcess::load_parts`), so no model-sized value is on
//!   the stack (`tests/stack.rs` runs init and steps on a 32 KB thread).
//! * No panic crosses the boundary. Every entry point is panic-free by construction: it
//!   checks every pointer for null and alignment, every count against the capacity, and
//!   uses no indexing that can fail (`clippy::indexing_slicing` is denied in this crate),
//!   and uam-core itself returns every error as a value. A workspace profile cannot set
//!   `panic = "abort"` for one crate, so as a second line of defence each entry point
//!   also runs inside `std::panic::catch_unwind` and returns
//!   [`UamgprStatus::UAMGPR_INTERNAL_PANIC`] (the storage then counts as uninitialised)
//!   instead of unwinding into C.
//! * Bad input: a null pointer, an ABI version other than the library's, an invalid
//!   model (the core's `from_parts` recomputes K from the stored inputs and
//!   hyperparameters and refuses a factor with L Lᵀ ≠ K, so a corrupted or mismatched
//!   model is refused at start-up), a NaN or infinite measurement, command, time or
//!   period: an error code, and the outputs are still written, with the throttles at the
//!   last valid command (the hover trim before the first valid step) and every other
//!   output zero, never NaN.
//!
//! Frames and units as uam-core: NED inertial, FRD body, Euler angles 3-2-1 (rad), body
//! rates (rad/s), body velocity (m/s), time and period (s), moments (N·m), throttles in
//! [0, 1] per rotor (rotors 1..8 as in `uam_core::vehicle::VehicleParams::rotor_geometry`).
#![allow(unsafe_code)] // the C boundary: raw pointers from the caller, checked before use
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]
#![warn(missing_docs)]

use core::ffi::c_char;
use core::mem::size_of;

mod state;
use state::*;
/// The C ABI's step contract for Rust callers with their own estimator (the FMU).
pub use state::{allocation_method, autopilot, checked_step, hover_trim, safe_output, vehicle};

/// Version of this C ABI. The header defines it as `UAMGPR_ABI_VERSION`; the caller puts
/// it in [`UamgprConfigOf::abi_version`], and [`uamgpr_init`] refuses any other value with
/// [`UamgprStatus::UAMGPR_VERSION_MISMATCH`] (a header and a library from different
/// releases). 2: the f32 entry points, reset and rotor health.
pub const UAMGPR_ABI_VERSION: u32 = 3;

/// Most training points of one axis model.
pub const UAMGPR_MAX_POINTS: usize = 64;

/// Most inputs (features) of a model.
pub const UAMGPR_MAX_INPUTS: usize = 8;

/// Number of rotors.
pub const UAMGPR_NUM_ROTORS: usize = 8;

/// Size of [`UamgprAutopilot`] in 8-byte words.
pub const UAMGPR_AUTOPILOT_WORDS: usize = 16_896;

/// Size of [`UamgprAutopilot`] in bytes (8 × [`UAMGPR_AUTOPILOT_WORDS`]; the library
/// needs [`uamgpr_state_bytes`] of them).
pub const UAMGPR_AUTOPILOT_BYTES: usize = 135_168;

/// Size of [`UamgprAutopilotF32`] in 8-byte words.
pub const UAMGPR_AUTOPILOT_F32_WORDS: usize = 8_704;

/// Size of [`UamgprAutopilotF32`] in bytes (8 × [`UAMGPR_AUTOPILOT_F32_WORDS`]; the
/// library needs [`uamgpr_state_bytes_f32`] of them).
pub const UAMGPR_AUTOPILOT_F32_BYTES: usize = 69_632;

const _: () = assert!(UAMGPR_AUTOPILOT_BYTES == 8 * UAMGPR_AUTOPILOT_WORDS);
const _: () = assert!(UAMGPR_AUTOPILOT_F32_BYTES == 8 * UAMGPR_AUTOPILOT_F32_WORDS);

/// Result of every entry point.
#[repr(C)]
#[allow(non_camel_case_types, clippy::enum_variant_names)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UamgprStatus {
    /// Success.
    UAMGPR_OK = 0,
    /// A pointer argument is null.
    UAMGPR_NULL_POINTER = 1,
    /// A pointer argument is not aligned for its type (the storage: 8 bytes).
    UAMGPR_MISALIGNED = 2,
    /// `config.abi_version` differs from the library's [`UAMGPR_ABI_VERSION`]: the
    /// header the caller compiled against and the library come from different versions.
    UAMGPR_VERSION_MISMATCH = 3,
    /// The storage was not initialised by a successful init of the same precision
    /// ([`uamgpr_init`] for [`uamgpr_step`], [`uamgpr_init_f32`] for [`uamgpr_step_f32`]).
    UAMGPR_NOT_INITIALISED = 4,
    /// A model count or size is out of range (n, dim, feature count, kernel, feature
    /// code, allocation method, feature rotor lag).
    UAMGPR_INVALID_CONFIG = 5,
    /// A model was refused by the core's `from_parts` (corrupted or mismatched data:
    /// L Lᵀ ≠ K, a non-finite value, a non-positive hyperparameter).
    UAMGPR_INVALID_MODEL = 6,
    /// The vehicle parameters or gains were refused.
    UAMGPR_INVALID_VEHICLE = 7,
    /// A measurement is NaN or infinite.
    UAMGPR_INVALID_MEASUREMENT = 8,
    /// The command is NaN or infinite.
    UAMGPR_INVALID_COMMAND = 9,
    /// The time is not finite, or the period is not finite and positive.
    UAMGPR_INVALID_TIME = 10,
    /// |roll| or |pitch| beyond 85 deg: the Euler-angle autopilot is singular there.
    UAMGPR_EULER_SINGULARITY = 11,
    /// Any other error of the core during a step.
    UAMGPR_STEP_FAILED = 12,
    /// A panic was caught (a bug: please report it). The storage counts as uninitialised.
    UAMGPR_INTERNAL_PANIC = 13,
    /// A rotor health outside [0, 1] or not finite, or one that leaves rotors that
    /// cannot control thrust, roll, pitch and yaw independently; the health is unchanged.
    UAMGPR_INVALID_HEALTH = 14,
    /// The models and features do not hash to `config.sha256` (the SHA-256 `uamgpr
    /// export` wrote): a corrupted, edited or mismatched model, however small the change.
    UAMGPR_MODEL_HASH_MISMATCH = 15,
}

/// One trained GP (one axis), as `uamgpr export` writes it, in the ABI's scalar `T`
/// (`double`: [`UamgprGpModel`], `float`: [`UamgprGpModelF32`]). Every pointer points to
/// arrays of `T` that the caller keeps alive only during init (it copies them).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprGpModelOf<T> {
    /// Number of training points n, 1 ≤ n ≤ [`UAMGPR_MAX_POINTS`].
    pub n: u32,
    /// Number of inputs, 1 ≤ dim ≤ [`UAMGPR_MAX_INPUTS`]; equal to the feature count.
    pub dim: u32,
    /// 0: isotropic (uses `length_scales[0]`), 1: ARD.
    pub kernel: u32,
    /// Normalised training inputs, n × dim, row-major.
    pub inputs: *const T,
    /// Lower Cholesky factor of K + (σ_n² + jitter) I, n × n, row-major.
    pub cholesky_factor: *const T,
    /// α (n values).
    pub alpha: *const T,
    /// Length scales (dim values; normalised units).
    pub length_scales: *const T,
    /// Input offsets (dim values).
    pub input_offset: *const T,
    /// Input scales (dim values).
    pub input_scale: *const T,
    /// σ_f² (normalised units).
    pub signal_variance: T,
    /// σ_n² (normalised units).
    pub noise_variance: T,
    /// Diagonal jitter added before factoring.
    pub jitter: T,
    /// Output offset (rad/s²).
    pub output_offset: T,
    /// Output scale (rad/s²).
    pub output_scale: T,
}

/// One axis model in `double`.
pub type UamgprGpModel = UamgprGpModelOf<f64>;
/// One axis model in `float`.
pub type UamgprGpModelF32 = UamgprGpModelOf<f32>;

/// The vehicle the controller believes in (uam_core::VehicleParams), SI units.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprVehicleOf<T> {
    /// Mass (kg).
    pub mass: T,
    /// (I_xx, I_yy, I_zz) (kg·m²).
    pub inertia: [T; 3],
    /// Arm offsets (L_x, L_y) (m).
    pub arm: [T; 2],
    /// Rotor time constant (s).
    pub actuator_time_constant: T,
    /// Maximum thrust of one rotor (N).
    pub thrust_max: T,
    /// Co-axial efficiency in (0, 1].
    pub coaxial_efficiency: T,
    /// Counter-torque coefficient (m).
    pub torque_coefficient: T,
    /// Gravity (m/s²).
    pub gravity: T,
}

/// The vehicle in `double`.
pub type UamgprVehicle = UamgprVehicleOf<f64>;
/// The vehicle in `float`.
pub type UamgprVehicleF32 = UamgprVehicleOf<f32>;

/// The autopilot's time constants (s).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprGainsOf<T> {
    /// (τ_φ, τ_θ, τ_ψ) of the attitude loop.
    pub tau_outer: [T; 3],
    /// (τ_p, τ_q, τ_r) of the rate loop.
    pub tau_inner: [T; 3],
}

/// The gains in `double`.
pub type UamgprGains = UamgprGainsOf<f64>;
/// The gains in `float`.
pub type UamgprGainsF32 = UamgprGainsOf<f32>;

/// Everything init needs: the compensator (three axis models and their features), the
/// vehicle and gains the models were trained for, the allocation method.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprConfigOf<T> {
    /// Must be `UAMGPR_ABI_VERSION` of the header the caller compiled against.
    pub abi_version: u32,
    /// Number of features (model inputs), 1 ≤ num_features ≤ [`UAMGPR_MAX_INPUTS`].
    pub num_features: u32,
    /// Feature codes: the index in `uam_core::estimator::Feature::ALL` (0 u, 1 v, 2 w,
    /// 3 phi, 4 theta, 5 psi, 6 p, 7 q, 8 r, 9 phi_c, 10 theta_c, 11 psi_c, 12 command,
    /// 13 rate, 14 moment_l, 15 moment_m, 16 moment_n, 17 moment).
    pub features: [u32; UAMGPR_MAX_INPUTS],
    /// Nonzero: compute the posterior variance each step (O(n²) more per axis).
    pub with_variance: u32,
    /// 0: pseudo-inverse and clipping, 1: saturation-aware (the default of uam-core).
    pub allocation: u32,
    /// Rotor lag the moment features pass through (s, ≥ 0).
    pub feature_actuator_time_constant: T,
    /// The controller's vehicle model.
    pub vehicle: UamgprVehicleOf<T>,
    /// The gains.
    pub gains: UamgprGainsOf<T>,
    /// The p, q and r axis models.
    pub models: [UamgprGpModelOf<T>; 3],
    /// The SHA-256 of the models and features (`UAMGPR_MODEL_SHA256` of the exported
    /// header, as 32 bytes; the layout is `uam_core::integrity`'s), recomputed at init.
    pub sha256: [u8; 32],
}

/// The configuration of [`uamgpr_init`] (`double`).
pub type UamgprConfig = UamgprConfigOf<f64>;
/// The configuration of [`uamgpr_init_f32`] (`float`).
pub type UamgprConfigF32 = UamgprConfigOf<f32>;

/// What the vehicle measures, at the control rate.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprMeasurementOf<T> {
    /// Euler angles (φ, θ, ψ), 3-2-1, NED to FRD (rad).
    pub euler: [T; 3],
    /// Body rates (p, q, r), FRD (rad/s).
    pub rates: [T; 3],
    /// Body velocity (u, v, w), FRD (m/s).
    pub velocity: [T; 3],
}

/// A measurement in `double`.
pub type UamgprMeasurement = UamgprMeasurementOf<f64>;
/// A measurement in `float`.
pub type UamgprMeasurementF32 = UamgprMeasurementOf<f32>;

/// What one step computes. Never NaN: on an error the throttles hold the safe value (the
/// last valid command, or the hover trim) and everything else is zero.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprOutputOf<T> {
    /// Rotor throttles in [0, 1].
    pub throttle: [T; UAMGPR_NUM_ROTORS],
    /// Disturbance estimate d̂ on the rate dynamics (rad/s²).
    pub estimate: [T; 3],
    /// Its posterior variance ((rad/s²)²); zero without variance.
    pub estimate_variance: [T; 3],
    /// Body-rate command of the attitude loop (rad/s).
    pub rate_command: [T; 3],
    /// Moment command of the rate loop (N·m).
    pub moment_command: [T; 3],
    /// Collective force command (N, negative is up).
    pub thrust_command: T,
}

/// The outputs of [`uamgpr_step`] (`double`).
pub type UamgprOutput = UamgprOutputOf<f64>;
/// The outputs of [`uamgpr_step_f32`] (`float`).
pub type UamgprOutputF32 = UamgprOutputOf<f32>;

/// Caller-provided storage for one `double` autopilot: [`UAMGPR_AUTOPILOT_BYTES`] bytes,
/// 8-byte aligned. Opaque: only the entry points read or write it.
#[repr(C)]
#[derive(Debug)]
pub struct UamgprAutopilot {
    /// Opaque.
    pub opaque: [u64; UAMGPR_AUTOPILOT_WORDS],
}

/// Caller-provided storage for one `float` autopilot: [`UAMGPR_AUTOPILOT_F32_BYTES`]
/// bytes, 8-byte aligned. Opaque: only the `_f32` entry points read or write it.
#[repr(C)]
#[derive(Debug)]
pub struct UamgprAutopilotF32 {
    /// Opaque.
    pub opaque: [u64; UAMGPR_AUTOPILOT_F32_WORDS],
}

/// The library's ABI version ([`UAMGPR_ABI_VERSION`] of the header it was built with).
#[unsafe(no_mangle)]
pub extern "C" fn uamgpr_abi_version() -> u32 {
    UAMGPR_ABI_VERSION
}

/// The size in bytes the library needs for one `double` autopilot (≤
/// [`UAMGPR_AUTOPILOT_BYTES`]).
#[unsafe(no_mangle)]
pub extern "C" fn uamgpr_state_bytes() -> usize {
    size_of::<State<f64>>()
}

/// The size in bytes the library needs for one `float` autopilot (≤
/// [`UAMGPR_AUTOPILOT_F32_BYTES`]).
#[unsafe(no_mangle)]
pub extern "C" fn uamgpr_state_bytes_f32() -> usize {
    size_of::<State<f32>>()
}

/// A static, NUL-terminated description of the status code `status` (a
/// [`UamgprStatus`] value; any other value gets "unknown status").
#[unsafe(no_mangle)]
pub extern "C" fn uamgpr_status_message(status: i32) -> *const c_char {
    let known = STATUSES.into_iter().find(|s| *s as i32 == status);
    let Some(status) = known else {
        return c"unknown status".as_ptr();
    };
    let s: &'static core::ffi::CStr = match status {
        UamgprStatus::UAMGPR_OK => c"ok",
        UamgprStatus::UAMGPR_NULL_POINTER => c"a pointer argument is null",
        UamgprStatus::UAMGPR_MISALIGNED => {
            c"a pointer argument is misaligned (the storage must be 8-byte aligned)"
        }
        UamgprStatus::UAMGPR_VERSION_MISMATCH => {
            c"ABI version mismatch: config.abi_version (the header's UAMGPR_ABI_VERSION) differs from the library's uamgpr_abi_version(); build against the uamgpr.h of this library"
        }
        UamgprStatus::UAMGPR_NOT_INITIALISED => {
            c"the storage was not initialised by a successful init of the same precision (uamgpr_init for uamgpr_step, uamgpr_init_f32 for uamgpr_step_f32)"
        }
        UamgprStatus::UAMGPR_INVALID_CONFIG => {
            c"invalid configuration: a count, kernel, feature code, allocation method or feature rotor lag out of range"
        }
        UamgprStatus::UAMGPR_INVALID_MODEL => {
            c"invalid model: refused by from_parts (corrupted or mismatched data)"
        }
        UamgprStatus::UAMGPR_INVALID_VEHICLE => c"invalid vehicle parameters or gains",
        UamgprStatus::UAMGPR_INVALID_MEASUREMENT => c"a measurement is NaN or infinite",
        UamgprStatus::UAMGPR_INVALID_COMMAND => c"the command is NaN or infinite",
        UamgprStatus::UAMGPR_INVALID_TIME => {
            c"time not finite, or period not finite and positive"
        }
        UamgprStatus::UAMGPR_EULER_SINGULARITY => c"|roll| or |pitch| beyond 85 deg",
        UamgprStatus::UAMGPR_STEP_FAILED => c"the control step failed",
        UamgprStatus::UAMGPR_INTERNAL_PANIC => c"internal panic caught (a bug)",
        UamgprStatus::UAMGPR_INVALID_HEALTH => {
            c"invalid rotor health: outside [0, 1] or not finite, or the remaining rotors cannot control thrust, roll, pitch and yaw independently"
        }
        UamgprStatus::UAMGPR_MODEL_HASH_MISMATCH => {
            c"the models and features do not hash to config.sha256: corrupted, edited or mismatched data"
        }
    };
    s.as_ptr()
}

const STATUSES: [UamgprStatus; 16] = [
    UamgprStatus::UAMGPR_OK,
    UamgprStatus::UAMGPR_NULL_POINTER,
    UamgprStatus::UAMGPR_MISALIGNED,
    UamgprStatus::UAMGPR_VERSION_MISMATCH,
    UamgprStatus::UAMGPR_NOT_INITIALISED,
    UamgprStatus::UAMGPR_INVALID_CONFIG,
    UamgprStatus::UAMGPR_INVALID_MODEL,
    UamgprStatus::UAMGPR_INVALID_VEHICLE,
    UamgprStatus::UAMGPR_INVALID_MEASUREMENT,
    UamgprStatus::UAMGPR_INVALID_COMMAND,
    UamgprStatus::UAMGPR_INVALID_TIME,
    UamgprStatus::UAMGPR_EULER_SINGULARITY,
    UamgprStatus::UAMGPR_STEP_FAILED,
    UamgprStatus::UAMGPR_INTERNAL_PANIC,
    UamgprStatus::UAMGPR_INVALID_HEALTH,
    UamgprStatus::UAMGPR_MODEL_HASH_MISMATCH,
];

/// Run `f`, turning a panic into [`UamgprStatus::UAMGPR_INTERNAL_PANIC`].
fn guarded(f: impl FnOnce() -> UamgprStatus) -> UamgprStatus {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .unwrap_or(UamgprStatus::UAMGPR_INTERNAL_PANIC)
}

/// Initialise `storage` from `config`: checks the ABI version, builds the autopilot,
/// computes the hover trim (the throttles of a level vehicle at rest with no command and
/// no estimate, the safe output before the first valid step) and loads the three models
/// into the storage (the core's `from_parts` checks: a corrupted or mismatched model is
/// refused), recomputing their SHA-256 with the features' codes and refusing data that
/// do not hash to `config.sha256` ([`UamgprStatus::UAMGPR_MODEL_HASH_MISMATCH`]: the
/// changes `from_parts` cannot see, below √ε). Everything is built in place: the stack holds a few KB (the autopilot and
/// one model's input rows), never the state. Call once at start-up, not in the control
/// loop (it checks L Lᵀ = K: O(n³) per axis). On an error the storage is left
/// uninitialised (a step then returns [`UamgprStatus::UAMGPR_NOT_INITIALISED`]).
///
/// # Safety
/// `storage` must point to a writable [`UamgprAutopilot`] and `config` to a readable
/// [`UamgprConfig`] whose array pointers point to the documented number of values (or
/// either may be null: an error code). No other thread may use the storage meanwhile.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_init(
    storage: *mut UamgprAutopilot,
    config: *const UamgprConfig,
) -> UamgprStatus {
    // SAFETY: the caller's contract.
    unsafe { init(storage, config) }
}

/// [`uamgpr_init`] in single precision: the autopilot and the compensator run in `float`
/// (every value of `config` is a `float`, e.g. from `uamgpr export --dtype f32`).
///
/// # Safety
/// As [`uamgpr_init`], with a [`UamgprAutopilotF32`] and a [`UamgprConfigF32`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_init_f32(
    storage: *mut UamgprAutopilotF32,
    config: *const UamgprConfigF32,
) -> UamgprStatus {
    // SAFETY: the caller's contract.
    unsafe { init(storage, config) }
}

/// One control step at time `time` (s) with control period `dt` (s): estimate the
/// disturbance from this step's measurement and command, run both loops with it,
/// allocate, then advance the estimator with the moment the allocation achieved. Call it
/// once per control period, at the rate the models were trained for (the paper: 1 kHz),
/// after the attitude estimate and before the motor outputs.
///
/// On success `*out` holds the step's outputs. On any error `*out` holds the safe output
/// (throttles at the last valid command, the hover trim before the first; the rest
/// zero), the estimator state is unchanged, and the error code says why; if the storage
/// is not initialised the throttles are all zero.
///
/// # Safety
/// `storage` must point to a [`UamgprAutopilot`], `measurement` to a
/// [`UamgprMeasurement`], `command` to three `double` (φ_c, θ_c, ψ_c, rad), `out` to a
/// writable [`UamgprOutput`] (any may be null: an error code). No other thread may use
/// the same storage during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_step(
    storage: *mut UamgprAutopilot,
    measurement: *const UamgprMeasurement,
    command: *const f64,
    time: f64,
    dt: f64,
    out: *mut UamgprOutput,
) -> UamgprStatus {
    // SAFETY: the caller's contract.
    unsafe { step(storage, measurement, command, time, dt, out) }
}

/// [`uamgpr_step`] in single precision, on storage that [`uamgpr_init_f32`] initialised.
///
/// # Safety
/// As [`uamgpr_step`], with a [`UamgprAutopilotF32`], a [`UamgprMeasurementF32`], three
/// `float` and a [`UamgprOutputF32`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_step_f32(
    storage: *mut UamgprAutopilotF32,
    measurement: *const UamgprMeasurementF32,
    command: *const f32,
    time: f32,
    dt: f32,
    out: *mut UamgprOutputF32,
) -> UamgprStatus {
    // SAFETY: the caller's contract.
    unsafe { step(storage, measurement, command, time, dt, out) }
}

/// Back to the state after init, keeping the models and the rotor health: the
/// estimator's moment state zero, the safe throttles at the hover trim. For a new flight
/// without a new init (e.g. on disarm).
///
/// # Safety
/// `storage` must point to a [`UamgprAutopilot`] (or be null: an error code); no other
/// thread may use it during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_reset(storage: *mut UamgprAutopilot) -> UamgprStatus {
    // SAFETY: the caller's contract.
    unsafe { reset(storage) }
}

/// [`uamgpr_reset`] for a [`UamgprAutopilotF32`].
///
/// # Safety
/// As [`uamgpr_reset`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_reset_f32(storage: *mut UamgprAutopilotF32) -> UamgprStatus {
    // SAFETY: the caller's contract.
    unsafe { reset(storage) }
}

/// Tell the allocator the health of each rotor (8 values in [0, 1], rotors 1..8 in the
/// order of `uam_core::params::VehicleParams::rotor_geometry`; 0 = failed, 1 = healthy),
/// e.g. when the flight stack detects a motor failure. Allocation-free and O(1): it may be
/// called between two steps in the control loop. The hover trim (the safe throttles
/// before the first valid step after a reset) is recomputed for the new health. On an
/// error ([`UamgprStatus::UAMGPR_INVALID_HEALTH`]) the health and everything else are
/// unchanged.
///
/// # Safety
/// `storage` must point to a [`UamgprAutopilot`] and `health` to 8 `double` (either may
/// be null: an error code); no other thread may use the storage during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_set_rotor_health(
    storage: *mut UamgprAutopilot,
    health: *const f64,
) -> UamgprStatus {
    // SAFETY: the caller's contract.
    unsafe { set_rotor_health(storage, health) }
}

/// [`uamgpr_set_rotor_health`] for a [`UamgprAutopilotF32`] (8 `float`).
///
/// # Safety
/// As [`uamgpr_set_rotor_health`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_set_rotor_health_f32(
    storage: *mut UamgprAutopilotF32,
    health: *const f32,
) -> UamgprStatus {
    // SAFETY: the caller's contract.
    unsafe { set_rotor_health(storage, health) }
}

/// 1 when `storage` holds an autopilot that [`uamgpr_init`] initialised (and no caught
/// panic has invalidated since), else 0.
///
/// # Safety
/// `storage` must point to a [`UamgprAutopilot`] (or be null: 0).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_is_initialised(storage: *const UamgprAutopilot) -> u32 {
    // SAFETY: the caller's contract.
    u32::from(unsafe { initialised(storage.cast_mut()) }.is_ok())
}

/// [`uamgpr_is_initialised`] for a [`UamgprAutopilotF32`] and [`uamgpr_init_f32`].
///
/// # Safety
/// As [`uamgpr_is_initialised`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_is_initialised_f32(storage: *const UamgprAutopilotF32) -> u32 {
    // SAFETY: the caller's contract.
    u32::from(unsafe { initialised(storage.cast_mut()) }.is_ok())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;
    use uam_core::estimation::Feature;
    use uam_core::gp::KernelKind;

    /// `init_in_place` zero-fills the estimator in the storage and takes a reference to
    /// it: all-zero bytes must be a valid value of every type inside. `mem::zeroed` panics
    /// (the compiler's check) for a type it knows to be invalid at zero; the enums are
    /// checked one by one too, since the compiler does not look inside arrays.
    #[test]
    fn zero_bytes_are_a_valid_estimator() {
        // SAFETY: the point of the test; an invalid type panics instead.
        let (feature, kind) = unsafe {
            (
                core::mem::zeroed::<Feature>(),
                core::mem::zeroed::<KernelKind>(),
            )
        };
        assert_eq!(feature, Feature::VelocityU);
        assert_eq!(kind, KernelKind::Isotropic);
        let zeroed = std::thread::Builder::new()
            .stack_size(4 << 20)
            .spawn(|| {
                // SAFETY: as above.
                let e64: Estimator<f64> = unsafe { core::mem::zeroed() };
                // SAFETY: as above.
                let e32: Estimator<f32> = unsafe { core::mem::zeroed() };
                (e64.models()[0].len(), e32.models()[2].len())
            })
            .unwrap()
            .join();
        assert!(matches!(zeroed, Ok((0, 0))));
    }
}
