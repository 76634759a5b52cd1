//! A counting global allocator shows that a control step and a plant step allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use uam_core::environment::{
    Constant, Dryden, DrydenConfig, Gust, GustShape, MeanWind, W20_MODERATE,
};
use uam_core::estimation::{
    DisturbanceObserver, GpEstimator, HybridEstimator, LearningConfig, NoEstimate, PAPER_FEATURES,
    Removal,
};
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation};
use uam_core::sim::{ClosedLoop, Event, FlightPlan, StepCommand, TimedEvent};
use uam_core::vehicle::Exogenous;
use uam_core::vehicle::SensorConfig;
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Measurement, NUM_ROTORS, Plant, VehicleParams,
    Wrench,
};
use uam_core::{PayloadChange, vehicle::RotorAero};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

std::thread_local! {
    /// Set on the test's own thread while it measures: the test harness's other threads
    /// allocate too, and must not be counted.
    static MEASURING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

// SAFETY-free wrapper: forwards to the system allocator and counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if MEASURING.try_with(std::cell::Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn control_and_plant_steps_do_not_allocate() {
    let params = VehicleParams::<f64>::paper();
    let ap = Autopilot::new(
        params,
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; NUM_ROTORS],
    )
    .unwrap();
    let plant = Plant::new(params.with_inertia_scaled(1.3), [false; NUM_ROTORS]).unwrap();
    let cl = ClosedLoop::new(plant, ap, 1e-3, 1).unwrap();
    let mut constant = Constant::new(Vector3::new(0.8, 0.8, 0.0)).unwrap();
    let steps = [StepCommand {
        time: 0.0,
        euler: Vector3::new(0.3, -0.3, 0.5),
    }];
    let plan = FlightPlan::commands(&steps);
    let mut state = cl.hover_state();
    let m = Measurement {
        euler: Vector3::new(0.2, 0.1, 0.0),
        rates: Vector3::new(0.1, 0.0, 0.3),
        velocity: Vector3::zeros(),
    };

    MEASURING.with(|m| m.set(true));
    // The counter sees an allocation on this thread (so a zero below means something).
    let probe = ALLOCATIONS.load(Ordering::SeqCst);
    drop(std::hint::black_box(vec![0u8; 16]));
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), probe + 1);
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    // A saturating command exercises the bounded least-squares path too.
    let out = ap
        .step(&m, &Vector3::new(0.5, 0.5, 1.0), &Vector3::zeros())
        .unwrap();
    let _ = ap
        .allocator()
        .allocate(&Wrench {
            thrust: -9000.0,
            moment: Vector3::new(5000.0, -9000.0, 400.0),
        })
        .unwrap();
    plant
        .step(
            &mut state,
            &out.allocation.throttle,
            &Exogenous::none(),
            1e-3,
        )
        .unwrap();
    let mut count = 0usize;
    cl.run(
        &mut state,
        &plan,
        2000,
        &mut constant,
        &mut NoEstimate,
        |_| count += 1,
    )
    .unwrap();
    // The estimators run allocation-free too: Chen's observer, and a GP per axis
    // (fitted in the core, N = 20, D = 7, with the variance).
    let mut observer = DisturbanceObserver::new(&params, Vector3::repeat(10.0)).unwrap();
    cl.run(&mut state, &plan, 500, &mut constant, &mut observer, |_| {
        count += 1
    })
    .unwrap();
    let mut x = [[0.0; 7]; 20];
    let mut y = [0.0; 20];
    for (i, (xi, yi)) in x.iter_mut().zip(y.iter_mut()).enumerate() {
        for (k, v) in xi.iter_mut().enumerate() {
            *v = ((i * 7 + k) as f64 * 0.37).sin();
        }
        *yi = 0.8 + 0.1 * xi[3];
    }
    let hyper = Hyperparameters {
        kernel: Kernel::Isotropic { length_scale: 1.5 },
        signal_variance: 1.0,
        noise_variance: 1e-4,
    };
    let gp = GaussianProcess::<f64, 24, 7>::fit(
        &x,
        &y,
        hyper,
        Normalisation::standardise(&x, &y).unwrap(),
    )
    .unwrap();
    let mut gpr =
        GpEstimator::new([gp.clone(), gp.clone(), gp.clone()], &PAPER_FEATURES, true).unwrap();
    cl.run(&mut state, &plan, 500, &mut constant, &mut gpr, |_| {
        count += 1
    })
    .unwrap();
    // GP + observer learning in flight: the window slides (append and remove) in the
    // control step, allocation-free too.
    let learning = LearningConfig {
        window: 20,
        error_threshold: 0.0,
        variance_threshold: 0.0,
        min_interval: 0.0,
        max_rate: f64::MAX,
        removal: Removal::Nearest,
        max_age: f64::MAX,
    };
    // Fly 200 steps learning with `config`: what the windows did.
    let mut fly_learning = |config| {
        let mut online = HybridEstimator::new(
            gpr.clone(),
            DisturbanceObserver::new(&params, Vector3::repeat(30.0)).unwrap(),
            Some(config),
        )
        .unwrap();
        cl.run(&mut state, &plan, 200, &mut constant, &mut online, |_| {
            count += 1
        })
        .unwrap();
        online.learning_stats()
    };
    assert!(fly_learning(learning).removed[0] > 100);
    // And forgetting what it learnt 5 ms ago, at every step (first in, first out: the
    // nearest point would be the one learnt a step ago, replaced before it ages).
    let forgetful = fly_learning(LearningConfig {
        max_age: 5e-3,
        removal: Removal::Oldest,
        ..learning
    });
    assert!(forgetful.forgotten[0] > 100, "{forgetful:?}");
    // Real flight conditions: rotor aerodynamics and a CG offset in the plant, mean wind,
    // a gust and Dryden turbulence, noisy delayed sensors, and a rotor fault, a payload
    // release and a disturbance switch in mid-flight.
    let windy = ClosedLoop::new(
        plant
            .with_aero(RotorAero::air_taxi())
            .unwrap()
            .with_cg_offset(Vector3::new(0.05, -0.02, 0.1))
            .unwrap(),
        ap,
        1e-3,
        2,
    )
    .unwrap()
    .with_sensors(SensorConfig {
        gyro_noise_density: 1e-4,
        gyro_bias_random_walk: 1e-5,
        gyro_bias: Vector3::new(1e-3, 0.0, -1e-3),
        attitude_noise: 1e-3,
        attitude_bias: Vector3::zeros(),
        delay_steps: 3,
        seed: 7,
    })
    .unwrap();
    let turbulence = DrydenConfig {
        altitude: 30.0,
        wind_speed_20ft: W20_MODERATE,
        airspeed: 10.0,
        min_airspeed: 1.0,
        direction: std::f64::consts::PI,
        seed: 3,
    };
    let mut conditions = (
        (
            constant,
            MeanWind::new(Vector3::new(-10.0, 0.0, 0.0)).unwrap(),
        ),
        (
            [Gust::new(
                GustShape::FullCosine,
                0.2,
                Vector3::new(3.0, 1.0, 0.5),
                Vector3::repeat(10.0),
                10.0,
            )
            .unwrap()],
            Some(Dryden::new(turbulence, windy.integration_step()).unwrap()),
        ),
    );
    let events = [
        TimedEvent {
            time: 0.1,
            event: Event::RotorFault {
                rotor: 0,
                health: 0.0,
                detection_delay: 0.05,
            },
        },
        TimedEvent {
            time: 0.2,
            event: Event::Payload(PayloadChange {
                mass: -20.0,
                position: Vector3::new(0.3, 0.0, 0.4),
            }),
        },
    ];
    let plan = FlightPlan {
        commands: &steps,
        events: &events,
    };
    let mut state = windy.hover_state();
    windy
        .run(
            &mut state,
            &plan,
            500,
            &mut conditions,
            &mut observer,
            |_| count += 1,
        )
        .unwrap();
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    MEASURING.with(|m| m.set(false));
    assert_eq!(count, 3900);
    assert_eq!(
        after - before,
        0,
        "the core allocated {} times",
        after - before
    );
}
