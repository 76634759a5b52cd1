//! Links uam-core into a `no_std` static library with no allocator, in f32 as a
//! microcontroller would run it: a control step and a plant step, a whole closed-loop
//! flight with rotor aerodynamics, mean wind, a gust, Dryden turbulence, noisy delayed
//! sensors and a rotor fault, and the GP compensator of an exported model
//! (`model/uamgpr_model.rs`, written by `uamgpr export --dtype f32` from the checked-in
//! model files, see `regenerate.py`): loaded at start-up with the hash check of
//! `uam_core::compensator`, then flown.
//!
//! `no_std` except under `cargo test`, whose tests compare the crate's predictions with
//! the golden values Python's core model gave (`src/golden.rs`), bit for bit.
#![cfg_attr(not(test), no_std)]

use nalgebra::{SVector, Vector3};
use uam_core::environment::{Dryden, DrydenConfig, Gust, GustShape, MeanWind};
use uam_core::estimation::{
    DisturbanceEstimator, DisturbanceObserver, EstimatorInput, GpEstimator,
};
use uam_core::gp::GaussianProcess;
use uam_core::sim::{ClosedLoop, Event, FlightPlan, StepCommand, TimedEvent};
use uam_core::vehicle::Exogenous;
use uam_core::vehicle::RotorAero;
use uam_core::vehicle::SensorConfig;
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Error, Measurement, Plant, PlantState,
    VehicleParams,
};

include!("../model/uamgpr_model.rs");

#[cfg(not(test))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

/// Points each model holds: the exported models' n.
pub const CAPACITY: usize = 50;
/// One exported axis model.
pub type Model = GaussianProcess<f32, CAPACITY, { uamgpr_model::INPUTS }>;
/// The compensator: three models and their features.
pub type Compensator = GpEstimator<f32, CAPACITY, { uamgpr_model::INPUTS }>;

/// The start-up check: the exported data hash to the exported SHA-256, each model passes
/// `from_parts`; then the compensator with the exported features.
pub fn load_compensator() -> Result<Compensator, Error> {
    let models = uam_core::compensator::load_compensator::<f32, CAPACITY, { uamgpr_model::INPUTS }>(
        &uamgpr_model::MODELS,
        &uamgpr_model::FEATURES,
        uamgpr_model::SHA256,
    )?;
    GpEstimator::new(models, &uamgpr_model::FEATURES, uamgpr_model::WITH_VARIANCE)?
        .with_actuator_lag(uamgpr_model::FEATURE_ACTUATOR_TIME_CONSTANT)
}

/// The autopilot of the exported vehicle and gains.
pub fn exported_autopilot() -> Result<Autopilot<f32>, Error> {
    Autopilot::new(
        uamgpr_model::VEHICLE,
        uamgpr_model::GAINS,
        AllocationMethod::SaturationAware,
        [false; 8],
    )
}

/// The state a flight computer keeps for the compensated autopilot.
pub struct CompensatedAutopilot {
    /// The autopilot.
    pub autopilot: Autopilot<f32>,
    /// The GP compensator.
    pub compensator: Compensator,
}

/// Start-up, then one compensated control step at the given attitude, commanding
/// (0.1, 0.1, 0) rad; returns the first throttle, or -1 when the start-up check or the
/// step fails.
#[unsafe(no_mangle)]
pub extern "C" fn uam_compensated_step(roll: f32, pitch: f32) -> f32 {
    let (Ok(autopilot), Ok(compensator)) = (exported_autopilot(), load_compensator()) else {
        return -1.0;
    };
    let mut state = CompensatedAutopilot {
        autopilot,
        compensator,
    };
    let measurement = Measurement {
        euler: Vector3::new(roll, pitch, 0.0),
        rates: Vector3::zeros(),
        velocity: Vector3::zeros(),
    };
    let input = EstimatorInput {
        time: 0.0,
        measurement,
        command: Vector3::new(0.1, 0.1, 0.0),
    };
    let Ok(estimate) = state.compensator.estimate(&input) else {
        return -1.0;
    };
    let Ok(out) = state
        .autopilot
        .step(&measurement, &input.command, &estimate.mean)
    else {
        return -1.0;
    };
    if state
        .compensator
        .update(&input, &estimate, &out.allocation.achieved.moment, 1e-3)
        .is_err()
    {
        return -1.0;
    }
    out.allocation.throttle[0]
}

/// Mean and latent variance of the exported `axis` model (0 p, 1 q, 2 r) at the raw
/// input `x`; NaN when the start-up check fails or `axis` is out of range.
#[unsafe(no_mangle)]
pub extern "C" fn uam_gp_predict(axis: u32, x: &[f32; uamgpr_model::INPUTS], var: &mut f32) -> f32 {
    let Ok(compensator) = load_compensator() else {
        return f32::NAN;
    };
    let Some(model) = compensator.models().get(axis as usize) else {
        return f32::NAN;
    };
    let (m, v) = model.mean_and_variance(&SVector::from(*x), uam_core::gp::VarianceKind::Latent);
    *var = v;
    m
}

/// The paper's autopilot for `params`, saturation-aware allocation, every rotor working.
fn autopilot(params: VehicleParams<f32>) -> Option<Autopilot<f32>> {
    Autopilot::new(
        params,
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; 8],
    )
    .ok()
}

/// One control step and one plant step; returns the first throttle or -1 on error.
#[unsafe(no_mangle)]
pub extern "C" fn uam_step(roll: f32, pitch: f32) -> f32 {
    let params = VehicleParams::<f32>::paper();
    let Some(ap) = autopilot(params) else {
        return -1.0;
    };
    let m = Measurement {
        euler: Vector3::new(roll, pitch, 0.0),
        rates: Vector3::zeros(),
        velocity: Vector3::zeros(),
    };
    let Ok(out) = ap.step(&m, &Vector3::new(0.1, 0.1, 0.0), &Vector3::zeros()) else {
        return -1.0;
    };
    let Ok(plant) = Plant::new(params, [false; 8]) else {
        return -1.0;
    };
    let mut state = PlantState::at_rest(0.5);
    if plant
        .step(
            &mut state,
            &out.allocation.throttle,
            &Exogenous::none(),
            1e-3,
        )
        .is_err()
    {
        return -1.0;
    }
    state.rotors[0]
}

/// One second of flight in turbulence with noisy sensors, an observer and a rotor
/// fault; returns the final roll (rad) or NaN on error.
#[unsafe(no_mangle)]
pub extern "C" fn uam_turbulent_flight(seed: u64) -> f32 {
    let params = VehicleParams::<f32>::paper();
    let Some(ap) = autopilot(params) else {
        return f32::NAN;
    };
    let Ok(plant) = Plant::new(params, [false; 8]).and_then(|p| p.with_aero(RotorAero::air_taxi()))
    else {
        return f32::NAN;
    };
    let sensors = SensorConfig {
        gyro_noise_density: 1.4e-4,
        gyro_bias_random_walk: 1e-5,
        gyro_bias: Vector3::zeros(),
        attitude_noise: 1e-3,
        attitude_bias: Vector3::zeros(),
        delay_steps: 2,
        seed,
    };
    let Ok(cl) = ClosedLoop::new(plant, ap, 1e-3, 1).and_then(|c| c.with_sensors(sensors)) else {
        return f32::NAN;
    };
    let turbulence = DrydenConfig {
        altitude: 30.0,
        wind_speed_20ft: uam_core::environment::W20_MODERATE as f32,
        airspeed: 10.0,
        min_airspeed: 1.0,
        direction: core::f32::consts::PI,
        seed,
    };
    let (Ok(wind), Ok(gust), Ok(dryden)) = (
        MeanWind::new(Vector3::new(-10.0, 0.0, 0.0)),
        Gust::new(
            GustShape::RampHold,
            0.2,
            Vector3::new(0.0, 3.0, 0.0),
            Vector3::repeat(20.0),
            10.0,
        ),
        Dryden::new(turbulence, cl.integration_step()),
    ) else {
        return f32::NAN;
    };
    let mut conditions = (wind, (gust, dryden));
    let Ok(mut observer) = DisturbanceObserver::new(&params, Vector3::repeat(20.0)) else {
        return f32::NAN;
    };
    let commands = [StepCommand {
        time: 0.0,
        euler: Vector3::new(0.1, 0.1, 0.0),
    }];
    let events = [TimedEvent {
        time: 0.5,
        event: Event::RotorFault {
            rotor: 0,
            health: 0.5,
            detection_delay: 0.2,
        },
    }];
    let plan = FlightPlan {
        commands: &commands,
        events: &events,
    };
    let mut state = cl.hover_state();
    match cl.run(
        &mut state,
        &plan,
        1000,
        &mut conditions,
        &mut observer,
        |_| {},
    ) {
        Ok(()) => state.euler().x,
        Err(_) => f32::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_core::Problem;
    use uam_core::gp::{ModelParts, VarianceKind};

    include!("golden.rs");

    #[test]
    fn the_exported_model_predicts_the_golden_values_bit_for_bit() {
        let compensator = load_compensator().expect("the exported model passes the start-up check");
        for (axis, model) in compensator.models().iter().enumerate() {
            assert_eq!(model.len(), CAPACITY);
            for k in 0..GOLDEN_QUERIES_PER_AXIS {
                let x = SVector::from(GOLDEN_QUERIES[axis][k].map(f32::from_bits));
                let (mean, var) = model.mean_and_variance(&x, VarianceKind::Latent);
                assert_eq!(
                    mean.to_bits(),
                    GOLDEN_MEAN[axis][k],
                    "mean, axis {axis}, query {k}"
                );
                assert_eq!(
                    var.to_bits(),
                    GOLDEN_VARIANCE[axis][k],
                    "variance, axis {axis}, query {k}"
                );
                assert_eq!(model.mean(&x).to_bits(), GOLDEN_MEAN[axis][k]);
            }
        }
        // Through the C entry point too.
        let mut var = 0.0;
        let x = GOLDEN_QUERIES[1][5].map(f32::from_bits);
        assert_eq!(uam_gp_predict(1, &x, &mut var).to_bits(), GOLDEN_MEAN[1][5]);
        assert_eq!(var.to_bits(), GOLDEN_VARIANCE[1][5]);
        assert!(uam_gp_predict(3, &x, &mut var).is_nan());
        let throttle = uam_compensated_step(0.0, 0.0);
        assert!((0.0..=1.0).contains(&throttle), "{throttle}");
    }

    /// The exported models with one bit of one number flipped.
    fn check_with_flip(axis: usize, what: &str, index: usize) -> Result<(), Error> {
        let m = &uamgpr_model::MODELS[axis];
        let mut factor = [0.0f32; CAPACITY * CAPACITY];
        let mut alpha = [0.0f32; CAPACITY];
        let mut inputs = [[0.0f32; uamgpr_model::INPUTS]; CAPACITY];
        factor.copy_from_slice(m.cholesky_factor);
        alpha.copy_from_slice(m.alpha);
        inputs.copy_from_slice(m.inputs);
        let flip = |v: &mut f32| *v = f32::from_bits(v.to_bits() ^ 1);
        match what {
            "factor" => flip(&mut factor[index]),
            "alpha" => flip(&mut alpha[index]),
            _ => flip(&mut inputs[index / uamgpr_model::INPUTS][index % uamgpr_model::INPUTS]),
        }
        let mut models = uamgpr_model::MODELS;
        models[axis] = ModelParts {
            inputs: &inputs,
            cholesky_factor: &factor,
            alpha: &alpha,
            ..*m
        };
        uam_core::compensator::load_compensator::<f32, CAPACITY, { uamgpr_model::INPUTS }>(
            &models,
            &uamgpr_model::FEATURES,
            uamgpr_model::SHA256,
        )
        .map(|_| ())
    }

    #[test]
    fn a_corrupted_or_mismatched_model_is_refused_at_start_up() {
        let refused = Err(Error::invalid("sha256", Problem::Inconsistent));
        assert_eq!(check_with_flip(0, "alpha", 7), refused);
        assert_eq!(check_with_flip(1, "factor", 0), refused);
        assert_eq!(check_with_flip(2, "inputs", 100), refused);
        // Other features than the ones exported: the same data, another hash.
        let mut features = uamgpr_model::FEATURES;
        features.swap(0, 1);
        let other = uam_core::compensator::load_compensator::<
            f32,
            CAPACITY,
            { uamgpr_model::INPUTS },
        >(&uamgpr_model::MODELS, &features, uamgpr_model::SHA256);
        assert_eq!(other.map(|_| ()), refused);
        // A model of fewer inputs than features, and a garbled hash string.
        let wrong =
            uam_core::compensator::load_compensator::<f32, CAPACITY, { uamgpr_model::INPUTS }>(
                &uamgpr_model::MODELS,
                &uamgpr_model::FEATURES[..3],
                uamgpr_model::SHA256,
            );
        assert_eq!(
            wrong.map(|_| ()),
            Err(Error::invalid("features", Problem::WrongSize))
        );
        let garbled =
            uam_core::compensator::load_compensator::<f32, CAPACITY, { uamgpr_model::INPUTS }>(
                &uamgpr_model::MODELS,
                &uamgpr_model::FEATURES,
                &uamgpr_model::SHA256[1..],
            );
        assert_eq!(
            garbled.map(|_| ()),
            Err(Error::invalid("sha256", Problem::WrongSize))
        );
    }

    #[test]
    fn state_sizes() {
        // The RAM a flight computer keeps for the compensated autopilot (docs/flight-computer.md, size and time budget).
        let model = core::mem::size_of::<Model>();
        let compensator = core::mem::size_of::<Compensator>();
        let autopilot = core::mem::size_of::<Autopilot<f32>>();
        let total = core::mem::size_of::<CompensatedAutopilot>();
        println!(
            "size_of: Model {model} B, Compensator {compensator} B, Autopilot<f32> {autopilot} B, CompensatedAutopilot {total} B"
        );
        // The factor alone is CAP² f32.
        assert!(model >= 4 * CAPACITY * CAPACITY);
        assert!(compensator >= 3 * model && total >= compensator + autopilot);
    }
}
