//! An external controller in place of the autopilot's loops ([`ExternalCommand`],
//! [`ClosedLoop::sense`] / [`ClosedLoop::actuate`]): the closed-form rate response of the
//! inner loop with the rotors' lag, the hover trim through the throttles, and the stepping
//! that gives `run`'s flight when the external controller is our own outer loop.

use nalgebra::{SVector, Vector3};
use uam_core::control::ExternalCommand;
use uam_core::environment::{Constant, NoDisturbance};
use uam_core::estimation::{DisturbanceObserver, NoEstimate};
use uam_core::sim::{ClosedLoop, FlightPlan, Sample, StepCommand};
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Error, Measurement, NUM_ROTORS, Plant, Problem,
    VehicleParams,
};

fn autopilot() -> Autopilot<f64> {
    Autopilot::new(
        VehicleParams::paper(),
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; NUM_ROTORS],
    )
    .unwrap()
}

fn closed_loop() -> ClosedLoop<f64> {
    let plant = Plant::new(VehicleParams::paper(), [false; NUM_ROTORS]).unwrap();
    ClosedLoop::new(plant, autopilot(), 1e-3, 1).unwrap()
}

fn level(rates: Vector3<f64>) -> Measurement<f64> {
    Measurement {
        euler: Vector3::zeros(),
        rates,
        velocity: Vector3::zeros(),
    }
}

/// A roll-rate step p_c through the inner loop alone. With the moment linear in the
/// throttles and each rotor lagging its command by τ_m, the roll axis (q = r = 0, so no
/// gyroscopic term) obeys I ṗ = L, τ_m L̇ = L_c − L, L_c = I K (p_c − p), K = 1/τ_p:
/// τ_m p̈ + ṗ + K p = K p_c, whose response from rest is
/// p(t) = p_c (1 − (s₂ e^{s₁ t} − s₁ e^{s₂ t}) / (s₂ − s₁)), s₁,₂ the roots of
/// τ_m s² + s + K. The flight (RK4, the control held over each 1 ms period) follows it
/// to 0.5 % of p_c; the first-order response p_c (1 − e^{−K t}), which ignores the lag,
/// is off by several times more.
#[test]
fn rate_step_follows_the_inner_loop_with_rotor_lag() {
    let cl = closed_loop();
    let tau_m = VehicleParams::<f64>::paper().actuator_time_constant;
    let k = 1.0 / AutopilotGains::<f64>::paper().tau_inner.x;
    let disc = (1.0 - 4.0 * tau_m * k).sqrt();
    let (s1, s2) = ((-1.0 - disc) / (2.0 * tau_m), (-1.0 + disc) / (2.0 * tau_m));
    let p_c = 0.2;
    let external = ExternalCommand::Rates(Vector3::new(p_c, 0.0, 0.0));
    let steps: [StepCommand<f64>; 0] = [];
    let plan = FlightPlan::commands(&steps);
    let mut flight = cl.start(&plan).unwrap();
    let mut state = cl.hover_state();
    let (mut worst, mut worst_first_order) = (0.0f64, 0.0f64);
    for _ in 0..800 {
        cl.sense(
            &mut flight,
            &plan,
            &state,
            &mut NoDisturbance,
            &mut NoEstimate,
        )
        .unwrap();
        cl.actuate(&mut flight, &mut NoEstimate, &external).unwrap();
        let mut sample = None;
        cl.advance(
            &mut flight,
            &mut state,
            &mut NoDisturbance,
            |s: &Sample<f64>| sample = Some(*s),
        )
        .unwrap();
        let s = sample.unwrap();
        let t = s.time;
        let exact = p_c * (1.0 - (s2 * (s1 * t).exp() - s1 * (s2 * t).exp()) / (s2 - s1));
        worst = worst.max((s.rates.x - exact).abs());
        worst_first_order = worst_first_order.max((s.rates.x - p_c * (1.0 - (-k * t).exp())).abs());
        assert!(
            s.rates.y.abs() < 1e-9 && s.rates.z.abs() < 1e-9,
            "{:?}",
            s.rates
        );
        assert_eq!(s.rate_command, Vector3::new(p_c, 0.0, 0.0));
    }
    assert!(worst < 5e-3 * p_c, "worst {worst}");
    assert!(
        worst_first_order > 3.0 * worst,
        "{worst_first_order} vs {worst}"
    );
}

/// The throttles of the hover trim, given directly, give the weight upwards and no
/// moment (Ψ t = [−m g, 0, 0, 0]), all achieved.
#[test]
fn hover_throttles_give_the_weight_and_no_moment() {
    let ap = autopilot();
    let cl = closed_loop();
    let trim = cl.hover_state().rotors;
    let out = ap
        .step_with(
            &level(Vector3::zeros()),
            &Vector3::zeros(),
            &Vector3::zeros(),
            &ExternalCommand::Throttles(trim),
        )
        .unwrap();
    let p = VehicleParams::<f64>::paper();
    assert!((out.thrust_command + p.mass * p.gravity).abs() < 1e-9 * p.mass * p.gravity);
    assert!(out.moment_command.norm() < 1e-9);
    assert_eq!(out.allocation.throttle, trim);
    assert_eq!(out.rate_command, Vector3::zeros());
    assert_eq!(out.allocation.unallocated.thrust, 0.0);
    let w = ap.allocator().effectiveness() * SVector::<f64, NUM_ROTORS>::from(trim);
    assert_eq!(out.allocation.achieved.thrust, w.x);
}

/// The moment of our own step, given as an external moment command, allocates to the
/// same throttles; the rate command is then not ours (zero).
#[test]
fn our_moment_as_an_external_command_gives_our_throttles() {
    let ap = autopilot();
    let m = Measurement {
        euler: Vector3::new(0.1, -0.05, 0.3),
        rates: Vector3::new(0.2, 0.1, -0.1),
        velocity: Vector3::new(1.0, 0.0, 0.0),
    };
    let command = Vector3::new(0.2, 0.0, 0.5);
    let d = Vector3::new(0.3, -0.2, 0.1);
    let ours = ap.step(&m, &command, &d).unwrap();
    let moments = ap
        .step_with(
            &m,
            &command,
            &d,
            &ExternalCommand::Moments(ours.moment_command),
        )
        .unwrap();
    assert_eq!(moments.allocation.throttle, ours.allocation.throttle);
    assert_eq!(moments.rate_command, Vector3::zeros());
    let rates = ap
        .step_with(&m, &command, &d, &ExternalCommand::Rates(ours.rate_command))
        .unwrap();
    assert_eq!(rates.allocation.throttle, ours.allocation.throttle);
    assert_eq!(rates.thrust_command, ours.thrust_command);
}

/// Our outer loop as the external controller, through sense/actuate/advance with an
/// observer and a constant disturbance, flies `run`'s flight bit for bit.
#[test]
fn our_outer_loop_as_external_controller_flies_runs_flight() {
    let cl = closed_loop();
    let steps = [StepCommand {
        time: 0.5,
        euler: Vector3::new(0.15, -0.1, 0.2),
    }];
    let plan = FlightPlan::commands(&steps);
    let d = Vector3::new(0.4, -0.3, 0.1);
    let observer =
        || DisturbanceObserver::new(&VehicleParams::paper(), Vector3::repeat(20.0)).unwrap();
    let mut reference = Vec::new();
    let mut state = cl.hover_state();
    let (mut dist, mut est) = (Constant::new(d).unwrap(), observer());
    cl.run(&mut state, &plan, 1500, &mut dist, &mut est, |s| {
        reference.push(*s)
    })
    .unwrap();

    let mut state = cl.hover_state();
    let (mut dist, mut est) = (Constant::new(d).unwrap(), observer());
    let mut flight = cl.start(&plan).unwrap();
    for expected in &reference {
        let control = cl
            .sense(&mut flight, &plan, &state, &mut dist, &mut est)
            .unwrap();
        let (m, command) = (control.measurement, control.command);
        let rates = flight
            .autopilot()
            .rate_command(&m.euler, &m.rates, &command)
            .unwrap();
        cl.actuate(&mut flight, &mut est, &ExternalCommand::Rates(rates))
            .unwrap();
        let mut sample = None;
        cl.advance(&mut flight, &mut state, &mut dist, |s: &Sample<f64>| {
            sample = Some(*s)
        })
        .unwrap();
        assert_eq!(&sample.unwrap(), expected);
    }
}

/// Throttles outside [0, 1] or NaN, NaN rates or moments, and another plan are refused
/// by name.
#[test]
fn bad_external_commands_and_another_plan_are_refused() {
    let ap = autopilot();
    let m = level(Vector3::zeros());
    let z = Vector3::zeros();
    let mut t = [0.5; NUM_ROTORS];
    t[3] = 1.5;
    let refused = |e: ExternalCommand<f64>| ap.step_with(&m, &z, &z, &e).unwrap_err();
    assert_eq!(
        refused(ExternalCommand::Throttles(t)),
        Error::invalid("external.throttles", Problem::OutOfRange)
    );
    t[3] = f64::NAN;
    assert_eq!(
        refused(ExternalCommand::Throttles(t)),
        Error::invalid("external.throttles", Problem::NotFinite)
    );
    let nan = Vector3::new(0.0, f64::NAN, 0.0);
    assert_eq!(
        refused(ExternalCommand::Rates(nan)),
        Error::invalid("external.rates", Problem::NotFinite)
    );
    assert_eq!(
        refused(ExternalCommand::Moments(nan)),
        Error::invalid("external.moments", Problem::NotFinite)
    );
    let tilted = Measurement {
        euler: Vector3::new(1.6, 0.0, 0.0),
        ..m
    };
    assert!(matches!(
        ap.step_with(&tilted, &z, &z, &ExternalCommand::Moments(z)),
        Err(Error::EulerSingularity { axis: "roll" })
    ));

    let cl = closed_loop();
    let (a, b) = (
        [StepCommand {
            time: 0.0,
            euler: z,
        }],
        [StepCommand {
            time: 0.0,
            euler: z,
        }],
    );
    let (plan_a, plan_b) = (FlightPlan::commands(&a), FlightPlan::commands(&b));
    let mut flight = cl.start(&plan_a).unwrap();
    let state = cl.hover_state();
    let e = cl
        .sense(
            &mut flight,
            &plan_b,
            &state,
            &mut NoDisturbance,
            &mut NoEstimate,
        )
        .unwrap_err();
    assert_eq!(e.error, Error::invalid("plan", Problem::Changed));
}
