//! One FMU instance: its configuration, its controller, the values of its variables, its
//! phase in the FMI 2.0 co-simulation state machine, and its [`Log`]. Safe Rust; the
//! raw-pointer boundary is `fmi2.rs`.
//!
//! Rules every function here keeps:
//!
//! * a refused call has no effect: every argument is checked before anything is written
//!   (a `fmi2SetReal` with one unknown reference sets none of the others);
//! * every refusal says why through the logger callback, naming the function, the
//!   variable (by name and value reference) or the argument;
//! * a bad input value (NaN, a refused rotor health, an attitude beyond 85 deg) is the C
//!   ABI's error: `fmi2DoStep` returns `fmi2Discard`, the outputs hold the C ABI's safe
//!   output and `status` its code, and the instance stays usable.

use core::ffi::c_int;
use uam_ffi::{UAMGPR_NUM_ROTORS, UamgprMeasurement, UamgprOutput, UamgprStatus};

use crate::controller::{Controller, status_message};
pub use crate::log::{CATEGORIES, Fmi2CallbackFunctions, Fmi2CallbackLogger, Fmi2Status, Log};
use crate::resource::{self, FmuConfig, RESOURCE_FILE};
use crate::variables::{
    self, Causality, NUM_INPUTS, REAL_RANGE, VR_DT, VR_FIRST_INPUT, VR_HEALTH, VR_STATUS,
};

/// Where an instance is in the co-simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping (after `fmi2ExitInitializationMode`).
    Stepping,
    /// After `fmi2Terminate`.
    Terminated,
    /// After a caught internal panic: only `fmi2Reset`, `fmi2FreeInstance` and the getters.
    Failed,
}

impl Phase {
    fn describe(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated (before fmi2EnterInitializationMode)",
            Phase::Initialization => "in initialization mode",
            Phase::Stepping => "in step mode",
            Phase::Terminated => "terminated",
            Phase::Failed => "failed after an internal error (fmi2Reset or fmi2FreeInstance)",
        }
    }
}

/// A communication step may differ from the period by this fraction of it (a master's
/// `t(k+1) − t(k)` in floating point); anything else is refused.
pub const STEP_TOLERANCE: f64 = 1e-6;

const HEALTHY: [f64; UAMGPR_NUM_ROTORS] = [1.0; UAMGPR_NUM_ROTORS];

fn start_inputs() -> [f64; NUM_INPUTS] {
    let mut inputs = [0.0; NUM_INPUTS];
    for h in inputs
        .iter_mut()
        .skip((VR_HEALTH - VR_FIRST_INPUT) as usize)
    {
        *h = 1.0;
    }
    inputs
}

fn vr_name(vr: u32) -> String {
    match variables::name(vr) {
        Some(n) => format!("{n} (value reference {vr})"),
        None => format!("value reference {vr}"),
    }
}

/// One FMU instance.
#[derive(Debug)]
pub struct Instance {
    /// The logger.
    pub log: Log,
    config: FmuConfig,
    controller: Controller,
    phase: Phase,
    /// The `dt` parameter and the period the controller was built for.
    dt: f64,
    built_dt: f64,
    inputs: [f64; NUM_INPUTS],
    applied_health: [f64; UAMGPR_NUM_ROTORS],
    output: UamgprOutput,
    status: i32,
    start_time: f64,
    last_successful_time: f64,
    terminate_requested: bool,
}

impl Instance {
    /// An instance built from the configuration file in the directory that
    /// `resource_location` (a file URI) names, checked against the modelDescription's
    /// `guid`; on any problem the message (logged by the caller) naming it.
    pub fn new(log: Log, guid: &str, resource_location: &str) -> Result<Self, (Log, String)> {
        match Self::build(guid, resource_location) {
            Ok((config, controller)) => {
                let mut instance = Instance {
                    log,
                    dt: config.dt,
                    built_dt: config.dt,
                    config,
                    controller,
                    phase: Phase::Instantiated,
                    inputs: start_inputs(),
                    applied_health: HEALTHY,
                    output: uam_ffi::safe_output([0.0; UAMGPR_NUM_ROTORS]),
                    status: 0,
                    start_time: 0.0,
                    last_successful_time: 0.0,
                    terminate_requested: false,
                };
                instance.output = instance.controller.safe_output();
                Ok(instance)
            }
            Err(message) => Err((log, message)),
        }
    }

    fn build(guid: &str, resource_location: &str) -> Result<(FmuConfig, Controller), String> {
        let file = resource::resource_directory(resource_location)?.join(RESOURCE_FILE);
        let bytes =
            std::fs::read(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
        let config = resource::parse(&bytes).map_err(|e| format!("{}: {e}", file.display()))?;
        let own = resource::guid(&bytes).unwrap_or_default();
        if guid != own {
            return Err(format!(
                "fmuGUID {guid:?} is not this FMU's {own:?} (of {}): the modelDescription.xml and the resources come from different FMUs",
                file.display()
            ));
        }
        let controller =
            Controller::new(&config, config.dt).map_err(|e| format!("{}: {e}", file.display()))?;
        Ok((config, controller))
    }

    fn refuse(&self, function: &str, why: &str) -> Fmi2Status {
        self.log.error(&format!("{function}: {why}"))
    }

    fn in_phase(&self, function: &str, allowed: &[Phase]) -> Result<(), Fmi2Status> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(self.refuse(
                function,
                &format!(
                    "not allowed while the instance is {}",
                    self.phase.describe()
                ),
            ))
        }
    }

    /// `fmi2SetDebugLogging`: debug logging on or off for `categories` (none: all); an
    /// unknown category is refused, naming it.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Fmi2Status {
        let mut chosen = [categories.is_empty(); 3];
        for c in categories {
            let Some(k) = CATEGORIES.iter().position(|k| k == c) else {
                return self.refuse(
                    "fmi2SetDebugLogging",
                    &format!("unknown log category {c:?}: the categories are {CATEGORIES:?}"),
                );
            };
            chosen[k] = true;
        }
        for (d, c) in self.log.debug.iter_mut().zip(chosen) {
            if c {
                *d = on;
            }
        }
        Fmi2Status::Ok
    }

    /// `fmi2SetupExperiment`: the start time (tolerance and stop time are not used).
    pub fn setup_experiment(&mut self, start_time: f64) -> Fmi2Status {
        if let Err(s) = self.in_phase("fmi2SetupExperiment", &[Phase::Instantiated]) {
            return s;
        }
        if !start_time.is_finite() {
            return self.refuse(
                "fmi2SetupExperiment",
                &format!("startTime = {start_time} is not finite"),
            );
        }
        self.start_time = start_time;
        self.last_successful_time = start_time;
        Fmi2Status::Ok
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Fmi2Status {
        if let Err(s) = self.in_phase("fmi2EnterInitializationMode", &[Phase::Instantiated]) {
            return s;
        }
        self.phase = Phase::Initialization;
        Fmi2Status::Ok
    }

    /// `fmi2ExitInitializationMode`: the controller rebuilt for a changed `dt`, the rotor
    /// health applied, the outputs at the safe output (the hover trim) and status 0.
    pub fn exit_initialization(&mut self) -> Fmi2Status {
        let f = "fmi2ExitInitializationMode";
        if let Err(s) = self.in_phase(f, &[Phase::Initialization]) {
            return s;
        }
        if self.dt != self.built_dt {
            match Controller::new(&self.config, self.dt) {
                Ok(c) => {
                    self.controller = c;
                    self.built_dt = self.dt;
                }
                Err(e) => return self.refuse(f, &format!("dt = {} s: {e}", self.dt)),
            }
        }
        let health = self.health();
        if health != self.applied_health {
            let status = self.controller.set_rotor_health(&health);
            if status != UamgprStatus::UAMGPR_OK {
                return self.refuse(f, &self.health_problem(&health, status));
            }
            self.applied_health = health;
        }
        self.output = self.controller.safe_output();
        self.status = 0;
        self.last_successful_time = self.start_time;
        self.phase = Phase::Stepping;
        self.log.send(
            Fmi2Status::Ok,
            &format!(
                "initialised: control period {} s, rotor health {health:?}",
                self.dt
            ),
        );
        Fmi2Status::Ok
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Fmi2Status {
        if let Err(s) = self.in_phase("fmi2Terminate", &[Phase::Stepping]) {
            return s;
        }
        self.phase = Phase::Terminated;
        Fmi2Status::Ok
    }

    /// `fmi2Reset`: back to the state after `fmi2Instantiate` (a fresh controller from
    /// the same configuration, every variable at its start value).
    pub fn reset(&mut self) -> Fmi2Status {
        match Controller::new(&self.config, self.config.dt) {
            Ok(c) => self.controller = c,
            Err(e) => {
                self.phase = Phase::Failed;
                return self.refuse("fmi2Reset", &e);
            }
        }
        self.phase = Phase::Instantiated;
        self.dt = self.config.dt;
        self.built_dt = self.config.dt;
        self.inputs = start_inputs();
        self.applied_health = HEALTHY;
        self.output = self.controller.safe_output();
        self.status = 0;
        self.start_time = 0.0;
        self.last_successful_time = 0.0;
        self.terminate_requested = false;
        Fmi2Status::Ok
    }

    /// After a caught panic: the instance refuses everything but reset, free and get.
    pub fn panicked(&mut self, function: &str) -> Fmi2Status {
        self.phase = Phase::Failed;
        self.refuse(
            function,
            "internal panic caught (a bug: please report it); the instance is failed: fmi2Reset or fmi2FreeInstance",
        )
    }

    fn input(&self, vr: u32) -> f64 {
        let i = vr.wrapping_sub(VR_FIRST_INPUT) as usize;
        self.inputs.get(i).copied().unwrap_or(f64::NAN)
    }

    fn health(&self) -> [f64; UAMGPR_NUM_ROTORS] {
        core::array::from_fn(|i| self.input(VR_HEALTH + i as u32))
    }

    fn readable(&self, function: &str) -> Result<(), Fmi2Status> {
        let allowed = [
            Phase::Initialization,
            Phase::Stepping,
            Phase::Terminated,
            Phase::Failed,
        ];
        self.in_phase(function, &allowed)
    }

    /// `fmi2GetReal`: every reference checked before any value is written.
    pub fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> Fmi2Status {
        let f = "fmi2GetReal";
        if let Err(s) = self.readable(f) {
            return s;
        }
        let mut got = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let value = match variables::lookup(vr) {
                Some((g, _)) if g.integer => {
                    return self.refuse(
                        f,
                        &format!("{} is an Integer: read it with fmi2GetInteger", vr_name(vr)),
                    );
                }
                Some((g, _)) => match g.causality {
                    Causality::Parameter => self.dt,
                    Causality::Input => self.input(vr),
                    Causality::Output => {
                        variables::output_value(&self.output, vr).unwrap_or(f64::NAN)
                    }
                },
                None => {
                    return self.refuse(
                        f,
                        &format!("value reference {vr} is no variable of this FMU ({REAL_RANGE})"),
                    );
                }
            };
            got.push(value);
        }
        for (slot, v) in values.iter_mut().zip(got) {
            *slot = v;
        }
        Fmi2Status::Ok
    }

    /// `fmi2SetReal`: inputs (any time before `fmi2Terminate`) and `dt` (before
    /// `fmi2ExitInitializationMode`, finite and positive); every reference and value
    /// checked before any is set.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Fmi2Status {
        let f = "fmi2SetReal";
        let settable = [Phase::Instantiated, Phase::Initialization, Phase::Stepping];
        if let Err(s) = self.in_phase(f, &settable) {
            return s;
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let why = match variables::lookup(vr) {
                None => format!("value reference {vr} is no variable of this FMU ({REAL_RANGE})"),
                Some((g, _)) if g.integer => format!("{} is an Integer output", vr_name(vr)),
                Some((g, _)) => match g.causality {
                    Causality::Output => {
                        format!("{} is an output: the FMU computes it", vr_name(vr))
                    }
                    Causality::Parameter if self.phase == Phase::Stepping => format!(
                        "{} is a fixed parameter: set it before fmi2ExitInitializationMode",
                        vr_name(vr)
                    ),
                    Causality::Parameter if !(value.is_finite() && value > 0.0) => format!(
                        "{} = {value}: the control period must be finite and positive (s)",
                        vr_name(vr)
                    ),
                    _ => continue,
                },
            };
            return self.refuse(f, &why);
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            if vr == VR_DT {
                self.dt = value;
            } else if let Some(slot) = self
                .inputs
                .get_mut(vr.wrapping_sub(VR_FIRST_INPUT) as usize)
            {
                *slot = value;
            }
        }
        Fmi2Status::Ok
    }

    /// `fmi2GetInteger`: `status`, the C ABI status code of the last step.
    pub fn get_integer(&self, vrs: &[u32], values: &mut [i32]) -> Fmi2Status {
        let f = "fmi2GetInteger";
        if let Err(s) = self.readable(f) {
            return s;
        }
        if let Some(&vr) = vrs.iter().find(|&&vr| vr != VR_STATUS) {
            return self.refuse(
                f,
                &format!(
                    "{} is not an Integer variable: the one Integer is status (value reference {VR_STATUS})",
                    vr_name(vr)
                ),
            );
        }
        values.iter_mut().for_each(|v| *v = self.status);
        Fmi2Status::Ok
    }

    /// `fmi2SetInteger`: there is no Integer input.
    pub fn set_integer(&self, vrs: &[u32]) -> Fmi2Status {
        match vrs.first() {
            None => Fmi2Status::Ok,
            Some(&vr) => self.refuse(
                "fmi2SetInteger",
                &format!(
                    "{}: this FMU has no Integer input (status is an output)",
                    vr_name(vr)
                ),
            ),
        }
    }

    /// `fmi2Get/SetBoolean`, `fmi2Get/SetString`: there are no such variables.
    pub fn no_variables_of(&self, function: &str, kind: &str, vrs: &[u32]) -> Fmi2Status {
        match vrs.first() {
            None => Fmi2Status::Ok,
            Some(&vr) => self.refuse(
                function,
                &format!("{}: this FMU has no {kind} variable", vr_name(vr)),
            ),
        }
    }

    /// Why a rotor health was refused: the first value outside [0, 1] or not finite, by
    /// name, else the C ABI's message.
    fn health_problem(&self, health: &[f64; UAMGPR_NUM_ROTORS], status: UamgprStatus) -> String {
        let code = status as i32;
        let message = status_message(status);
        match health.iter().position(|h| !(0.0..=1.0).contains(h)) {
            Some(i) => format!(
                "input {} = {}: {message} (uamgpr status {code})",
                vr_name(VR_HEALTH + i as u32),
                health.get(i).copied().unwrap_or(f64::NAN)
            ),
            None => format!("rotor_health = {health:?}: {message} (uamgpr status {code})"),
        }
    }

    /// Which input made the C ABI refuse a step with `status`.
    fn culprit(&self, status: UamgprStatus, time: f64) -> String {
        let first_bad = |first: u32, len: u32| {
            (first..first + len)
                .find(|&vr| !self.input(vr).is_finite())
                .map(|vr| format!("input {} = {}", vr_name(vr), self.input(vr)))
        };
        let found = match status {
            UamgprStatus::UAMGPR_INVALID_MEASUREMENT => first_bad(VR_FIRST_INPUT, 9),
            UamgprStatus::UAMGPR_INVALID_COMMAND => first_bad(VR_FIRST_INPUT + 9, 3),
            UamgprStatus::UAMGPR_INVALID_TIME => {
                Some(format!("currentCommunicationPoint = {time}"))
            }
            UamgprStatus::UAMGPR_EULER_SINGULARITY => Some(format!(
                "inputs euler[1] = {} rad, euler[2] = {} rad",
                self.input(VR_FIRST_INPUT),
                self.input(VR_FIRST_INPUT + 1)
            )),
            _ => None,
        };
        found.unwrap_or_else(|| "the step".to_string())
    }

    fn discard(&mut self, time: f64, status: UamgprStatus, what: String) -> Fmi2Status {
        let code = status as i32;
        self.output = self.controller.safe_output();
        self.status = code;
        self.last_successful_time = time;
        self.terminate_requested = true;
        self.log.send(
            Fmi2Status::Discard,
            &format!(
                "fmi2DoStep at t = {time} s: {what}; the outputs hold the safe output (the throttles of the last valid step, the hover trim before the first; the rest zero) and status = {code}; the instance can go on with valid inputs"
            ),
        );
        Fmi2Status::Discard
    }

    /// `fmi2DoStep`: one control step at `time` with the inputs set, the period `dt` (a
    /// communication step other than `dt` is refused with `fmi2Error`); a bad input value
    /// gives `fmi2Discard` with the C ABI's safe output.
    pub fn do_step(&mut self, time: f64, step: f64) -> Fmi2Status {
        let f = "fmi2DoStep";
        if let Err(s) = self.in_phase(f, &[Phase::Stepping]) {
            return s;
        }
        let dt = self.dt;
        if !(step.is_finite() && (step - dt).abs() <= STEP_TOLERANCE * dt) {
            return self.refuse(
                f,
                &format!(
                    "at t = {time} s: communicationStepSize = {step} s is not the control period dt = {dt} s; this FMU runs one control step per communication step (canHandleVariableCommunicationStepSize=\"false\"): set the master's step size to {dt} s"
                ),
            );
        }
        let health = self.health();
        if health != self.applied_health {
            let status = self.controller.set_rotor_health(&health);
            if status != UamgprStatus::UAMGPR_OK {
                let what = self.health_problem(&health, status);
                return self.discard(time, status, what);
            }
            self.applied_health = health;
            self.log.send(
                Fmi2Status::Ok,
                &format!("t = {time} s: rotor health {health:?}"),
            );
        }
        let v = |k: u32| -> [f64; 3] { core::array::from_fn(|i| self.input(k + i as u32)) };
        let measurement = UamgprMeasurement {
            euler: v(VR_FIRST_INPUT),
            rates: v(VR_FIRST_INPUT + 3),
            velocity: v(VR_FIRST_INPUT + 6),
        };
        let command = v(VR_FIRST_INPUT + 9);
        let mut out = self.output;
        let status = self
            .controller
            .step(&measurement, &command, time, dt, &mut out);
        if status != UamgprStatus::UAMGPR_OK {
            let what = format!(
                "{}: {} (uamgpr status {})",
                self.culprit(status, time),
                status_message(status),
                status as i32
            );
            return self.discard(time, status, what);
        }
        self.output = out;
        self.status = 0;
        self.last_successful_time = time + step;
        self.terminate_requested = false;
        Fmi2Status::Ok
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)` (kind 2): the end of the last
    /// successful step (its start for a discarded one).
    pub fn real_status(&self, kind: c_int, value: &mut f64) -> Fmi2Status {
        if kind != 2 {
            return self.refuse(
                "fmi2GetRealStatus",
                &format!("status kind {kind}: only fmi2LastSuccessfulTime (2) is a Real status"),
            );
        }
        *value = self.last_successful_time;
        Fmi2Status::Ok
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)` (kind 3): true after a discarded step
    /// (the FMU asks the master to stop: its inputs cannot be stepped), false after a
    /// successful one.
    pub fn boolean_status(&self, kind: c_int, value: &mut c_int) -> Fmi2Status {
        if kind != 3 {
            return self.refuse(
                "fmi2GetBooleanStatus",
                &format!("status kind {kind}: only fmi2Terminated (3) is a Boolean status"),
            );
        }
        *value = c_int::from(self.terminate_requested);
        Fmi2Status::Ok
    }
}
