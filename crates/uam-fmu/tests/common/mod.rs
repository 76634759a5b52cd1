//! What the FMU tests share: configurations (observer, INDI, a small fitted GPR), an FMU's
//! resources in a temporary directory, a logger that records the messages, and a slave
//! that drives the fmi2 functions as a master would.
#![allow(dead_code, unsafe_code)] // helpers of several test files; the C boundary
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use uam_core::estimation::Feature;
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, ModelParts, Normalisation};
use uam_ffi::{UamgprGains, UamgprVehicle};
use uam_fmu::resource::{self, ControllerConfig, FmuConfig, GprConfig, ModelData};
use uam_fmu::*;

pub const DT: f64 = 1e-3;
pub const DIM: usize = 7;
pub const CODES: [u32; DIM] = [0, 1, 2, 3, 4, 5, 12];

pub fn paper_vehicle() -> UamgprVehicle {
    let v = uam_core::VehicleParams::<f64>::paper();
    UamgprVehicle {
        mass: v.mass,
        inertia: v.inertia.into(),
        arm: v.arm,
        actuator_time_constant: v.actuator_time_constant,
        thrust_max: v.thrust_max,
        coaxial_efficiency: v.coaxial_efficiency,
        torque_coefficient: v.torque_coefficient,
        gravity: v.gravity,
    }
}

pub fn gains() -> UamgprGains {
    let g = uam_core::AutopilotGains::<f64>::paper();
    UamgprGains {
        tau_outer: g.tau_outer.into(),
        tau_inner: g.tau_inner.into(),
    }
}

pub fn config(controller: ControllerConfig) -> FmuConfig {
    FmuConfig {
        dt: DT,
        allocation: 1,
        vehicle: paper_vehicle(),
        gains: gains(),
        controller,
    }
}

pub fn observer() -> FmuConfig {
    config(ControllerConfig::Observer { gain: [10.0; 3] })
}

pub fn indi() -> FmuConfig {
    config(ControllerConfig::Indi { cutoff_hz: 50.0 })
}

/// A GP per axis on 12 points of the paper's 7 inputs, fitted by the core (on a large
/// stack: the fit returns a model by value), as the arrays `uamgpr export` writes.
fn fitted(shift: f64) -> ModelData {
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let n = 12;
            let mut x = vec![[0.0; DIM]; n];
            let mut y = vec![0.0; n];
            for (i, (row, yi)) in x.iter_mut().zip(&mut y).enumerate() {
                let mut s = 0.0;
                for (k, v) in row.iter_mut().enumerate() {
                    let t = ((i * (k + 3) * 7919 + k * 104_729) % 1000) as f64 / 1000.0 - 0.5;
                    *v = 0.6 * t;
                    s += (k as f64 + 1.0) * t;
                }
                *yi = (0.3 * s).sin() + shift;
            }
            let hyper = Hyperparameters {
                kernel: Kernel::Ard {
                    length_scales: nalgebra::SVector::<f64, DIM>::repeat(0.8),
                },
                signal_variance: 1.0,
                noise_variance: 1e-3,
            };
            let norm = Normalisation::standardise(&x, &y).unwrap();
            let gp = GaussianProcess::<f64, 64, DIM>::fit(&x, &y, hyper, norm).unwrap();
            let mut factor = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..=i {
                    factor[i * n + j] = gp.cholesky_entry(i, j);
                }
            }
            let h = gp.hyperparameters();
            let norm = gp.normalisation();
            ModelData {
                n: n as u32,
                dim: DIM as u32,
                kernel: 1,
                inputs: gp.normalised_inputs().iter().flatten().copied().collect(),
                cholesky_factor: factor,
                alpha: gp.alpha().to_vec(),
                length_scales: h.kernel.length_scales().iter().copied().collect(),
                input_offset: norm.input_offset.iter().copied().collect(),
                input_scale: norm.input_scale.iter().copied().collect(),
                scalars: [
                    h.signal_variance,
                    h.noise_variance,
                    gp.jitter(),
                    norm.output_offset,
                    norm.output_scale,
                ],
            }
        })
        .unwrap()
        .join()
        .unwrap()
}

/// The SHA-256 `uamgpr export` writes for `models` and the paper's features.
pub fn digest(models: &[ModelData; 3]) -> [u8; 32] {
    let rows: Vec<Vec<[f64; DIM]>> = models
        .iter()
        .map(|m| {
            m.inputs
                .chunks_exact(DIM)
                .map(|c| <[f64; DIM]>::try_from(c).unwrap())
                .collect()
        })
        .collect();
    let parts: Vec<ModelParts<'_, f64, DIM>> = models
        .iter()
        .zip(&rows)
        .map(|(m, rows)| ModelParts {
            dim: DIM,
            inputs: rows,
            cholesky_factor: &m.cholesky_factor,
            alpha: &m.alpha,
            hyperparameters: Hyperparameters {
                kernel: Kernel::Ard {
                    length_scales: nalgebra::SVector::from_iterator(
                        m.length_scales.iter().copied(),
                    ),
                },
                signal_variance: m.scalars[0],
                noise_variance: m.scalars[1],
            },
            normalisation: Normalisation {
                input_offset: nalgebra::SVector::from_iterator(m.input_offset.iter().copied()),
                input_scale: nalgebra::SVector::from_iterator(m.input_scale.iter().copied()),
                output_offset: m.scalars[3],
                output_scale: m.scalars[4],
            },
            jitter: m.scalars[2],
        })
        .collect();
    let features = CODES.map(|c| Feature::ALL[c as usize]);
    uam_core::compensator::compensator_digest(&parts, &features).unwrap()
}

pub fn gpr() -> FmuConfig {
    let models = [fitted(0.0), fitted(0.2), fitted(-0.1)];
    let sha256 = digest(&models);
    config(ControllerConfig::Gpr(Box::new(GprConfig {
        features: CODES.to_vec(),
        with_variance: true,
        feature_actuator_time_constant: 0.0,
        models,
        sha256,
    })))
}

/// An unpacked FMU's resources: `<dir>/resources/uamgpr_config.bin`.
#[derive(Debug)]
pub struct Resources {
    pub dir: PathBuf,
    pub uri: CString,
    pub guid: CString,
}

impl Drop for Resources {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// `bytes` as the resources of a new FMU directory (with a space in its name, which the
/// URI percent-encodes).
pub fn resources(bytes: &[u8]) -> Resources {
    let k = COUNTER.fetch_add(1, Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("uam fmu test {} {k}", std::process::id()));
    std::fs::create_dir_all(dir.join("resources")).unwrap();
    std::fs::write(dir.join("resources").join(RESOURCE_FILE), bytes).unwrap();
    let path = dir
        .join("resources")
        .display()
        .to_string()
        .replace(' ', "%20");
    Resources {
        uri: CString::new(format!("file://{path}")).unwrap(),
        guid: CString::new(resource::guid(bytes).unwrap_or_default()).unwrap(),
        dir,
    }
}

/// One message the FMU logged.
#[derive(Debug, Clone)]
pub struct Message {
    pub instance: String,
    pub status: c_int,
    pub category: String,
    pub text: String,
}

/// What a logger received (its `componentEnvironment`).
#[derive(Debug, Default)]
pub struct Messages(pub Mutex<Vec<Message>>);

unsafe fn string(p: *const c_char) -> String {
    if p.is_null() {
        return "<null>".into();
    }
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// The recording logger, with one fixed argument after the format where the standard's
/// type has `...`: the FMU passes exactly one, a pointer, which the x86-64 and AArch64
/// Linux calling conventions pass as a fixed argument (a test-only stand-in for a C
/// variadic function, which stable Rust cannot define).
unsafe extern "C" fn record(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    let messages = unsafe { &*env.cast::<Messages>() };
    assert_eq!(unsafe { string(format) }, "%s", "the format is always %s");
    messages.0.lock().unwrap().push(Message {
        instance: unsafe { string(instance) },
        status,
        category: unsafe { string(category) },
        text: unsafe { string(message) },
    });
}

pub fn callbacks(messages: &Messages) -> Fmi2CallbackFunctions {
    type Fixed = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    // SAFETY: see `record`.
    let logger = unsafe { std::mem::transmute::<Fixed, Fmi2CallbackLogger>(record) };
    Fmi2CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: (messages as *const Messages).cast_mut().cast(),
    }
}

/// An instance driven through the fmi2 functions.
#[derive(Debug)]
pub struct Slave {
    pub c: Fmi2Component,
    pub messages: Box<Messages>,
    callbacks: Box<Fmi2CallbackFunctions>,
}

impl Drop for Slave {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// `fmi2Instantiate` (co-simulation) of `res` as `name`: the component (null when
/// refused) and what was logged.
pub fn instantiate(res: &Resources, name: &str, guid: Option<&CStr>) -> Slave {
    let messages = Box::new(Messages::default());
    let callbacks = Box::new(callbacks(&messages));
    let name = CString::new(name).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.unwrap_or(&res.guid).as_ptr(),
            res.uri.as_ptr(),
            &*callbacks,
            0,
            0,
        )
    };
    Slave {
        c,
        messages,
        callbacks,
    }
}

impl Slave {
    /// Setup, enter and exit initialization mode; asserts each succeeds.
    pub fn initialise(&self) {
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0),
                Fmi2Status::Ok
            );
            assert_eq!(fmi2EnterInitializationMode(self.c), Fmi2Status::Ok);
            assert_eq!(fmi2ExitInitializationMode(self.c), Fmi2Status::Ok);
        }
    }

    pub fn set(&self, vrs: &[u32], values: &[f64]) -> Fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get(&self, vrs: &[u32]) -> (Fmi2Status, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        (s, values)
    }

    /// Inputs (euler, rates, velocity, command: 12 values; health unchanged) then a step.
    pub fn step(&self, inputs: &[f64; 12], t: f64, h: f64) -> Fmi2Status {
        let vrs: Vec<u32> = (1..=12).collect();
        assert_eq!(self.set(&vrs, inputs), Fmi2Status::Ok);
        unsafe { fmi2DoStep(self.c, t, h, 1) }
    }

    /// The 21 Real outputs (throttle, estimate, variance, rate, moment, thrust).
    pub fn outputs(&self) -> Vec<f64> {
        let (s, v) = self.get(&(21..=41).collect::<Vec<_>>());
        assert_eq!(s, Fmi2Status::Ok);
        v
    }

    pub fn status(&self) -> c_int {
        let mut v = -1;
        let s = unsafe { fmi2GetInteger(self.c, [42u32].as_ptr(), 1, &mut v) };
        assert_eq!(s, Fmi2Status::Ok);
        v
    }

    pub fn last_message(&self) -> Message {
        self.messages
            .0
            .lock()
            .unwrap()
            .last()
            .cloned()
            .expect("a message was logged")
    }
}

/// A gentle manoeuvre: inputs of step k (euler, rates, velocity, command).
pub fn inputs(k: usize) -> [f64; 12] {
    let t = k as f64 * DT;
    [
        0.05 * (3.0 * t).sin(),
        0.03 * (2.0 * t).cos() - 0.03,
        0.01 * t,
        0.15 * (3.0 * t).cos(),
        -0.06 * (2.0 * t).sin(),
        0.01,
        2.0,
        0.1,
        -0.05,
        0.1,
        0.0,
        0.0,
    ]
}
