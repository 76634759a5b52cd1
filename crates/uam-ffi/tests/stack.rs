//! Init builds the state in the caller's storage: it and the steps run on a 32 KB thread
//! stack (a flight computer's task stack is a few KB to a few tens of KB; the state is
//! 133 KB in f64, 67 KB in f32), and the stack they use is measured.
#![allow(unsafe_code)] // raw storage and the stack measurement below
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation};
use uam_ffi::*;

const N: usize = 50;
const DIM: usize = 7;

/// A model's exported arrays (row-major, as `uamgpr export` writes them).
struct Arrays<T> {
    inputs: Vec<T>,
    factor: Vec<T>,
    alpha: Vec<T>,
    ell: Vec<T>,
    offset: Vec<T>,
    scale: Vec<T>,
    scalars: [T; 5],
}

/// A GP on 50 points of the paper's 7 inputs (a smooth function of them), fitted by the
/// core in the scalar `T`, as arrays. Built on a large-stack thread (the fit returns a
/// model by value).
fn arrays<T: uam_core::Real>(shift: f64) -> Arrays<T> {
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let cv = |v: f64| -> T { nalgebra::convert(v) };
            let mut x = [[T::zero(); 8]; N];
            let mut y = [T::zero(); N];
            for (i, (row, yi)) in x.iter_mut().zip(&mut y).enumerate() {
                let mut s = 0.0;
                for (k, v) in row.iter_mut().take(DIM).enumerate() {
                    let t = ((i * (k + 3) * 7919 + k * 104_729) % 1000) as f64 / 1000.0 - 0.5;
                    *v = cv(t * 0.6);
                    s += (k as f64 + 1.0) * t;
                }
                *yi = cv((0.3 * s).sin() + shift);
            }
            // dim = 7 of D = 8: fit uses all D, so fit on a D = 7 model and widen.
            let x7: Vec<[T; DIM]> = x.iter().map(|r| core::array::from_fn(|k| r[k])).collect();
            let hyper = Hyperparameters {
                kernel: Kernel::Ard {
                    length_scales: nalgebra::SVector::<T, DIM>::repeat(cv(0.8)),
                },
                signal_variance: cv(1.0),
                noise_variance: cv(1e-3),
            };
            let norm = Normalisation::standardise(&x7, &y).unwrap();
            let gp = GaussianProcess::<T, 64, DIM>::fit(&x7, &y, hyper, norm).unwrap();
            let n = gp.len();
            let mut factor = vec![T::zero(); n * n];
            for i in 0..n {
                for j in 0..=i {
                    factor[i * n + j] = gp.cholesky_entry(i, j);
                }
            }
            let h = gp.hyperparameters();
            let norm = gp.normalisation();
            Arrays {
                inputs: gp.normalised_inputs().iter().flatten().copied().collect(),
                factor,
                alpha: gp.alpha().to_vec(),
                ell: h.kernel.length_scales().iter().copied().collect(),
                offset: norm.input_offset.iter().copied().collect(),
                scale: norm.input_scale.iter().copied().collect(),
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

fn model<T: Copy>(a: &Arrays<T>) -> UamgprGpModelOf<T> {
    let [
        signal_variance,
        noise_variance,
        jitter,
        output_offset,
        output_scale,
    ] = a.scalars;
    UamgprGpModelOf {
        n: N as u32,
        dim: DIM as u32,
        kernel: 1,
        inputs: a.inputs.as_ptr(),
        cholesky_factor: a.factor.as_ptr(),
        alpha: a.alpha.as_ptr(),
        length_scales: a.ell.as_ptr(),
        input_offset: a.offset.as_ptr(),
        input_scale: a.scale.as_ptr(),
        signal_variance,
        noise_variance,
        jitter,
        output_offset,
        output_scale,
    }
}

/// The paper's vehicle and gains in `T`.
fn config<T: uam_core::compensator::HashedScalar>(models: &[Arrays<T>; 3]) -> UamgprConfigOf<T> {
    let v = uam_core::VehicleParams::<T>::paper();
    let g = uam_core::AutopilotGains::<T>::paper();
    UamgprConfigOf {
        abi_version: UAMGPR_ABI_VERSION,
        num_features: DIM as u32,
        features: [0, 1, 2, 3, 4, 5, 12, 0],
        with_variance: 1,
        allocation: 1,
        feature_actuator_time_constant: T::zero(),
        vehicle: UamgprVehicleOf {
            mass: v.mass,
            inertia: v.inertia.into(),
            arm: v.arm,
            actuator_time_constant: v.actuator_time_constant,
            thrust_max: v.thrust_max,
            coaxial_efficiency: v.coaxial_efficiency,
            torque_coefficient: v.torque_coefficient,
            gravity: v.gravity,
        },
        gains: UamgprGainsOf {
            tau_outer: g.tau_outer.into(),
            tau_inner: g.tau_inner.into(),
        },
        models: [model(&models[0]), model(&models[1]), model(&models[2])],
        sha256: digest(models),
    }
}

/// The SHA-256 `uamgpr export` would write for these arrays and the paper's features
/// (the core's `compensator_digest` over all three at once; init recomputes it axis by
/// axis while loading).
fn digest<T: uam_core::compensator::HashedScalar>(models: &[Arrays<T>; 3]) -> [u8; 32] {
    use uam_core::estimation::Feature;
    use uam_core::gp::{Hyperparameters, Kernel, ModelParts, Normalisation};
    let rows: Vec<Vec<[T; DIM]>> = models
        .iter()
        .map(|a| {
            a.inputs
                .chunks_exact(DIM)
                .map(|c| <[T; DIM]>::try_from(c).unwrap())
                .collect()
        })
        .collect();
    let parts: Vec<ModelParts<'_, T, DIM>> = models
        .iter()
        .zip(&rows)
        .map(|(a, rows)| ModelParts {
            dim: DIM,
            inputs: rows,
            cholesky_factor: &a.factor,
            alpha: &a.alpha,
            hyperparameters: Hyperparameters {
                kernel: Kernel::Ard {
                    length_scales: nalgebra::SVector::from_iterator(a.ell.iter().copied()),
                },
                signal_variance: a.scalars[0],
                noise_variance: a.scalars[1],
            },
            normalisation: Normalisation {
                input_offset: nalgebra::SVector::from_iterator(a.offset.iter().copied()),
                input_scale: nalgebra::SVector::from_iterator(a.scale.iter().copied()),
                output_offset: a.scalars[3],
                output_scale: a.scalars[4],
            },
            jitter: a.scalars[2],
        })
        .collect();
    let features = [0, 1, 2, 3, 4, 5, 12].map(|c| Feature::ALL[c]);
    uam_core::compensator::compensator_digest(&parts, &features).unwrap()
}

/// Zeroed heap storage of `words` 8-byte words (never on the stack).
fn storage(words: usize) -> Vec<u64> {
    vec![0xdead_beef_dead_beef; words]
}

/// Send raw pointers to the worker thread.
struct Raw<T>(T);
// SAFETY: the pointers are used by one thread at a time (the spawner waits).
unsafe impl<T> Send for Raw<T> {}

/// Init then 200 steps of a gentle roll command on a thread of `stack` bytes; the status
/// of init and of the last step, and the last output's first throttle.
fn fly_f64(
    stack: usize,
    cfg: &UamgprConfig,
    words: &mut [u64],
) -> (UamgprStatus, UamgprStatus, f64) {
    let raw = Raw((
        words.as_mut_ptr().cast::<UamgprAutopilot>(),
        cfg as *const UamgprConfig,
    ));
    std::thread::Builder::new()
        .stack_size(stack)
        .spawn(move || {
            let raw = raw;
            let (storage, cfg) = raw.0;
            // SAFETY: storage is 8-byte aligned heap memory of the right size; cfg is valid.
            let init = unsafe { uamgpr_init(storage, cfg) };
            let mut out = core::mem::MaybeUninit::<UamgprOutput>::uninit();
            let mut status = init;
            for k in 0..200 {
                let t = f64::from(k) * 1e-3;
                let m = UamgprMeasurement {
                    euler: [0.01 * t, 0.0, 0.0],
                    rates: [0.01, 0.0, 0.0],
                    velocity: [0.0; 3],
                };
                let c = [0.1, 0.0, 0.0];
                // SAFETY: as above.
                status = unsafe { uamgpr_step(storage, &m, c.as_ptr(), t, 1e-3, out.as_mut_ptr()) };
            }
            // SAFETY: uamgpr_step always writes the output.
            let out = unsafe { out.assume_init() };
            (init, status, out.throttle[0])
        })
        .unwrap()
        .join()
        .unwrap()
}

fn fly_f32(
    stack: usize,
    cfg: &UamgprConfigF32,
    words: &mut [u64],
) -> (UamgprStatus, UamgprStatus, f32) {
    let raw = Raw((
        words.as_mut_ptr().cast::<UamgprAutopilotF32>(),
        cfg as *const UamgprConfigF32,
    ));
    std::thread::Builder::new()
        .stack_size(stack)
        .spawn(move || {
            let raw = raw;
            let (storage, cfg) = raw.0;
            // SAFETY: as in fly_f64.
            let init = unsafe { uamgpr_init_f32(storage, cfg) };
            let mut out = core::mem::MaybeUninit::<UamgprOutputF32>::uninit();
            let mut status = init;
            for k in 0..200_u16 {
                let t = f32::from(k) * 1e-3;
                let m = UamgprMeasurementF32 {
                    euler: [0.01 * t, 0.0, 0.0],
                    rates: [0.01, 0.0, 0.0],
                    velocity: [0.0; 3],
                };
                let c = [0.1_f32, 0.0, 0.0];
                // SAFETY: as above.
                status =
                    unsafe { uamgpr_step_f32(storage, &m, c.as_ptr(), t, 1e-3, out.as_mut_ptr()) };
            }
            // SAFETY: uamgpr_step_f32 always writes the output.
            let out = unsafe { out.assume_init() };
            (init, status, out.throttle[0])
        })
        .unwrap()
        .join()
        .unwrap()
}

#[test]
fn init_and_steps_run_on_a_32_kb_stack() {
    let models64 = [arrays::<f64>(0.0), arrays::<f64>(0.5), arrays::<f64>(-0.5)];
    let cfg = config(&models64);
    let mut words = storage(UAMGPR_AUTOPILOT_WORDS);
    let (init, step, throttle) = fly_f64(32 << 10, &cfg, &mut words);
    assert_eq!(init, UamgprStatus::UAMGPR_OK);
    assert_eq!(step, UamgprStatus::UAMGPR_OK);
    assert!((0.0..=1.0).contains(&throttle), "{throttle}");

    let models32 = [arrays::<f32>(0.0), arrays::<f32>(0.5), arrays::<f32>(-0.5)];
    let cfg = config(&models32);
    let mut words = storage(UAMGPR_AUTOPILOT_F32_WORDS);
    let (init, step, throttle) = fly_f32(32 << 10, &cfg, &mut words);
    assert_eq!(init, UamgprStatus::UAMGPR_OK);
    assert_eq!(step, UamgprStatus::UAMGPR_OK);
    assert!((0.0..=1.0).contains(&throttle), "{throttle}");
    println!(
        "state bytes: f64 {} of {UAMGPR_AUTOPILOT_BYTES}, f32 {} of {UAMGPR_AUTOPILOT_F32_BYTES}",
        uamgpr_state_bytes(),
        uamgpr_state_bytes_f32()
    );
}

/// Bytes of stack that `f` uses, by painting: on a thread with a 1 MB stack, 256 KB below
/// the current frame are filled with a pattern, `f` runs, and the deepest byte no longer
/// holding the pattern marks how far it reached. (Writes below the stack pointer, within
/// the thread's own stack mapping: a measurement, not something to ship.)
fn stack_used(f: impl FnOnce() + Send + 'static) -> usize {
    const PAINT: usize = 256 << 10;
    std::thread::Builder::new()
        .stack_size(1 << 20)
        .spawn(move || {
            let here = black_box(0_u8);
            let top = core::ptr::addr_of!(here) as usize - 256;
            let bottom = top - PAINT;
            for a in (bottom..top).step_by(8) {
                // SAFETY: inside this thread's 1 MB stack mapping, below every live frame.
                unsafe { core::ptr::write_volatile(a as *mut u64, 0x5a5a_5a5a_5a5a_5a5a) };
            }
            f();
            let deepest = (bottom..top)
                .step_by(8)
                // SAFETY: as above.
                .find(|&a| unsafe { core::ptr::read_volatile(a as *const u64) } != 0x5a5a_5a5a_5a5a_5a5a)
                .unwrap_or(top);
            top - deepest + 256
        })
        .unwrap()
        .join()
        .unwrap()
}

#[test]
fn init_uses_a_few_kilobytes_of_stack() {
    let models64 = [arrays::<f64>(0.0), arrays::<f64>(0.5), arrays::<f64>(-0.5)];
    let models32 = [arrays::<f32>(0.0), arrays::<f32>(0.5), arrays::<f32>(-0.5)];
    let words64 = std::sync::Arc::new(std::sync::Mutex::new(storage(UAMGPR_AUTOPILOT_WORDS)));
    let words32 = std::sync::Arc::new(std::sync::Mutex::new(storage(UAMGPR_AUTOPILOT_F32_WORDS)));
    let cfg64 = Raw(config(&models64));
    let cfg32 = Raw(config(&models32));
    let w = words64.clone();
    let init64 = stack_used(move || {
        let cfg = cfg64;
        let mut words = w.lock().unwrap();
        // SAFETY: aligned heap storage of the right size; the config's arrays outlive it.
        let s = unsafe { uamgpr_init(words.as_mut_ptr().cast(), &cfg.0) };
        assert_eq!(s, UamgprStatus::UAMGPR_OK);
    });
    let w = words32.clone();
    let init32 = stack_used(move || {
        let cfg = cfg32;
        let mut words = w.lock().unwrap();
        // SAFETY: as above.
        let s = unsafe { uamgpr_init_f32(words.as_mut_ptr().cast(), &cfg.0) };
        assert_eq!(s, UamgprStatus::UAMGPR_OK);
    });
    let w = words64.clone();
    let step64 = stack_used(move || {
        let mut words = w.lock().unwrap();
        let m = UamgprMeasurement {
            euler: [0.05, -0.02, 0.1],
            rates: [0.01, 0.0, 0.0],
            velocity: [0.5, 0.0, 0.0],
        };
        let c = [0.1, 0.0, 0.0];
        let mut out = core::mem::MaybeUninit::<UamgprOutput>::uninit();
        // SAFETY: initialised above.
        let s = unsafe {
            uamgpr_step(
                words.as_mut_ptr().cast(),
                &m,
                c.as_ptr(),
                0.0,
                1e-3,
                out.as_mut_ptr(),
            )
        };
        assert_eq!(s, UamgprStatus::UAMGPR_OK);
    });
    println!("stack used: init f64 {init64} B, init f32 {init32} B, step f64 {step64} B");
    // One model's widened input rows (64 × 8 scalars, 4 KB in f64), the autopilot (~2 KB)
    // and the core's frames: well under 32 KB, against the 133 KB state built on the stack
    // (and moved, several times over) before.
    assert!(init64 < 24 << 10, "init f64 used {init64} bytes of stack");
    assert!(init32 < 24 << 10, "init f32 used {init32} bytes of stack");
    assert!(step64 < 16 << 10, "step f64 used {step64} bytes of stack");
}
