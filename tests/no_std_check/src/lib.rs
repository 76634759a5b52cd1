//! Links uam-core into a `no_std` static library with no allocator, in f32 as a
//! microcontroller would run it: a control step and a plant step, and a whole closed-loop
//! flight with rotor aerodynamics, mean wind, a gust, Dryden turbulence, noisy delayed
//! sensors and a rotor fault.
#![no_std]

use core::panic::PanicInfo;
use nalgebra::Vector3;
use uam_core::aero::RotorAero;
use uam_core::disturbance::{Dryden, DrydenConfig, Exogenous, Gust, GustShape, MeanWind};
use uam_core::estimator::DisturbanceObserver;
use uam_core::sensors::SensorConfig;
use uam_core::simulation::{ClosedLoop, Event, FlightPlan, StepCommand, TimedEvent};
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Measurement, Plant, PlantState, VehicleParams,
};

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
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
        wind_speed_20ft: uam_core::disturbance::W20_MODERATE as f32,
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
