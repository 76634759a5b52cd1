//! `cargo bench -p uam-core --bench core`: one autopilot step (outer + inner loop +
//! allocation, no estimator), one RK4 plant step, and allocation alone, in f64 and f32.
//! Target (issue 2): autopilot step ≤ 0.3 µs in f64.

use divan::black_box;
use nalgebra::Vector3;
use uam_core::environment::{Constant, Disturbance, Dryden, DrydenConfig, MeanWind, W20_MODERATE};
use uam_core::estimation::NoEstimate;
use uam_core::sim::{ClosedLoop, FlightPlan, StepCommand};
use uam_core::vehicle::RotorAero;
use uam_core::vehicle::SensorConfig;
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Measurement, NUM_ROTORS, Plant, PlantState, Real,
    VehicleParams, Wrench,
};

fn main() {
    divan::main();
}

fn autopilot<T: Real>(method: AllocationMethod) -> Autopilot<T> {
    Autopilot::new(
        VehicleParams::paper(),
        AutopilotGains::paper(),
        method,
        [false; NUM_ROTORS],
    )
    .unwrap()
}

fn measurement<T: Real>() -> Measurement<T> {
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    Measurement {
        euler: Vector3::new(c(0.1), c(-0.05), c(0.2)),
        rates: Vector3::new(c(0.05), c(0.02), c(-0.01)),
        velocity: Vector3::new(c(1.0), c(0.0), c(0.1)),
    }
}

/// Time one autopilot step of `ap` flying `command` from the standard measurement.
fn bench_step<T: Real>(bencher: divan::Bencher, ap: &Autopilot<T>, command: Vector3<T>) {
    let m = measurement::<T>();
    bencher.bench_local(|| {
        ap.step(
            black_box(&m),
            black_box(&command),
            black_box(&Vector3::zeros()),
        )
    });
}

/// A 10 deg roll and pitch step with the yaw held: no rotor saturates.
fn command<T: Real>() -> Vector3<T> {
    Vector3::new(
        nalgebra::convert(0.17),
        nalgebra::convert(0.17),
        nalgebra::convert(0.2),
    )
}

#[divan::bench(types = [f64, f32])]
fn autopilot_step<T: Real>(bencher: divan::Bencher) {
    bench_step(
        bencher,
        &autopilot::<T>(AllocationMethod::SaturationAware),
        command(),
    );
}

/// A 30 deg yaw step as well: the yaw moment saturates and the bounded least squares runs.
#[divan::bench]
fn autopilot_step_saturated(bencher: divan::Bencher) {
    let ap = autopilot::<f64>(AllocationMethod::SaturationAware);
    bench_step(bencher, &ap, Vector3::new(0.17, 0.17, 0.72));
}

#[divan::bench(types = [f64, f32])]
fn autopilot_step_pseudo_inverse<T: Real>(bencher: divan::Bencher) {
    bench_step(
        bencher,
        &autopilot::<T>(AllocationMethod::PseudoInverse),
        command(),
    );
}

/// A wrench beyond the rotors' reach: the bounded least-squares path.
#[divan::bench]
fn allocate_saturated(bencher: divan::Bencher) {
    let ap = autopilot::<f64>(AllocationMethod::SaturationAware);
    let w = Wrench {
        thrust: -6000.0,
        moment: Vector3::new(2500.0, -4000.0, 300.0),
    };
    bencher.bench_local(|| ap.allocator().allocate(black_box(&w)));
}

#[divan::bench(types = [f64, f32])]
fn plant_rk4_step<T: Real>(bencher: divan::Bencher) {
    let plant = Plant::<T>::new(VehicleParams::paper(), [false; NUM_ROTORS]).unwrap();
    let half = nalgebra::convert::<f64, T>(0.5);
    let dt = nalgebra::convert::<f64, T>(1e-3);
    let mut state = PlantState::at_rest(half);
    state.rates = Vector3::new(half, -half, half) * nalgebra::convert::<f64, T>(0.1);
    let throttle = [half; NUM_ROTORS];
    bencher.bench_local(|| {
        let mut s = state;
        plant
            .step(
                black_box(&mut s),
                black_box(&throttle),
                &uam_core::vehicle::Exogenous::none(),
                dt,
            )
            .map(|_| s)
    });
}

fn case1_loop(windy: bool) -> ClosedLoop<f64> {
    let params = VehicleParams::<f64>::paper();
    let mut plant = Plant::new(params, [false; NUM_ROTORS]).unwrap();
    if windy {
        plant = plant.with_aero(RotorAero::air_taxi()).unwrap();
    }
    let cl = ClosedLoop::new(plant, autopilot(AllocationMethod::SaturationAware), 1e-3, 1).unwrap();
    if windy {
        cl.with_sensors(SensorConfig {
            gyro_noise_density: 0.008f64.to_radians(),
            gyro_bias_random_walk: 1e-5,
            gyro_bias: Vector3::zeros(),
            attitude_noise: 0.05f64.to_radians(),
            attitude_bias: Vector3::zeros(),
            delay_steps: 0,
            seed: 1,
        })
        .unwrap()
    } else {
        cl
    }
}

fn fly_case1<D: Disturbance<f64> + Copy>(
    bencher: divan::Bencher,
    cl: &ClosedLoop<f64>,
    disturbance: D,
) {
    let steps = [StepCommand {
        time: 0.0,
        euler: Vector3::new(0.1745, 0.1745, 0.0),
    }];
    bencher.bench_local(|| {
        let mut state = cl.hover_state();
        let mut d = disturbance;
        d.reset();
        let mut last = 0.0;
        cl.run(
            &mut state,
            &FlightPlan::commands(&steps),
            10_000,
            &mut d,
            &mut NoEstimate,
            |s| last = s.euler.x,
        )
        .map(|()| last)
    });
}

/// The paper's case 1 for 10 s at 1 kHz with RK4, samples discarded: the core's share of
/// `uamgpr.simulate`.
#[divan::bench(sample_count = 20)]
fn closed_loop_case1_10s(bencher: divan::Bencher) {
    let d = Vector3::new(50f64, 50.0, 0.0).map(f64::to_radians);
    fly_case1(bencher, &case1_loop(false), Constant::new(d).unwrap());
}

/// The same flight with rotor aerodynamics, mean wind, moderate Dryden turbulence and
/// noisy sensors.
#[divan::bench(sample_count = 20)]
fn closed_loop_case1_10s_turbulence(bencher: divan::Bencher) {
    let cl = case1_loop(true);
    let turbulence = DrydenConfig {
        altitude: 30.0,
        wind_speed_20ft: W20_MODERATE,
        airspeed: 10.0,
        min_airspeed: 1.0,
        direction: core::f64::consts::PI,
        seed: 2,
    };
    let conditions = (
        MeanWind::new(Vector3::new(-10.0, 0.0, 0.0)).unwrap(),
        Dryden::new(turbulence, cl.integration_step()).unwrap(),
    );
    fly_case1(bencher, &cl, conditions);
}
