//! Links a control step and a plant step of uam-core into a `no_std` static library
//! with no allocator, in f32 as a microcontroller would run it.
#![no_std]

use core::panic::PanicInfo;
use nalgebra::Vector3;
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Measurement, Plant, PlantState, VehicleParams,
};

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// One control step and one plant step; returns the first throttle or -1 on error.
#[unsafe(no_mangle)]
pub extern "C" fn uam_step(roll: f32, pitch: f32) -> f32 {
    let params = VehicleParams::<f32>::paper();
    let Ok(ap) = Autopilot::new(
        params,
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; 8],
    ) else {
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
            &Vector3::zeros(),
            1e-3,
        )
        .is_err()
    {
        return -1.0;
    }
    state.rotors[0]
}
