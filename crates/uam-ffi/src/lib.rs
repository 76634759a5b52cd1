//! # uam-ffi
//!
//! The C ABI of uam-core: the two-loop autopilot with a GPR disturbance compensator
//! (`uam_core::estimator::GpEstimator`, one GP per axis), for C and C++ flight stacks.
//! The header `include/uamgpr.h` is generated from this file by cbindgen and checked for
//! drift by `tests/header.rs`.
//!
//! * No allocation: the caller provides the storage, a [`UamgprAutopilot`] of
//!   [`UAMGPR_AUTOPILOT_BYTES`] bytes (8-byte aligned; a `static` in C), which
//!   [`uamgpr_init`] fills from a [`UamgprConfig`] (the arrays `uamgpr export` writes).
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
//! [0, 1] per rotor (rotors 1..8 as in `uam_core::params::VehicleParams::rotor_geometry`).
#![allow(unsafe_code)] // the C boundary: raw pointers from the caller, checked before use
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]
#![warn(missing_docs)]

use core::ffi::c_char;
use core::mem::{align_of, size_of};
use nalgebra::{SVector, Vector3};
use uam_core::estimator::{DisturbanceEstimator, EstimatorInput, Feature, GpEstimator};
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, ModelParts, Normalisation};
use uam_core::{AllocationMethod, Autopilot, AutopilotGains, Error, Measurement, VehicleParams};

/// Version of this C ABI. The header defines it as `UAMGPR_ABI_VERSION`; the caller puts
/// it in [`UamgprConfig::abi_version`], and [`uamgpr_init`] refuses any other value with
/// [`UamgprStatus::UAMGPR_VERSION_MISMATCH`] (a header and a library from different
/// releases).
pub const UAMGPR_ABI_VERSION: u32 = 1;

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

const _: () = assert!(UAMGPR_AUTOPILOT_BYTES == 8 * UAMGPR_AUTOPILOT_WORDS);

/// A magic number marking initialised storage ("uamgprAP").
const MAGIC: u64 = 0x7561_6d67_7072_4150;

/// Result of every entry point.
#[repr(C)]
#[allow(non_camel_case_types, clippy::enum_variant_names)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UamgprStatus {
    /// Success.
    UAMGPR_OK = 0,
    /// A pointer argument is null.
    UAMGPR_NULL_POINTER = 1,
    /// The storage pointer is not 8-byte aligned.
    UAMGPR_MISALIGNED = 2,
    /// `config.abi_version` differs from the library's [`UAMGPR_ABI_VERSION`]: the
    /// header the caller compiled against and the library come from different versions.
    UAMGPR_VERSION_MISMATCH = 3,
    /// The storage was not initialised by a successful [`uamgpr_init`].
    UAMGPR_NOT_INITIALISED = 4,
    /// A model count or size is out of range (n, dim, feature count, kernel, feature
    /// code, allocation method).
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
}

/// One trained GP (one axis), as `uamgpr export` writes it. Every pointer points to
/// `double` arrays the caller keeps alive only during [`uamgpr_init`] (it copies them).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprGpModel {
    /// Number of training points n, 1 ≤ n ≤ [`UAMGPR_MAX_POINTS`].
    pub n: u32,
    /// Number of inputs, 1 ≤ dim ≤ [`UAMGPR_MAX_INPUTS`]; equal to the feature count.
    pub dim: u32,
    /// 0: isotropic (uses `length_scales[0]`), 1: ARD.
    pub kernel: u32,
    /// Normalised training inputs, n × dim, row-major.
    pub inputs: *const f64,
    /// Lower Cholesky factor of K + (σ_n² + jitter) I, n × n, row-major.
    pub cholesky_factor: *const f64,
    /// α (n values).
    pub alpha: *const f64,
    /// Length scales (dim values; normalised units).
    pub length_scales: *const f64,
    /// Input offsets (dim values).
    pub input_offset: *const f64,
    /// Input scales (dim values).
    pub input_scale: *const f64,
    /// σ_f² (normalised units).
    pub signal_variance: f64,
    /// σ_n² (normalised units).
    pub noise_variance: f64,
    /// Diagonal jitter added before factoring.
    pub jitter: f64,
    /// Output offset (rad/s²).
    pub output_offset: f64,
    /// Output scale (rad/s²).
    pub output_scale: f64,
}

/// The vehicle the controller believes in (uam_core::VehicleParams), SI units.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprVehicle {
    /// Mass (kg).
    pub mass: f64,
    /// (I_xx, I_yy, I_zz) (kg·m²).
    pub inertia: [f64; 3],
    /// Arm offsets (L_x, L_y) (m).
    pub arm: [f64; 2],
    /// Rotor time constant (s).
    pub actuator_time_constant: f64,
    /// Maximum thrust of one rotor (N).
    pub thrust_max: f64,
    /// Co-axial efficiency in (0, 1].
    pub coaxial_efficiency: f64,
    /// Counter-torque coefficient (m).
    pub torque_coefficient: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

/// The autopilot's time constants (s).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprGains {
    /// (τ_φ, τ_θ, τ_ψ) of the attitude loop.
    pub tau_outer: [f64; 3],
    /// (τ_p, τ_q, τ_r) of the rate loop.
    pub tau_inner: [f64; 3],
}

/// Everything [`uamgpr_init`] needs: the compensator (three axis models and their
/// features), the vehicle and gains the models were trained for, the allocation method.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprConfig {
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
    pub feature_actuator_time_constant: f64,
    /// The controller's vehicle model.
    pub vehicle: UamgprVehicle,
    /// The gains.
    pub gains: UamgprGains,
    /// The p, q and r axis models.
    pub models: [UamgprGpModel; 3],
}

/// What the vehicle measures, at the control rate.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprMeasurement {
    /// Euler angles (φ, θ, ψ), 3-2-1, NED to FRD (rad).
    pub euler: [f64; 3],
    /// Body rates (p, q, r), FRD (rad/s).
    pub rates: [f64; 3],
    /// Body velocity (u, v, w), FRD (m/s).
    pub velocity: [f64; 3],
}

/// What one step computes. Never NaN: on an error the throttles hold the safe value (the
/// last valid command, or the hover trim) and everything else is zero.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct UamgprOutput {
    /// Rotor throttles in [0, 1].
    pub throttle: [f64; UAMGPR_NUM_ROTORS],
    /// Disturbance estimate d̂ on the rate dynamics (rad/s²).
    pub estimate: [f64; 3],
    /// Its posterior variance ((rad/s²)²); zero without variance.
    pub estimate_variance: [f64; 3],
    /// Body-rate command of the attitude loop (rad/s).
    pub rate_command: [f64; 3],
    /// Moment command of the rate loop (N·m).
    pub moment_command: [f64; 3],
    /// Collective force command (N, negative is up).
    pub thrust_command: f64,
}

/// Caller-provided storage for one autopilot: [`UAMGPR_AUTOPILOT_BYTES`] bytes, 8-byte
/// aligned. Opaque: only the entry points read or write it.
#[repr(C)]
#[derive(Debug)]
pub struct UamgprAutopilot {
    /// Opaque.
    pub opaque: [u64; UAMGPR_AUTOPILOT_WORDS],
}

type Estimator = GpEstimator<f64, UAMGPR_MAX_POINTS, UAMGPR_MAX_INPUTS>;
type Model = GaussianProcess<f64, UAMGPR_MAX_POINTS, UAMGPR_MAX_INPUTS>;

/// What the storage holds: the magic number first (repr(C)), so that it can be read
/// before the rest is known to be valid.
#[repr(C)]
struct State {
    magic: u64,
    autopilot: Autopilot<f64>,
    estimator: Estimator,
    safe_throttle: [f64; UAMGPR_NUM_ROTORS],
}

const _: () = assert!(size_of::<State>() <= UAMGPR_AUTOPILOT_BYTES);
const _: () = assert!(align_of::<State>() <= align_of::<UamgprAutopilot>());

/// The library's ABI version ([`UAMGPR_ABI_VERSION`] of the header it was built with).
#[unsafe(no_mangle)]
pub extern "C" fn uamgpr_abi_version() -> u32 {
    UAMGPR_ABI_VERSION
}

/// The size in bytes the library needs for one autopilot (≤ [`UAMGPR_AUTOPILOT_BYTES`]).
#[unsafe(no_mangle)]
pub extern "C" fn uamgpr_state_bytes() -> usize {
    size_of::<State>()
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
        UamgprStatus::UAMGPR_MISALIGNED => c"the storage is not 8-byte aligned",
        UamgprStatus::UAMGPR_VERSION_MISMATCH => {
            c"ABI version mismatch: config.abi_version (the header's UAMGPR_ABI_VERSION) differs from the library's uamgpr_abi_version(); build against the uamgpr.h of this library"
        }
        UamgprStatus::UAMGPR_NOT_INITIALISED => {
            c"the storage was not initialised by a successful uamgpr_init"
        }
        UamgprStatus::UAMGPR_INVALID_CONFIG => {
            c"invalid configuration: a count, kernel, feature code or allocation method out of range"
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
    };
    s.as_ptr()
}

const STATUSES: [UamgprStatus; 14] = [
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
];

/// Run `f`, turning a panic into [`UamgprStatus::UAMGPR_INTERNAL_PANIC`].
fn guarded(f: impl FnOnce() -> UamgprStatus) -> UamgprStatus {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .unwrap_or(UamgprStatus::UAMGPR_INTERNAL_PANIC)
}

/// `len` values at `ptr`, or None when it is null or misaligned.
///
/// # Safety
/// A non-null `ptr` must point to at least `len` readable values.
unsafe fn values<'a>(ptr: *const f64, len: usize) -> Option<&'a [f64]> {
    if ptr.is_null() || !ptr.is_aligned() {
        return None;
    }
    // SAFETY: non-null and aligned; the caller guarantees `len` values.
    Some(unsafe { core::slice::from_raw_parts(ptr, len) })
}

fn model_status(_: Error) -> UamgprStatus {
    UamgprStatus::UAMGPR_INVALID_MODEL
}

/// Build one axis model from the caller's arrays (validated by `from_parts`).
///
/// # Safety
/// The pointers of `m` must point to the documented number of values.
unsafe fn load_model(m: &UamgprGpModel, dim: usize) -> Result<Model, UamgprStatus> {
    let n = m.n as usize;
    if n == 0 || n > UAMGPR_MAX_POINTS || m.dim as usize != dim {
        return Err(UamgprStatus::UAMGPR_INVALID_CONFIG);
    }
    let null = UamgprStatus::UAMGPR_NULL_POINTER;
    // SAFETY (all five): the caller guarantees the documented lengths.
    let inputs = unsafe { values(m.inputs, n * dim) }.ok_or(null)?;
    let l = unsafe { values(m.cholesky_factor, n * n) }.ok_or(null)?;
    let alpha = unsafe { values(m.alpha, n) }.ok_or(null)?;
    let ell = unsafe { values(m.length_scales, dim) }.ok_or(null)?;
    let offset = unsafe { values(m.input_offset, dim) }.ok_or(null)?;
    let scale = unsafe { values(m.input_scale, dim) }.ok_or(null)?;
    let mut rows = [[0.0; UAMGPR_MAX_INPUTS]; UAMGPR_MAX_POINTS];
    for (row, src) in rows.iter_mut().zip(inputs.chunks_exact(dim)) {
        for (r, &s) in row.iter_mut().zip(src) {
            *r = s;
        }
    }
    // Unused entries must still be valid: scales and length scales 1, offsets 0.
    let padded = |v: &[f64], pad: f64| {
        let mut out = SVector::<f64, UAMGPR_MAX_INPUTS>::repeat(pad);
        for (o, &x) in out.iter_mut().zip(v) {
            *o = x;
        }
        out
    };
    let kernel = match m.kernel {
        0 => Kernel::Isotropic {
            length_scale: ell.first().copied().ok_or(null)?,
        },
        1 => Kernel::Ard {
            length_scales: padded(ell, 1.0),
        },
        _ => return Err(UamgprStatus::UAMGPR_INVALID_CONFIG),
    };
    let parts = ModelParts {
        dim,
        inputs: rows.get(..n).ok_or(UamgprStatus::UAMGPR_INVALID_CONFIG)?,
        cholesky_factor: l,
        alpha,
        hyperparameters: Hyperparameters {
            kernel,
            signal_variance: m.signal_variance,
            noise_variance: m.noise_variance,
        },
        normalisation: Normalisation {
            input_offset: padded(offset, 0.0),
            input_scale: padded(scale, 1.0),
            output_offset: m.output_offset,
            output_scale: m.output_scale,
        },
        jitter: m.jitter,
    };
    GaussianProcess::from_parts(&parts).map_err(model_status)
}

fn vehicle(v: &UamgprVehicle) -> VehicleParams<f64> {
    VehicleParams {
        mass: v.mass,
        inertia: Vector3::from(v.inertia),
        arm: v.arm,
        actuator_time_constant: v.actuator_time_constant,
        thrust_max: v.thrust_max,
        coaxial_efficiency: v.coaxial_efficiency,
        torque_coefficient: v.torque_coefficient,
        gravity: v.gravity,
    }
}

/// The whole state from a configuration.
///
/// # Safety
/// The model pointers of `config` must point to the documented number of values.
unsafe fn build(config: &UamgprConfig) -> Result<State, UamgprStatus> {
    if config.abi_version != UAMGPR_ABI_VERSION {
        return Err(UamgprStatus::UAMGPR_VERSION_MISMATCH);
    }
    let invalid = UamgprStatus::UAMGPR_INVALID_CONFIG;
    let dim = config.num_features as usize;
    let codes = config.features.get(..dim).ok_or(invalid)?;
    if dim == 0 {
        return Err(invalid);
    }
    let mut features = [Feature::AxisCommand; UAMGPR_MAX_INPUTS];
    for (f, &code) in features.iter_mut().zip(codes) {
        *f = *Feature::ALL.get(code as usize).ok_or(invalid)?;
    }
    let method = match config.allocation {
        0 => AllocationMethod::PseudoInverse,
        1 => AllocationMethod::SaturationAware,
        _ => return Err(invalid),
    };
    let bad_vehicle = |_: Error| UamgprStatus::UAMGPR_INVALID_VEHICLE;
    let gains = AutopilotGains {
        tau_outer: Vector3::from(config.gains.tau_outer),
        tau_inner: Vector3::from(config.gains.tau_inner),
    };
    let autopilot = Autopilot::new(
        vehicle(&config.vehicle),
        gains,
        method,
        [false; UAMGPR_NUM_ROTORS],
    )
    .map_err(bad_vehicle)?;
    let [mp, mq, mr] = &config.models;
    // SAFETY: the caller guarantees the model arrays.
    let models = unsafe {
        [
            load_model(mp, dim)?,
            load_model(mq, dim)?,
            load_model(mr, dim)?,
        ]
    };
    let estimator = Estimator::new(
        models,
        features.get(..dim).ok_or(invalid)?,
        config.with_variance != 0,
    )
    .and_then(|e| e.with_actuator_lag(config.feature_actuator_time_constant))
    .map_err(|_| invalid)?;
    // Hover trim: level, at rest, no command, no estimate.
    let level = Measurement {
        euler: Vector3::zeros(),
        rates: Vector3::zeros(),
        velocity: Vector3::zeros(),
    };
    let hover = autopilot
        .step(&level, &Vector3::zeros(), &Vector3::zeros())
        .map_err(bad_vehicle)?;
    Ok(State {
        magic: MAGIC,
        autopilot,
        estimator,
        safe_throttle: hover.allocation.throttle,
    })
}

/// Initialise `storage` from `config`: checks the ABI version, copies and validates the
/// three models (the core's `from_parts`: a corrupted or mismatched model is refused),
/// builds the autopilot and computes the hover trim (the throttles of a level vehicle at
/// rest with no command and no estimate, the safe output before the first valid step).
/// Call once at start-up, not in the control loop (it checks L Lᵀ = K: O(n³) per axis).
/// On an error the storage is left uninitialised (a step then returns
/// [`UamgprStatus::UAMGPR_NOT_INITIALISED`]).
///
/// # Safety
/// `storage` must point to a writable [`UamgprAutopilot`] and `config` to a readable
/// [`UamgprConfig`] whose array pointers point to the documented number of values (or
/// either may be null: an error code).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_init(
    storage: *mut UamgprAutopilot,
    config: *const UamgprConfig,
) -> UamgprStatus {
    if storage.is_null() || config.is_null() {
        return UamgprStatus::UAMGPR_NULL_POINTER;
    }
    if !storage.is_aligned() || !config.is_aligned() {
        return UamgprStatus::UAMGPR_MISALIGNED;
    }
    let state = storage.cast::<State>();
    // SAFETY: storage is writable, aligned and large enough for a State (const asserts).
    unsafe { core::ptr::addr_of_mut!((*state).magic).write(0) };
    guarded(|| {
        // SAFETY: non-null and aligned; the caller guarantees a valid config.
        let config = unsafe { &*config };
        // SAFETY: the caller guarantees the model arrays.
        match unsafe { build(config) } {
            Ok(built) => {
                // SAFETY: as above; a State is written whole.
                unsafe { state.write(built) };
                UamgprStatus::UAMGPR_OK
            }
            Err(status) => status,
        }
    })
}

fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::from(v)
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn step_state(
    s: &mut State,
    m: &UamgprMeasurement,
    command: &[f64; 3],
    time: f64,
    dt: f64,
    out: &mut UamgprOutput,
) -> UamgprStatus {
    if !(all_finite(&m.euler) && all_finite(&m.rates) && all_finite(&m.velocity)) {
        return UamgprStatus::UAMGPR_INVALID_MEASUREMENT;
    }
    if !all_finite(command) {
        return UamgprStatus::UAMGPR_INVALID_COMMAND;
    }
    if !(time.is_finite() && dt.is_finite() && dt > 0.0) {
        return UamgprStatus::UAMGPR_INVALID_TIME;
    }
    let measurement = Measurement {
        euler: vec3(m.euler),
        rates: vec3(m.rates),
        velocity: vec3(m.velocity),
    };
    let command = vec3(*command);
    let input = EstimatorInput {
        time,
        measurement,
        command,
    };
    let failed = |e: Error| match e {
        Error::EulerSingularity { .. } => UamgprStatus::UAMGPR_EULER_SINGULARITY,
        _ => UamgprStatus::UAMGPR_STEP_FAILED,
    };
    let estimate = match s.estimator.estimate(&input) {
        Ok(e) => e,
        Err(e) => return failed(e),
    };
    let output = match s.autopilot.step(&measurement, &command, &estimate.mean) {
        Ok(o) => o,
        Err(e) => return failed(e),
    };
    if let Err(e) = s
        .estimator
        .update(&input, &estimate, &output.allocation.achieved.moment, dt)
    {
        return failed(e);
    }
    let throttle = output.allocation.throttle;
    let finite = all_finite(&throttle)
        && all_finite(estimate.mean.as_slice())
        && all_finite(estimate.variance.as_slice())
        && all_finite(output.rate_command.as_slice())
        && all_finite(output.moment_command.as_slice())
        && output.thrust_command.is_finite();
    if !finite {
        return UamgprStatus::UAMGPR_STEP_FAILED;
    }
    s.safe_throttle = throttle;
    *out = UamgprOutput {
        throttle,
        estimate: estimate.mean.into(),
        estimate_variance: estimate.variance.into(),
        rate_command: output.rate_command.into(),
        moment_command: output.moment_command.into(),
        thrust_command: output.thrust_command,
    };
    UamgprStatus::UAMGPR_OK
}

/// The safe output: throttles `throttle`, everything else zero.
fn safe_output(throttle: [f64; UAMGPR_NUM_ROTORS]) -> UamgprOutput {
    UamgprOutput {
        throttle,
        estimate: [0.0; 3],
        estimate_variance: [0.0; 3],
        rate_command: [0.0; 3],
        moment_command: [0.0; 3],
        thrust_command: 0.0,
    }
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
    if out.is_null() {
        return UamgprStatus::UAMGPR_NULL_POINTER;
    }
    if !out.is_aligned() {
        return UamgprStatus::UAMGPR_MISALIGNED;
    }
    // SAFETY: non-null, aligned, writable (caller).
    unsafe { out.write(safe_output([0.0; UAMGPR_NUM_ROTORS])) };
    if storage.is_null() || measurement.is_null() || command.is_null() {
        return UamgprStatus::UAMGPR_NULL_POINTER;
    }
    if !storage.is_aligned() || !measurement.is_aligned() || !command.is_aligned() {
        return UamgprStatus::UAMGPR_MISALIGNED;
    }
    let state = storage.cast::<State>();
    // SAFETY: the storage is at least a State's size and aligned; magic is its first
    // field, a plain u64.
    if unsafe { core::ptr::addr_of!((*state).magic).read() } != MAGIC {
        return UamgprStatus::UAMGPR_NOT_INITIALISED;
    }
    let status = guarded(|| {
        // SAFETY: the magic number says a State was written by uamgpr_init; the other
        // pointers are non-null and aligned, valid by the caller's contract.
        let (s, m, o) = unsafe { (&mut *state, &*measurement, &mut *out) };
        // SAFETY: three values (caller).
        let c = unsafe { command.cast::<[f64; 3]>().read() };
        let status = step_state(s, m, &c, time, dt, o);
        if status != UamgprStatus::UAMGPR_OK {
            *o = safe_output(s.safe_throttle);
        }
        status
    });
    if status == UamgprStatus::UAMGPR_INTERNAL_PANIC {
        // SAFETY: as above.
        unsafe { core::ptr::addr_of_mut!((*state).magic).write(0) };
    }
    status
}

/// 1 when `storage` holds an autopilot that [`uamgpr_init`] initialised (and no caught
/// panic has invalidated since), else 0.
///
/// # Safety
/// `storage` must point to a [`UamgprAutopilot`] (or be null: 0).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn uamgpr_is_initialised(storage: *const UamgprAutopilot) -> u32 {
    if storage.is_null() || !storage.is_aligned() {
        return 0;
    }
    let state = storage.cast::<State>();
    // SAFETY: as in uamgpr_step.
    u32::from(unsafe { core::ptr::addr_of!((*state).magic).read() } == MAGIC)
}
