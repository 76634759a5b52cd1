//! The FMU through its fmi2 functions, called from Rust as a master calls them: a flight
//! bit for bit against the C ABI (GPR) and the core (observer, INDI), a wrong step size,
//! NaN inputs, refused rotor health, unknown references, two instances, bad resources.
#![allow(unsafe_code)] // the fmi2 functions are the C boundary
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::*;
use nalgebra::Vector3;
use std::ffi::c_int;
use uam_core::compensator::{OutputCheck, compensated_step};
use uam_core::estimation::{
    DisturbanceEstimator, DisturbanceObserver, EstimatorInput, IndiEstimator,
};
use uam_core::{AllocationMethod, Autopilot, AutopilotGains, Measurement, VehicleParams};
use uam_ffi::*;
use uam_fmu::resource::{self, ControllerConfig};
use uam_fmu::*;

const STEPS: usize = 300;

/// The 21 outputs of the C ABI's step.
fn flat(o: &UamgprOutput) -> Vec<f64> {
    let mut v = o.throttle.to_vec();
    for part in [
        o.estimate,
        o.estimate_variance,
        o.rate_command,
        o.moment_command,
    ] {
        v.extend(part);
    }
    v.push(o.thrust_command);
    v
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Fly `STEPS` steps of the manoeuvre through a new instance of `config`.
fn fly(config: &FmuConfig) -> Vec<Vec<f64>> {
    let res = resources(&resource::encode(config));
    let slave = instantiate(&res, "flight", None);
    assert!(!slave.c.is_null(), "{:?}", slave.messages);
    slave.initialise();
    (0..STEPS)
        .map(|k| {
            assert_eq!(slave.step(&inputs(k), k as f64 * DT, DT), Fmi2Status::Ok);
            assert_eq!(slave.status(), 0);
            slave.outputs()
        })
        .collect()
}

#[test]
fn gpr_flies_the_c_abi_bit_for_bit() {
    let config = gpr();
    let ControllerConfig::Gpr(g) = &config.controller else {
        unreachable!()
    };
    let mut features = [0; UAMGPR_MAX_INPUTS];
    features[..DIM].copy_from_slice(&CODES);
    let ffi = UamgprConfig {
        abi_version: UAMGPR_ABI_VERSION,
        num_features: DIM as u32,
        features,
        with_variance: 1,
        allocation: 1,
        feature_actuator_time_constant: 0.0,
        vehicle: paper_vehicle(),
        gains: gains(),
        models: [
            g.models[0].as_ffi(),
            g.models[1].as_ffi(),
            g.models[2].as_ffi(),
        ],
        sha256: g.sha256,
    };
    let mut storage = vec![0u64; UAMGPR_AUTOPILOT_WORDS];
    let storage = storage.as_mut_ptr().cast::<UamgprAutopilot>();
    assert_eq!(
        unsafe { uamgpr_init(storage, &ffi) },
        UamgprStatus::UAMGPR_OK
    );
    let flown = fly(&config);
    for (k, got) in flown.iter().enumerate() {
        let i = inputs(k);
        let m = UamgprMeasurement {
            euler: [i[0], i[1], i[2]],
            rates: [i[3], i[4], i[5]],
            velocity: [i[6], i[7], i[8]],
        };
        let mut out = unsafe { core::mem::zeroed::<UamgprOutput>() };
        let s = unsafe { uamgpr_step(storage, &m, i[9..12].as_ptr(), k as f64 * DT, DT, &mut out) };
        assert_eq!(s, UamgprStatus::UAMGPR_OK);
        assert_eq!(bits(got), bits(&flat(&out)), "step {k}");
    }
    assert!(flown.iter().any(|o| o[8].abs() > 1e-3), "the GP estimates");
    assert!(flown.iter().all(|o| o[11] > 0.0), "with its variance");
}

/// The core's compensated step with `estimator` on the manoeuvre, as Python's
/// `Autopilot.step` runs it.
fn core_flight(estimator: &mut dyn DisturbanceEstimator<f64>) -> Vec<Vec<f64>> {
    let autopilot = Autopilot::new(
        VehicleParams::paper(),
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; 8],
    )
    .unwrap();
    (0..STEPS)
        .map(|k| {
            let i = inputs(k);
            let input = EstimatorInput {
                time: k as f64 * DT,
                measurement: Measurement {
                    euler: Vector3::new(i[0], i[1], i[2]),
                    rates: Vector3::new(i[3], i[4], i[5]),
                    velocity: Vector3::new(i[6], i[7], i[8]),
                },
                command: Vector3::new(i[9], i[10], i[11]),
            };
            let s = compensated_step(&autopilot, estimator, &input, DT, OutputCheck::Unchecked)
                .unwrap();
            let o = s.output;
            let mut v = o.allocation.throttle.to_vec();
            for part in [
                s.estimate.mean,
                s.estimate.variance,
                o.rate_command,
                o.moment_command,
            ] {
                v.extend(part.iter());
            }
            v.push(o.thrust_command);
            v
        })
        .collect()
}

#[test]
fn observer_and_indi_fly_the_core_bit_for_bit() {
    let paper = VehicleParams::paper();
    let mut obs = DisturbanceObserver::new(&paper, Vector3::repeat(10.0)).unwrap();
    let expected = core_flight(&mut obs);
    let got = fly(&observer());
    assert_eq!(
        got.iter().map(|v| bits(v)).collect::<Vec<_>>(),
        expected.iter().map(|v| bits(v)).collect::<Vec<_>>()
    );
    assert!(
        got.iter().any(|o| o[8].abs() > 1e-3),
        "the observer estimates"
    );
    let mut estimator = IndiEstimator::new(&paper, 50.0, DT).unwrap();
    let expected = core_flight(&mut estimator);
    let got = fly(&indi());
    assert_eq!(
        got.iter().map(|v| bits(v)).collect::<Vec<_>>(),
        expected.iter().map(|v| bits(v)).collect::<Vec<_>>()
    );
}

#[test]
fn the_first_outputs_are_the_hover_trim_and_status_zero() {
    for config in [observer(), gpr()] {
        let res = resources(&resource::encode(&config));
        let slave = instantiate(&res, "hover", None);
        slave.initialise();
        let out = slave.outputs();
        let hover = out[0];
        assert!(hover > 0.2 && hover < 0.8, "{out:?}");
        assert!(out[..8].iter().all(|&t| (t - hover).abs() < 1e-12));
        assert!(out[8..].iter().all(|&v| v == 0.0));
        assert_eq!(slave.status(), 0);
    }
}

#[test]
fn a_step_size_other_than_the_period_is_refused_and_changes_nothing() {
    let res = resources(&resource::encode(&observer()));
    let slave = instantiate(&res, "wrong step", None);
    slave.initialise();
    assert_eq!(slave.step(&inputs(0), 0.0, DT), Fmi2Status::Ok);
    let before = slave.outputs();
    for h in [2.0 * DT, 0.5 * DT, 0.0, -DT, f64::NAN] {
        assert_eq!(slave.step(&inputs(1), DT, h), Fmi2Status::Error);
        let m = slave.last_message();
        assert_eq!(m.status, Fmi2Status::Error as c_int);
        assert_eq!(m.category, "logStatusError");
        assert_eq!(m.instance, "wrong step");
        assert!(
            m.text.contains("is not the control period dt = 0.001 s"),
            "{}",
            m.text
        );
        assert_eq!(bits(&slave.outputs()), bits(&before));
    }
    // Within the tolerance of floating-point communication points: accepted.
    let h = (1.0 + 1e-9) * DT;
    assert_ne!(h, DT);
    assert_eq!(slave.step(&inputs(1), DT, h), Fmi2Status::Ok);
    // The refused steps changed nothing: the flight is the one without them.
    let res2 = resources(&resource::encode(&observer()));
    let clean = instantiate(&res2, "clean", None);
    clean.initialise();
    clean.step(&inputs(0), 0.0, DT);
    clean.step(&inputs(1), DT, DT);
    assert_eq!(bits(&slave.outputs()), bits(&clean.outputs()));
}

#[test]
fn a_nan_input_is_discarded_with_the_safe_output_and_a_message_naming_it() {
    for config in [gpr(), observer(), indi()] {
        let res = resources(&resource::encode(&config));
        let slave = instantiate(&res, "nan", None);
        slave.initialise();
        for k in 0..5 {
            assert_eq!(slave.step(&inputs(k), k as f64 * DT, DT), Fmi2Status::Ok);
        }
        let last = slave.outputs();
        let mut bad = inputs(5);
        bad[4] = f64::NAN;
        assert_eq!(slave.step(&bad, 5.0 * DT, DT), Fmi2Status::Discard);
        let m = slave.last_message();
        assert_eq!(
            (m.status, m.category.as_str()),
            (Fmi2Status::Discard as c_int, "logStatusDiscard")
        );
        assert!(
            m.text.contains("input rates[2] (value reference 5) = NaN"),
            "{}",
            m.text
        );
        assert!(
            m.text
                .contains("a measurement is NaN or infinite (uamgpr status 8)"),
            "{}",
            m.text
        );
        assert_eq!(slave.status(), 8);
        let out = slave.outputs();
        assert_eq!(
            bits(&out[..8]),
            bits(&last[..8]),
            "the last valid throttles"
        );
        assert!(out[8..].iter().all(|&v| v == 0.0));
        let (mut terminated, mut time) = (0, 0.0);
        unsafe {
            assert_eq!(
                fmi2GetBooleanStatus(slave.c, 3, &mut terminated),
                Fmi2Status::Ok
            );
            assert_eq!(fmi2GetRealStatus(slave.c, 2, &mut time), Fmi2Status::Ok);
        }
        assert_eq!((terminated, time), (1, 5.0 * DT));
        let mut cmd = inputs(5);
        cmd[10] = f64::INFINITY;
        assert_eq!(slave.step(&cmd, 5.0 * DT, DT), Fmi2Status::Discard);
        assert!(
            slave
                .last_message()
                .text
                .contains("command[2] (value reference 11) = inf")
        );
        // Valid inputs again: the flight goes on.
        assert_eq!(slave.step(&inputs(5), 5.0 * DT, DT), Fmi2Status::Ok);
        assert_eq!(slave.status(), 0);
        unsafe { fmi2GetBooleanStatus(slave.c, 3, &mut terminated) };
        assert_eq!(terminated, 0);
    }
}

#[test]
fn rotor_health_is_applied_when_it_changes_and_a_refused_one_is_discarded() {
    for config in [gpr(), observer()] {
        let res = resources(&resource::encode(&config));
        let slave = instantiate(&res, "health", None);
        slave.initialise();
        assert_eq!(slave.step(&inputs(0), 0.0, DT), Fmi2Status::Ok);
        let healthy = slave.outputs();
        // Rotor 3 failed: its throttle goes to zero.
        assert_eq!(slave.set(&[VR_HEALTH_3], &[0.0]), Fmi2Status::Ok);
        assert_eq!(slave.step(&inputs(1), DT, DT), Fmi2Status::Ok);
        let failed = slave.outputs();
        assert_eq!(failed[2], 0.0);
        assert_ne!(bits(&failed), bits(&healthy));
        // All rotors failed: refused, with the health unchanged.
        let all: Vec<u32> = (13..=20).collect();
        assert_eq!(slave.set(&all, &[0.0; 8]), Fmi2Status::Ok);
        assert_eq!(slave.step(&inputs(2), 2.0 * DT, DT), Fmi2Status::Discard);
        assert_eq!(slave.status(), 14);
        assert!(
            slave.last_message().text.contains("invalid rotor health"),
            "{}",
            slave.last_message().text
        );
        assert_eq!(slave.set(&all, &[1.5; 8]), Fmi2Status::Ok);
        assert_eq!(slave.step(&inputs(2), 2.0 * DT, DT), Fmi2Status::Discard);
        assert!(
            slave
                .last_message()
                .text
                .contains("rotor_health[1] (value reference 13) = 1.5")
        );
        // Back to one failed rotor: flies on.
        let mut one = [1.0; 8];
        one[2] = 0.0;
        assert_eq!(slave.set(&all, &one), Fmi2Status::Ok);
        assert_eq!(slave.step(&inputs(2), 2.0 * DT, DT), Fmi2Status::Ok);
        assert_eq!(slave.outputs()[2], 0.0);
    }
}

const VR_HEALTH_3: u32 = 15;

#[test]
fn unknown_references_and_wrong_types_are_refused_by_name() {
    let res = resources(&resource::encode(&observer()));
    let slave = instantiate(&res, "refs", None);
    slave.initialise();
    let (s, v) = slave.get(&[21, 99]);
    assert_eq!(s, Fmi2Status::Error);
    assert!(v.iter().all(|x| x.is_nan()), "nothing written");
    assert!(
        slave
            .last_message()
            .text
            .contains("fmi2GetReal: value reference 99 is no variable")
    );
    assert_eq!(slave.set(&[1, 21], &[0.3, 0.5]), Fmi2Status::Error);
    assert!(
        slave
            .last_message()
            .text
            .contains("throttle[1] (value reference 21) is an output")
    );
    assert_eq!(slave.get(&[1]).1, vec![0.0], "nothing set");
    assert_eq!(slave.get(&[42]).0, Fmi2Status::Error);
    assert!(
        slave
            .last_message()
            .text
            .contains("status (value reference 42) is an Integer")
    );
    let mut i = 0;
    let s = unsafe { fmi2GetInteger(slave.c, [5u32].as_ptr(), 1, &mut i) };
    assert_eq!(s, Fmi2Status::Error);
    assert!(
        slave
            .last_message()
            .text
            .contains("rates[2] (value reference 5) is not an Integer")
    );
    let mut b = 0;
    let s = unsafe { fmi2GetBoolean(slave.c, [7u32].as_ptr(), 1, &mut b) };
    assert_eq!(s, Fmi2Status::Error);
    assert!(
        slave
            .last_message()
            .text
            .contains("velocity[1] (value reference 7): this FMU has no Boolean")
    );
    assert_eq!(
        unsafe { fmi2GetBoolean(slave.c, core::ptr::null(), 0, &mut b) },
        Fmi2Status::Ok
    );
    assert_eq!(
        slave.set(&[0], &[2e-3]),
        Fmi2Status::Error,
        "dt is fixed after initialisation"
    );
    assert!(
        slave
            .last_message()
            .text
            .contains("dt (value reference 0) is a fixed parameter")
    );
    let categories = [c"logEverything".as_ptr()];
    assert_eq!(
        unsafe { fmi2SetDebugLogging(slave.c, 1, 1, categories.as_ptr()) },
        Fmi2Status::Error
    );
    assert!(
        slave
            .last_message()
            .text
            .contains("unknown log category \"logEverything\"")
    );
    assert_eq!(
        unsafe { fmi2GetReal(core::ptr::null_mut(), [1u32].as_ptr(), 1, &mut 0.0) },
        Fmi2Status::Error
    );
}

#[test]
fn calls_out_of_phase_and_unsupported_functions_are_refused() {
    let res = resources(&resource::encode(&indi()));
    let slave = instantiate(&res, "phases", None);
    assert_eq!(
        unsafe { fmi2DoStep(slave.c, 0.0, DT, 1) },
        Fmi2Status::Error
    );
    assert!(
        slave
            .last_message()
            .text
            .contains("fmi2DoStep: not allowed while the instance is instantiated")
    );
    assert_eq!(slave.get(&[21]).0, Fmi2Status::Error);
    let mut state = core::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2GetFMUstate(slave.c, &mut state) },
        Fmi2Status::Error
    );
    assert!(
        slave
            .last_message()
            .text
            .contains("fmi2GetFMUstate: not supported")
    );
    assert_eq!(unsafe { fmi2SetTime(slave.c, 0.0) }, Fmi2Status::Error);
    assert!(slave.last_message().text.contains("co-simulation only"));
    // dt set before initialisation: INDI is rebuilt for it, and steps at it.
    assert_eq!(slave.set(&[0], &[-1.0]), Fmi2Status::Error);
    assert_eq!(slave.set(&[0], &[2e-3]), Fmi2Status::Ok);
    slave.initialise();
    assert_eq!(slave.step(&inputs(0), 0.0, DT), Fmi2Status::Error);
    assert_eq!(slave.step(&inputs(0), 0.0, 2e-3), Fmi2Status::Ok);
    assert_eq!(unsafe { fmi2Terminate(slave.c) }, Fmi2Status::Ok);
    assert_eq!(
        unsafe { fmi2DoStep(slave.c, 2e-3, 2e-3, 1) },
        Fmi2Status::Error
    );
    assert!(
        slave
            .last_message()
            .text
            .contains("not allowed while the instance is terminated")
    );
    assert_eq!(slave.set(&[1], &[0.0]), Fmi2Status::Error);
    // Reset: back to the period of the file and the start values.
    assert_eq!(unsafe { fmi2Reset(slave.c) }, Fmi2Status::Ok);
    slave.initialise();
    assert_eq!(slave.get(&[0, 13]).1, vec![DT, 1.0]);
    assert_eq!(slave.step(&inputs(0), 0.0, DT), Fmi2Status::Ok);
}

#[test]
fn two_instances_are_independent() {
    let res = resources(&resource::encode(&gpr()));
    let a = instantiate(&res, "a", None);
    let b = instantiate(&res, "b", None);
    let alone = instantiate(&res, "alone", None);
    for s in [&a, &b, &alone] {
        s.initialise();
    }
    let mut other = inputs(0);
    other[9] = -0.2;
    for k in 0..50 {
        let t = k as f64 * DT;
        assert_eq!(a.step(&inputs(k), t, DT), Fmi2Status::Ok);
        assert_eq!(b.step(&other, t, DT), Fmi2Status::Ok);
        assert_eq!(alone.step(&inputs(k), t, DT), Fmi2Status::Ok);
    }
    assert_eq!(bits(&a.outputs()), bits(&alone.outputs()));
    assert_ne!(bits(&a.outputs()), bits(&b.outputs()));
    // Freeing one leaves the other flying.
    drop(b);
    assert_eq!(a.step(&inputs(50), 0.05, DT), Fmi2Status::Ok);
}

#[test]
fn bad_resources_refuse_to_instantiate_with_a_message() {
    let good = resource::encode(&gpr());
    // One byte of a model changed, the file's closing hash recomputed: the models' own
    // SHA-256 (uamgpr_init) refuses it.
    let mut config = resource::parse(&good).unwrap();
    let ControllerConfig::Gpr(g) = &mut config.controller else {
        unreachable!()
    };
    g.models[1].alpha[3] = f64::from_bits(g.models[1].alpha[3].to_bits() ^ 1);
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (
            {
                let mut b = good.clone();
                b[300] ^= 0x10;
                b
            },
            "closing SHA-256 does not match",
        ),
        (
            good[..good.len() - 100].to_vec(),
            "closing SHA-256 does not match",
        ),
        (b"not a config".to_vec(), "magic"),
        (
            resource::encode(&config),
            "do not hash to config.sha256: corrupted, edited or mismatched data (status 15)",
        ),
        (
            resource::encode(&FmuConfig {
                dt: -1.0,
                ..observer()
            }),
            "the period must be finite and positive",
        ),
        (
            {
                let mut c = observer();
                c.vehicle.inertia[1] = 0.0;
                resource::encode(&c)
            },
            "inertia[1] must be strictly positive",
        ),
    ];
    for (bytes, expected) in cases {
        let res = resources(&bytes);
        let slave = instantiate(&res, "bad", None);
        assert!(slave.c.is_null(), "{expected}");
        let m = slave.last_message();
        assert_eq!(m.status, Fmi2Status::Error as c_int);
        assert!(m.text.starts_with("fmi2Instantiate: "), "{}", m.text);
        assert!(
            m.text.contains(expected),
            "{} (expected {expected:?})",
            m.text
        );
    }
    let res = resources(&good);
    let slave = instantiate(
        &res,
        "guid",
        Some(c"{00000000-0000-0000-0000-000000000000}"),
    );
    assert!(slave.c.is_null());
    assert!(
        slave
            .last_message()
            .text
            .contains("the modelDescription.xml and the resources come from different FMUs")
    );
    let missing = resources(&good);
    std::fs::remove_file(missing.dir.join("resources").join(RESOURCE_FILE)).unwrap();
    let slave = instantiate(&missing, "missing", None);
    assert!(slave.c.is_null());
    assert!(slave.last_message().text.contains("cannot read"));
}

#[test]
fn the_configuration_file_round_trips() {
    for config in [gpr(), observer(), indi()] {
        let bytes = resource::encode(&config);
        let back = resource::parse(&bytes).unwrap();
        assert_eq!(resource::encode(&back), bytes);
        assert_eq!(back.controller, config.controller);
        let mut longer = bytes[..bytes.len() - 32].to_vec();
        longer.extend([0; 8]);
        use sha2::Digest;
        let digest = sha2::Sha256::digest(&longer);
        longer.extend(digest);
        assert!(
            resource::parse(&longer)
                .unwrap_err()
                .contains("8 bytes after the end")
        );
    }
}
