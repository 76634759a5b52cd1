//! What the caller's storage holds ([`State`]: the autopilot, the GP compensator, the
//! safe throttles) and the generic (f64 and f32) implementations of the C functions of
//! `lib.rs`: loading the models in place, initialisation, the step (the core's
//! compensated step), reset and rotor health. Nothing here is part of the header; the
//! step's contract ([`checked_step`]) and its helpers are public to Rust callers.

use core::mem::{align_of, size_of};
use nalgebra::Vector3;
use uam_core::compensator::{CompensatorDigest, HashedScalar, OutputCheck, compensated_step};
use uam_core::estimation::{DisturbanceEstimator, EstimatorInput, Feature, GpEstimator};
use uam_core::gp::{FlatParts, GaussianProcess, KernelKind};
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Error, Measurement, Problem, Real, VehicleParams,
};

use crate::*;

/// A scalar of the C ABI, with the magic number that marks its initialised storage (so a
/// `float` step on `double` storage, through a cast, is refused as uninitialised).
pub(crate) trait Scalar: Real + HashedScalar {
    const MAGIC: u64;
}

impl Scalar for f64 {
    const MAGIC: u64 = 0x7561_6d67_7072_4150; // "uamgprAP"
}

impl Scalar for f32 {
    const MAGIC: u64 = 0x7561_6d67_7072_4134; // "uamgprA4"
}

/// A storage type and the scalar of the state it holds.
pub(crate) trait Storage {
    type Scalar: Scalar;
}

impl Storage for UamgprAutopilot {
    type Scalar = f64;
}

impl Storage for UamgprAutopilotF32 {
    type Scalar = f32;
}

/// cbindgen:ignore
pub(crate) type Estimator<T> = GpEstimator<T, UAMGPR_MAX_POINTS, UAMGPR_MAX_INPUTS>;

/// cbindgen:ignore
pub(crate) type Model<T> = GaussianProcess<T, UAMGPR_MAX_POINTS, UAMGPR_MAX_INPUTS>;

/// What the storage holds: the magic number first (repr(C)), so that it can be read
/// before the rest is known to be valid.
#[repr(C)]
pub(crate) struct State<T: Scalar> {
    pub(crate) magic: u64,
    pub(crate) autopilot: Autopilot<T>,
    pub(crate) estimator: Estimator<T>,
    /// The throttles an error step outputs: the last valid command.
    pub(crate) safe_throttle: [T; UAMGPR_NUM_ROTORS],
    /// The hover trim of the current rotor health (the safe throttles before a first
    /// valid step).
    pub(crate) hover_throttle: [T; UAMGPR_NUM_ROTORS],
}

const _: () = assert!(size_of::<State<f64>>() <= UAMGPR_AUTOPILOT_BYTES);

const _: () = assert!(align_of::<State<f64>>() <= align_of::<UamgprAutopilot>());

const _: () = assert!(size_of::<State<f32>>() <= UAMGPR_AUTOPILOT_F32_BYTES);

const _: () = assert!(align_of::<State<f32>>() <= align_of::<UamgprAutopilotF32>());

/// `len` values at `ptr`, or None when it is null or misaligned.
///
/// # Safety
/// A non-null `ptr` must point to at least `len` readable values.
pub(crate) unsafe fn values<'a, T>(ptr: *const T, len: usize) -> Option<&'a [T]> {
    if ptr.is_null() || !ptr.is_aligned() {
        return None;
    }
    // SAFETY: non-null and aligned; the caller guarantees `len` values.
    Some(unsafe { core::slice::from_raw_parts(ptr, len) })
}

/// Load one axis model from the caller's arrays into `gp`, in place (validated by the
/// core's `load_parts`, which is `from_parts`).
///
/// # Safety
/// The pointers of `m` must point to the documented number of values.
pub(crate) unsafe fn load_model<T: Scalar>(
    m: &UamgprGpModelOf<T>,
    dim: usize,
    gp: &mut Model<T>,
    digest: &mut CompensatorDigest,
) -> Result<(), UamgprStatus> {
    let n = m.n as usize;
    if n == 0 || n > UAMGPR_MAX_POINTS || m.dim as usize != dim {
        return Err(UamgprStatus::UAMGPR_INVALID_CONFIG);
    }
    let null = UamgprStatus::UAMGPR_NULL_POINTER;
    // SAFETY (all six): the caller guarantees the documented lengths.
    let inputs = unsafe { values(m.inputs, n * dim) }.ok_or(null)?;
    let l = unsafe { values(m.cholesky_factor, n * n) }.ok_or(null)?;
    let alpha = unsafe { values(m.alpha, n) }.ok_or(null)?;
    let ell = unsafe { values(m.length_scales, dim) }.ok_or(null)?;
    let offset = unsafe { values(m.input_offset, dim) }.ok_or(null)?;
    let scale = unsafe { values(m.input_scale, dim) }.ok_or(null)?;
    let kernel = match m.kernel {
        0 => KernelKind::Isotropic,
        1 => KernelKind::Ard,
        _ => return Err(UamgprStatus::UAMGPR_INVALID_CONFIG),
    };
    if kernel == KernelKind::Isotropic && ell.is_empty() {
        return Err(null);
    }
    let flat = FlatParts {
        dim,
        inputs,
        cholesky_factor: l,
        alpha,
        kernel,
        length_scales: ell,
        signal_variance: m.signal_variance,
        noise_variance: m.noise_variance,
        input_offset: offset,
        input_scale: scale,
        output_offset: m.output_offset,
        output_scale: m.output_scale,
        jitter: m.jitter,
    };
    // The inputs widened to D columns: 64 × 8 scalars (4 KB in f64) on the stack; the
    // unused inputs padded as the core pads them.
    let mut rows = [[T::zero(); UAMGPR_MAX_INPUTS]; UAMGPR_MAX_POINTS];
    let parts = flat
        .padded(&mut rows)
        .map_err(|_| UamgprStatus::UAMGPR_INVALID_CONFIG)?;
    digest
        .model(&parts)
        .map_err(|_| UamgprStatus::UAMGPR_INVALID_CONFIG)?;
    gp.load_parts(&parts)
        .map_err(|_| UamgprStatus::UAMGPR_INVALID_MODEL)
}

/// The core's vehicle parameters of a C ABI vehicle (not yet validated: the core's
/// constructors validate them).
pub fn vehicle<T: Real>(v: &UamgprVehicleOf<T>) -> VehicleParams<T> {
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

/// The allocation method of a C ABI code: 0 pseudo-inverse, 1 saturation-aware.
pub fn allocation_method(code: u32) -> Option<AllocationMethod> {
    match code {
        0 => Some(AllocationMethod::PseudoInverse),
        1 => Some(AllocationMethod::SaturationAware),
        _ => None,
    }
}

/// The autopilot of a C ABI vehicle and gains with allocation `method`, all rotors
/// healthy, or the core's error naming the parameter it refused.
pub fn autopilot<T: Real>(
    model: &UamgprVehicleOf<T>,
    gains: &UamgprGainsOf<T>,
    method: AllocationMethod,
) -> Result<Autopilot<T>, Error> {
    let gains = AutopilotGains {
        tau_outer: Vector3::from(gains.tau_outer),
        tau_inner: Vector3::from(gains.tau_inner),
    };
    Autopilot::new(vehicle(model), gains, method, [false; UAMGPR_NUM_ROTORS])
}

/// The hover trim of `autopilot`: the throttles of a level vehicle at rest with no
/// command and no estimate (the safe output before a first valid step).
pub fn hover_trim<T: Real>(autopilot: &Autopilot<T>) -> Result<[T; UAMGPR_NUM_ROTORS], Error> {
    let level = Measurement {
        euler: Vector3::zeros(),
        rates: Vector3::zeros(),
        velocity: Vector3::zeros(),
    };
    let hover = autopilot.step(&level, &Vector3::zeros(), &Vector3::zeros())?;
    Ok(hover.allocation.throttle)
}

/// Build the whole state from `config` directly in `state` (no state-sized value on the
/// stack): the autopilot (a few KB) is built on the stack and moved in, the estimator is
/// zero-filled in the storage (all-zero bytes are a valid `GpEstimator`, see its docs and
/// this crate's tests) and its models are loaded there one axis at a time. The magic
/// number is left to the caller.
///
/// # Safety
/// `state` must point to writable storage of a `State<T>`'s size and alignment; the model
/// pointers of `config` must point to the documented number of values.
pub(crate) unsafe fn init_in_place<T: Scalar>(
    state: *mut State<T>,
    config: &UamgprConfigOf<T>,
) -> Result<(), UamgprStatus> {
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
    let method = allocation_method(config.allocation).ok_or(invalid)?;
    let autopilot = autopilot(&config.vehicle, &config.gains, method)
        .map_err(|_| UamgprStatus::UAMGPR_INVALID_VEHICLE)?;
    let hover = hover_trim(&autopilot).map_err(|_| UamgprStatus::UAMGPR_INVALID_VEHICLE)?;
    // SAFETY: `state` is writable and aligned (caller); each field is written whole
    // through a raw pointer, never read before.
    let estimator = unsafe {
        core::ptr::addr_of_mut!((*state).autopilot).write(autopilot);
        core::ptr::addr_of_mut!((*state).safe_throttle).write(hover);
        core::ptr::addr_of_mut!((*state).hover_throttle).write(hover);
        let estimator = core::ptr::addr_of_mut!((*state).estimator);
        // All-zero bytes are a valid GpEstimator (uam-core documents it; the tests below
        // check its enums), so after this the reference is to a valid value.
        estimator.write_bytes(0, 1);
        &mut *estimator
    };
    // Why a model failed to load (a null pointer or a count out of range are not the
    // core's errors): the closure records it, the core's error stands in for it.
    let mut failure = None;
    // The SHA-256 of the models, fed axis by axis as each is loaded, then the features.
    let mut digest = CompensatorDigest::new();
    let features = features.get(..dim).ok_or(invalid)?;
    let loaded = estimator.load(
        features,
        config.with_variance != 0,
        config.feature_actuator_time_constant,
        |axis, gp| {
            let m = config.models.get(axis).ok_or(invalid);
            // SAFETY: the caller guarantees the model arrays.
            let r = m.and_then(|m| unsafe { load_model(m, dim, gp, &mut digest) });
            r.map_err(|status| {
                failure = Some(status);
                Error::invalid("models", Problem::Inconsistent)
            })
        },
    );
    loaded.map_err(|_| failure.unwrap_or(invalid))?;
    if digest.finish(features) != config.sha256 {
        return Err(UamgprStatus::UAMGPR_MODEL_HASH_MISMATCH);
    }
    Ok(())
}

/// Initialise `storage` from `config` (both of scalar `S::Scalar`).
///
/// # Safety
/// As [`uamgpr_init`].
pub(crate) unsafe fn init<S: Storage>(
    storage: *mut S,
    config: *const UamgprConfigOf<S::Scalar>,
) -> UamgprStatus {
    if storage.is_null() || config.is_null() {
        return UamgprStatus::UAMGPR_NULL_POINTER;
    }
    if !storage.is_aligned() || !config.is_aligned() {
        return UamgprStatus::UAMGPR_MISALIGNED;
    }
    let state = storage.cast::<State<S::Scalar>>();
    // SAFETY: storage is writable, aligned and large enough for a State (const asserts).
    unsafe { core::ptr::addr_of_mut!((*state).magic).write(0) };
    guarded(|| {
        // SAFETY: non-null and aligned; the caller guarantees a valid config.
        let config = unsafe { &*config };
        // SAFETY: as above; the caller guarantees the model arrays.
        match unsafe { init_in_place(state, config) } {
            Ok(()) => {
                // SAFETY: as above.
                unsafe { core::ptr::addr_of_mut!((*state).magic).write(S::Scalar::MAGIC) };
                UamgprStatus::UAMGPR_OK
            }
            Err(status) => status,
        }
    })
}

pub(crate) fn vec3<T: Real>(v: [T; 3]) -> Vector3<T> {
    Vector3::from(v)
}

pub(crate) fn all_finite<T: Real>(v: &[T]) -> bool {
    v.iter().all(|x| x.is_finite())
}

pub(crate) fn step_state<T: Scalar>(
    s: &mut State<T>,
    m: &UamgprMeasurementOf<T>,
    command: &[T; 3],
    time: T,
    dt: T,
    out: &mut UamgprOutputOf<T>,
) -> UamgprStatus {
    checked_step(
        &s.autopilot,
        &mut s.estimator,
        &mut s.safe_throttle,
        m,
        command,
        time,
        dt,
        out,
    )
}

/// The step of [`uamgpr_step`] for any estimator of the core, for a Rust caller that
/// keeps its own state (the FMU of `crates/uam-fmu` flies the observer and INDI with
/// it): the checks of the measurement, command and time in this order, the core's
/// compensated step (a non-finite output refused before the estimator learns from it),
/// and on success `out` and `safe_throttle` hold the step's output and throttles. On an
/// error it returns the status and writes nothing: the caller writes the safe output
/// ([`safe_output`] of `safe_throttle`) as [`uamgpr_step`] does.
#[allow(clippy::too_many_arguments)]
pub fn checked_step<T: Real, E: DisturbanceEstimator<T> + ?Sized>(
    autopilot: &Autopilot<T>,
    estimator: &mut E,
    safe_throttle: &mut [T; UAMGPR_NUM_ROTORS],
    m: &UamgprMeasurementOf<T>,
    command: &[T; 3],
    time: T,
    dt: T,
    out: &mut UamgprOutputOf<T>,
) -> UamgprStatus {
    if !(all_finite(&m.euler) && all_finite(&m.rates) && all_finite(&m.velocity)) {
        return UamgprStatus::UAMGPR_INVALID_MEASUREMENT;
    }
    if !all_finite(command) {
        return UamgprStatus::UAMGPR_INVALID_COMMAND;
    }
    if !(time.is_finite() && dt.is_finite() && dt > T::zero()) {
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
    // Estimate → control → allocate → update, a non-finite output refused before the
    // estimator learns from it (the caller then holds the safe throttles).
    let step = match compensated_step(autopilot, estimator, &input, dt, OutputCheck::Finite) {
        Ok(step) => step,
        Err(e) => return failed(e),
    };
    let (output, estimate) = (step.output, step.estimate);
    let throttle = output.allocation.throttle;
    *safe_throttle = throttle;
    *out = UamgprOutputOf {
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
pub fn safe_output<T: Real>(throttle: [T; UAMGPR_NUM_ROTORS]) -> UamgprOutputOf<T> {
    UamgprOutputOf {
        throttle,
        estimate: [T::zero(); 3],
        estimate_variance: [T::zero(); 3],
        rate_command: [T::zero(); 3],
        moment_command: [T::zero(); 3],
        thrust_command: T::zero(),
    }
}

/// The state in `storage` if it is non-null, aligned and initialised for its precision.
///
/// # Safety
/// A non-null aligned `storage` must point to a storage object of type `S`.
pub(crate) unsafe fn initialised<S: Storage>(
    storage: *mut S,
) -> Result<*mut State<S::Scalar>, UamgprStatus> {
    if storage.is_null() {
        return Err(UamgprStatus::UAMGPR_NULL_POINTER);
    }
    if !storage.is_aligned() {
        return Err(UamgprStatus::UAMGPR_MISALIGNED);
    }
    let state = storage.cast::<State<S::Scalar>>();
    // SAFETY: the storage is at least a State's size and aligned; magic is its first
    // field, a plain u64.
    if unsafe { core::ptr::addr_of!((*state).magic).read() } != S::Scalar::MAGIC {
        return Err(UamgprStatus::UAMGPR_NOT_INITIALISED);
    }
    Ok(state)
}

/// Run `f` on an initialised state, guarded; a caught panic marks the storage
/// uninitialised.
///
/// # Safety
/// `state` comes from [`initialised`]; no other thread uses it.
pub(crate) unsafe fn with_state<T: Scalar>(
    state: *mut State<T>,
    f: impl FnOnce(&mut State<T>) -> UamgprStatus,
) -> UamgprStatus {
    let status = guarded(|| {
        // SAFETY: the magic number says init wrote a valid State (caller).
        f(unsafe { &mut *state })
    });
    if status == UamgprStatus::UAMGPR_INTERNAL_PANIC {
        // SAFETY: as above.
        unsafe { core::ptr::addr_of_mut!((*state).magic).write(0) };
    }
    status
}

/// One step on `storage` (see [`uamgpr_step`]).
///
/// # Safety
/// As [`uamgpr_step`].
pub(crate) unsafe fn step<S: Storage>(
    storage: *mut S,
    measurement: *const UamgprMeasurementOf<S::Scalar>,
    command: *const S::Scalar,
    time: S::Scalar,
    dt: S::Scalar,
    out: *mut UamgprOutputOf<S::Scalar>,
) -> UamgprStatus {
    if out.is_null() {
        return UamgprStatus::UAMGPR_NULL_POINTER;
    }
    if !out.is_aligned() {
        return UamgprStatus::UAMGPR_MISALIGNED;
    }
    let zero = [nalgebra::zero::<S::Scalar>(); UAMGPR_NUM_ROTORS];
    // SAFETY: non-null, aligned, writable (caller).
    unsafe { out.write(safe_output(zero)) };
    // Storage first: an initialised autopilot answers every other bad argument (a null
    // or misaligned measurement or command too) with its safe output, the throttles of
    // the last valid command; only storage that is not initialised outputs zeros.
    // SAFETY: the caller's contract.
    let state = match unsafe { initialised(storage) } {
        Ok(state) => state,
        Err(status) => return status,
    };
    // SAFETY: from `initialised`; the measurement and command are read only when non-null
    // and aligned, valid then by the caller's contract.
    unsafe {
        with_state(state, |s| {
            let o = &mut *out;
            let status = if measurement.is_null() || command.is_null() {
                UamgprStatus::UAMGPR_NULL_POINTER
            } else if !measurement.is_aligned() || !command.is_aligned() {
                UamgprStatus::UAMGPR_MISALIGNED
            } else {
                let c = command.cast::<[S::Scalar; 3]>().read();
                step_state(s, &*measurement, &c, time, dt, o)
            };
            if status != UamgprStatus::UAMGPR_OK {
                *o = safe_output(s.safe_throttle);
            }
            status
        })
    }
}

/// # Safety
/// As [`uamgpr_reset`].
pub(crate) unsafe fn reset<S: Storage>(storage: *mut S) -> UamgprStatus {
    // SAFETY: the caller's contract.
    let state = match unsafe { initialised(storage) } {
        Ok(state) => state,
        Err(status) => return status,
    };
    // SAFETY: from `initialised`.
    unsafe {
        with_state(state, |s| {
            s.estimator.reset();
            s.safe_throttle = s.hover_throttle;
            UamgprStatus::UAMGPR_OK
        })
    }
}

/// # Safety
/// As [`uamgpr_set_rotor_health`].
pub(crate) unsafe fn set_rotor_health<S: Storage>(
    storage: *mut S,
    health: *const S::Scalar,
) -> UamgprStatus {
    if health.is_null() {
        return UamgprStatus::UAMGPR_NULL_POINTER;
    }
    if !health.is_aligned() {
        return UamgprStatus::UAMGPR_MISALIGNED;
    }
    // SAFETY: the caller's contract.
    let state = match unsafe { initialised(storage) } {
        Ok(state) => state,
        Err(status) => return status,
    };
    // SAFETY: non-null, aligned, 8 values (caller).
    let health = unsafe { health.cast::<[S::Scalar; UAMGPR_NUM_ROTORS]>().read() };
    // SAFETY: from `initialised`.
    unsafe {
        with_state(state, |s| {
            let mut autopilot = s.autopilot;
            if autopilot.set_rotor_health(&health).is_err() {
                return UamgprStatus::UAMGPR_INVALID_HEALTH;
            }
            let Ok(hover) = hover_trim(&autopilot) else {
                return UamgprStatus::UAMGPR_INVALID_HEALTH;
            };
            s.autopilot = autopilot;
            s.hover_throttle = hover;
            UamgprStatus::UAMGPR_OK
        })
    }
}
