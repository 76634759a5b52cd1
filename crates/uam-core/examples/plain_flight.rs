//! The plain case-1 flight for an instruction count (issue 19): 10 s at 1 kHz with RK4,
//! 10 000 autopilot steps through `ClosedLoop::run`, no estimator, samples discarded.
//!
//! ```bash
//! cargo build --release -p uam-core --example plain_flight
//! valgrind --tool=callgrind target/release/examples/plain_flight 0   # set-up only
//! valgrind --tool=callgrind target/release/examples/plain_flight 1   # set-up and one flight
//! ```
//! The difference of the two totals is the flight's instruction count.

use nalgebra::Vector3;
use uam_core::environment::Constant;
use uam_core::estimation::NoEstimate;
use uam_core::sim::{ClosedLoop, FlightPlan, StepCommand};
use uam_core::{AllocationMethod, Autopilot, AutopilotGains, NUM_ROTORS, Plant, VehicleParams};

fn main() {
    let flights: u32 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1);
    let params = VehicleParams::<f64>::paper();
    let plant = Plant::new(params, [false; NUM_ROTORS]).expect("plant");
    let autopilot = Autopilot::new(
        params,
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; NUM_ROTORS],
    )
    .expect("autopilot");
    let cl = ClosedLoop::new(plant, autopilot, 1e-3, 1).expect("closed loop");
    let steps = [StepCommand {
        time: 0.0,
        euler: Vector3::new(0.1745, 0.1745, 0.0),
    }];
    let d = Vector3::new(50f64, 50.0, 0.0).map(f64::to_radians);
    let mut last = 0.0;
    for _ in 0..flights {
        let mut state = cl.hover_state();
        let mut disturbance = Constant::new(d).expect("disturbance");
        cl.run(
            &mut state,
            &FlightPlan::commands(&steps),
            10_000,
            &mut disturbance,
            &mut NoEstimate,
            |s| last = s.euler.x,
        )
        .expect("flight");
    }
    println!("{last}");
}
