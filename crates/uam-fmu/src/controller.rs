//! The controller an instance flies, built from its [`FmuConfig`]:
//!
//! * GPR through the C ABI itself: a heap [`UamgprAutopilot`] that `uamgpr_init`
//!   initialises from a [`uam_ffi::UamgprConfig`] pointing into the configuration's owned
//!   arrays (so the ABI version, the SHA-256 and the L Lᵀ = K checks run), stepped with
//!   `uamgpr_step`;
//! * Chen's observer and INDI, which the C ABI has no configuration for: the core's
//!   [`Autopilot`] (built by [`uam_ffi::autopilot`]) and estimator, stepped by the C
//!   ABI's own step contract, [`uam_ffi::checked_step`] (the same checks in the same
//!   order, the same status codes, the core's compensated step that `uamgpr_step` and
//!   Python's `Autopilot.step` run), and on an error the same safe output
//!   ([`uam_ffi::safe_output`]: the throttles of the last valid step, the hover trim
//!   before the first).
#![allow(unsafe_code)] // the C ABI's entry points, on storage this module owns

use core::ptr;
use nalgebra::Vector3;
use uam_core::estimation::{DisturbanceEstimator, DisturbanceObserver, IndiEstimator};
use uam_core::{Autopilot, NUM_ROTORS};
use uam_ffi::{
    UAMGPR_ABI_VERSION, UAMGPR_MAX_INPUTS, UamgprAutopilot, UamgprConfig, UamgprMeasurement,
    UamgprOutput, UamgprStatus, allocation_method, autopilot, checked_step, hover_trim,
    safe_output, uamgpr_init, uamgpr_set_rotor_health, uamgpr_status_message, uamgpr_step,
};

use crate::resource::{ControllerConfig, FmuConfig, GprConfig};

/// The C ABI's message for `status`.
pub fn status_message(status: UamgprStatus) -> String {
    // SAFETY: uamgpr_status_message returns a static NUL-terminated string.
    let m = unsafe { core::ffi::CStr::from_ptr(uamgpr_status_message(status as i32)) };
    m.to_string_lossy().into_owned()
}

/// A flying controller.
#[derive(Debug)]
pub enum Controller {
    /// GPR through the C ABI.
    Gpr(Box<UamgprAutopilot>),
    /// Observer or INDI through uam-core.
    Core(Box<CoreController>),
}

/// Observer or INDI: the core's autopilot and estimator, and the C ABI's safe throttles.
#[derive(Debug)]
pub struct CoreController {
    autopilot: Autopilot<f64>,
    estimator: CoreEstimator,
    /// The throttles of the last valid step (the safe output).
    safe_throttle: [f64; NUM_ROTORS],
    /// The hover trim of the current rotor health.
    hover_throttle: [f64; NUM_ROTORS],
}

#[derive(Debug)]
enum CoreEstimator {
    Observer(DisturbanceObserver<f64>),
    Indi(IndiEstimator<f64>),
}

/// Zero-filled heap storage for the C ABI (never on the stack: 135 KB).
fn zeroed_storage() -> Box<UamgprAutopilot> {
    let mut storage = Box::<UamgprAutopilot>::new_uninit();
    // SAFETY: all-zero bytes are a valid UamgprAutopilot (an array of u64).
    unsafe {
        storage.as_mut_ptr().write_bytes(0, 1);
        storage.assume_init()
    }
}

fn gpr(config: &FmuConfig, g: &GprConfig) -> Result<Box<UamgprAutopilot>, String> {
    let mut features = [0u32; UAMGPR_MAX_INPUTS];
    for (slot, &code) in features.iter_mut().zip(&g.features) {
        *slot = code;
    }
    let ffi = UamgprConfig {
        abi_version: UAMGPR_ABI_VERSION,
        num_features: g.features.len() as u32,
        features,
        with_variance: u32::from(g.with_variance),
        allocation: config.allocation,
        feature_actuator_time_constant: g.feature_actuator_time_constant,
        vehicle: config.vehicle,
        gains: config.gains,
        models: [
            g.models[0].as_ffi(),
            g.models[1].as_ffi(),
            g.models[2].as_ffi(),
        ],
        sha256: g.sha256,
    };
    let mut storage = zeroed_storage();
    // SAFETY: the storage is a writable, aligned UamgprAutopilot; every pointer of `ffi`
    // points into `g`'s arrays, of the lengths the C ABI reads (checked by the parser:
    // n × dim inputs, n × n factor, n α, dim of each per-input array).
    let status = unsafe { uamgpr_init(&mut *storage, &ffi) };
    if status != UamgprStatus::UAMGPR_OK {
        return Err(format!(
            "uamgpr_init refused the configuration: {} (status {})",
            status_message(status),
            status as i32
        ));
    }
    Ok(storage)
}

impl Controller {
    /// The controller of `config` for the control period `dt` (s), or why not (a message:
    /// the C ABI's status message, or the core's error naming the field).
    pub fn new(config: &FmuConfig, dt: f64) -> Result<Self, String> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(format!(
                "dt = {dt} s: the period must be finite and positive"
            ));
        }
        let observer = match &config.controller {
            ControllerConfig::Gpr(g) => return gpr(config, g).map(Controller::Gpr),
            ControllerConfig::Observer { gain } => Some(*gain),
            ControllerConfig::Indi { .. } => None,
        };
        let method = allocation_method(config.allocation).ok_or_else(|| {
            format!(
                "allocation code {}: must be 0 (pseudo-inverse) or 1 (saturation-aware)",
                config.allocation
            )
        })?;
        let autopilot = autopilot(&config.vehicle, &config.gains, method)
            .map_err(|e| format!("the vehicle or gains were refused: {e}"))?;
        let model = *autopilot.model();
        let estimator = match (observer, &config.controller) {
            (Some(gain), _) => {
                DisturbanceObserver::new(&model, Vector3::from(gain)).map(CoreEstimator::Observer)
            }
            (None, ControllerConfig::Indi { cutoff_hz }) => {
                IndiEstimator::new(&model, *cutoff_hz, dt).map(CoreEstimator::Indi)
            }
            (None, _) => return Err("no estimator".to_string()),
        }
        .map_err(|e| format!("the estimator was refused: {e}"))?;
        let hover = hover_trim(&autopilot)
            .map_err(|e| format!("the vehicle or gains were refused: {e}"))?;
        Ok(Controller::Core(Box::new(CoreController {
            autopilot,
            estimator,
            safe_throttle: hover,
            hover_throttle: hover,
        })))
    }

    /// One control step (the C ABI's `uamgpr_step` contract: on an error `out` holds the
    /// safe output and the state is unchanged).
    pub fn step(
        &mut self,
        m: &UamgprMeasurement,
        command: &[f64; 3],
        time: f64,
        dt: f64,
        out: &mut UamgprOutput,
    ) -> UamgprStatus {
        match self {
            // SAFETY: storage initialised by uamgpr_init (new); every pointer is to a
            // live value of the documented type.
            Controller::Gpr(storage) => unsafe {
                uamgpr_step(&mut **storage, m, command.as_ptr(), time, dt, out)
            },
            Controller::Core(c) => {
                let status = c.step(m, command, time, dt, out);
                if status != UamgprStatus::UAMGPR_OK {
                    *out = safe_output(c.safe_throttle);
                }
                status
            }
        }
    }

    /// Tell the allocator the rotors' health (`uamgpr_set_rotor_health`'s contract: on an
    /// error nothing changes).
    pub fn set_rotor_health(&mut self, health: &[f64; NUM_ROTORS]) -> UamgprStatus {
        match self {
            // SAFETY: initialised storage and 8 doubles.
            Controller::Gpr(storage) => unsafe {
                uamgpr_set_rotor_health(&mut **storage, health.as_ptr())
            },
            Controller::Core(c) => {
                let mut autopilot = c.autopilot;
                if autopilot.set_rotor_health(health).is_err() {
                    return UamgprStatus::UAMGPR_INVALID_HEALTH;
                }
                let Ok(hover) = hover_trim(&autopilot) else {
                    return UamgprStatus::UAMGPR_INVALID_HEALTH;
                };
                c.autopilot = autopilot;
                c.hover_throttle = hover;
                UamgprStatus::UAMGPR_OK
            }
        }
    }

    /// The output a failed step would give now (the throttles of the last valid step, the
    /// hover trim before the first; the rest zero).
    pub fn safe_output(&mut self) -> UamgprOutput {
        match self {
            Controller::Gpr(storage) => {
                let mut out = safe_output([0.0; NUM_ROTORS]);
                // SAFETY: initialised storage and a writable output. A null measurement
                // and command are refused (UAMGPR_NULL_POINTER) with the safe output
                // written and the state unchanged: the C ABI's documented contract.
                let _ = unsafe {
                    uamgpr_step(&mut **storage, ptr::null(), ptr::null(), 0.0, 0.0, &mut out)
                };
                out
            }
            Controller::Core(c) => safe_output(c.safe_throttle),
        }
    }
}

impl CoreController {
    /// `uamgpr_step`'s contract around the core's compensated step (the C ABI's own
    /// [`checked_step`]).
    fn step(
        &mut self,
        m: &UamgprMeasurement,
        command: &[f64; 3],
        time: f64,
        dt: f64,
        out: &mut UamgprOutput,
    ) -> UamgprStatus {
        let estimator: &mut dyn DisturbanceEstimator<f64> = match &mut self.estimator {
            CoreEstimator::Observer(o) => o,
            CoreEstimator::Indi(i) => i,
        };
        checked_step(
            &self.autopilot,
            estimator,
            &mut self.safe_throttle,
            m,
            command,
            time,
            dt,
            out,
        )
    }
}
