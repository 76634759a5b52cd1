//! The truth estimator (the floor of every estimator): it is handed the plant's lumped
//! disturbance as the autopilot's model sees it, checked against closed forms of that
//! disturbance and against the flight's own record of it.

use nalgebra::{SVector, Vector3};
use uam_core::environment::{Constant, MeanWind};
use uam_core::estimation::{
    DisturbanceEstimator, EstimatorInput, INDI_CUTOFF_HZ, IndiEstimator, MAX_TRUTH_DELAY,
    TruthEstimator, TruthFeedForward,
};
use uam_core::sim::{ClosedLoop, Event, FlightPlan, StepCommand, TimedEvent};
use uam_core::vehicle::RotorAero;
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Measurement, NUM_ROTORS, Plant, PlantState,
    Problem, VehicleParams,
};

/// An estimator input at rest (what a truth estimator does not look at).
fn at_rest() -> EstimatorInput<f64> {
    EstimatorInput {
        time: 0.0,
        measurement: Measurement {
            euler: Vector3::zeros(),
            rates: Vector3::zeros(),
            velocity: Vector3::zeros(),
        },
        command: Vector3::zeros(),
    }
}

fn autopilot(model: VehicleParams<f64>) -> Autopilot<f64> {
    Autopilot::new(
        model,
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; NUM_ROTORS],
    )
    .unwrap()
}

/// A state with rates and uneven rotors, so the rotors' moment and ω × Iω are not zero.
fn uneven_state() -> PlantState<f64> {
    let mut state = PlantState::at_rest(0.5);
    state.rates = Vector3::new(0.3, -0.2, 0.15);
    state.rotors = [0.62, 0.41, 0.55, 0.48, 0.7, 0.35, 0.5, 0.59];
    state
}

/// The truth the estimator is handed in the first control step from `state`.
fn truth_in(
    cl: &ClosedLoop<f64>,
    plan: &FlightPlan<'_, f64>,
    state: &PlantState<f64>,
    d: Vector3<f64>,
) -> Vector3<f64> {
    let mut flight = cl.start(plan).unwrap();
    let mut truth = TruthEstimator::new();
    let control = cl
        .control(
            &mut flight,
            plan,
            state,
            &mut Constant::new(d).unwrap(),
            &mut truth,
        )
        .unwrap();
    control.step.estimate.mean
}

/// The model's moment Ψ u (roll, pitch, yaw rows of the effectiveness) for rotors `u`.
fn model_moment(ap: &Autopilot<f64>, u: &[f64; NUM_ROTORS]) -> Vector3<f64> {
    let w = ap.allocator().effectiveness() * SVector::<f64, NUM_ROTORS>::from(*u);
    Vector3::new(w.y, w.z, w.w)
}

const D: Vector3<f64> = Vector3::new(0.4, -0.3, 0.1);

/// Rotor and body aerodynamics (flown in a wind), an inertia error of +20 % and a CG
/// offset, commanded to a 10, −5, 20 deg step: the model, the loop and the step.
fn disturbed() -> (VehicleParams<f64>, ClosedLoop<f64>, [StepCommand<f64>; 1]) {
    let model = VehicleParams::<f64>::paper();
    let plant = Plant::new(model.with_inertia_scaled(1.2), [false; NUM_ROTORS])
        .unwrap()
        .with_cg_offset(Vector3::new(0.05, -0.03, 0.0))
        .unwrap()
        .with_aero(RotorAero::air_taxi())
        .unwrap();
    let cl = ClosedLoop::new(plant, autopilot(model), 1e-3, 2).unwrap();
    let steps = [StepCommand {
        time: 0.0,
        euler: Vector3::new(10f64, -5.0, 20.0).map(f64::to_radians),
    }];
    (model, cl, steps)
}

#[test]
fn an_exact_model_sees_only_the_injected_disturbance() {
    let model = VehicleParams::<f64>::paper();
    let cl = ClosedLoop::new(
        Plant::new(model, [false; NUM_ROTORS]).unwrap(),
        autopilot(model),
        1e-3,
        1,
    )
    .unwrap();
    let got = truth_in(&cl, &FlightPlan::commands(&[]), &uneven_state(), D);
    assert!((got - D).amax() < 1e-12, "{got} vs {D}");
}

#[test]
fn an_inertia_error_adds_the_mis_scaled_rotor_moment() {
    // Plant inertia s·I: ω̇ = (sI)⁻¹(M − ω × sIω) + d, the model's I⁻¹(M − ω × Iω):
    // the gyroscopic terms agree and the truth is (1/s − 1) I⁻¹ M + d.
    let model = VehicleParams::<f64>::paper();
    let ap = autopilot(model);
    let state = uneven_state();
    let m = model_moment(&ap, &state.rotors);
    assert!(m.amax() > 100.0, "the test needs a rotor moment: {m}");
    for s in [1.3, 0.7] {
        let plant = Plant::new(model.with_inertia_scaled(s), [false; NUM_ROTORS]).unwrap();
        let cl = ClosedLoop::new(plant, ap, 1e-3, 1).unwrap();
        let got = truth_in(&cl, &FlightPlan::commands(&[]), &state, D);
        let want = m.component_div(&model.inertia) * (1.0 / s - 1.0) + D;
        assert!(
            (got - want).amax() < 1e-9 * want.amax(),
            "s {s}: {got} vs {want}"
        );
    }
}

#[test]
fn an_undetected_rotor_fault_is_the_missing_thrust_moment() {
    // Rotor k keeps h of its thrust and the allocator does not know: the truth is
    // I⁻¹ Ψ_k (h − 1) u_k + d (Ψ_k: the model's column for rotor k).
    let model = VehicleParams::<f64>::paper();
    let ap = autopilot(model);
    let cl = ClosedLoop::new(Plant::new(model, [false; NUM_ROTORS]).unwrap(), ap, 1e-3, 1).unwrap();
    let state = uneven_state();
    for (k, h) in [(0, 0.0), (3, 0.5), (6, 0.8)] {
        let events = [TimedEvent {
            time: 0.0,
            event: Event::RotorFault {
                rotor: k,
                health: h,
                detection_delay: 10.0,
            },
        }];
        let plan = FlightPlan {
            commands: &[],
            events: &events,
        };
        let got = truth_in(&cl, &plan, &state, D);
        let mut only_k = [0.0; NUM_ROTORS];
        only_k[k] = (h - 1.0) * state.rotors[k];
        let want = model_moment(&ap, &only_k).component_div(&model.inertia) + D;
        assert!(
            (got - want).amax() < 1e-9 * want.amax(),
            "rotor {k}: {got} vs {want}"
        );
    }
}

#[test]
fn the_estimate_is_the_flights_recorded_disturbance_step_by_step() {
    // With rotor and body aerodynamics in a wind, an inertia error and a CG offset, every
    // step's estimate is exactly that step's recorded disturbance (both from the same
    // state and loads), and the flight is not the same as an exact model's.
    let (_, cl, steps) = disturbed();
    let mut state = cl.hover_state();
    let mut truth = TruthEstimator::new();
    let mut worst: f64 = 0.0;
    let mut largest: f64 = 0.0;
    cl.run(
        &mut state,
        &FlightPlan::commands(&steps),
        3000,
        &mut MeanWind::new(Vector3::new(8.0, -4.0, 0.0)).unwrap(),
        &mut truth,
        |s| {
            worst = worst.max((s.estimate - s.disturbance).amax());
            largest = largest.max(s.disturbance.amax());
        },
    )
    .unwrap();
    assert_eq!(worst, 0.0);
    assert!(
        largest > 0.1,
        "the conditions should disturb the vehicle: {largest}"
    );
    // Compensated by the truth, the attitude tracks the command as the nominal loop does.
    let e = state.euler().map(f64::to_degrees);
    assert!((e - Vector3::new(10.0, -5.0, 20.0)).amax() < 0.05, "{e}");
}

#[test]
fn outside_a_simulator_there_is_no_truth() {
    let mut truth = TruthEstimator::<f64>::new();
    let input = at_rest();
    let missing = |t: &TruthEstimator<f64>| match t.estimate(&input) {
        Err(uam_core::Error::Invalid { field, problem }) => {
            assert_eq!((field, problem), ("true_disturbance", Problem::Missing))
        }
        other => panic!("{other:?}"),
    };
    missing(&truth);
    assert!(truth.wants_truth());
    truth.observe_truth(&D);
    let e = truth.estimate(&input).unwrap();
    assert_eq!(e.mean, D);
    // estimate has no side effect; update uses the truth up.
    assert_eq!(truth.estimate(&input).unwrap().mean, D);
    truth.update(&input, &e, &Vector3::zeros(), 1e-3).unwrap();
    missing(&truth);
}

/// Delayed by k steps, the truth is the one handed over k steps before (zero before the
/// first), what a causal estimator fed measurements k steps old could at best know; a
/// delay longer than the history it keeps is refused.
#[test]
fn a_delayed_truth_is_the_truth_of_delay_steps_before() {
    let input = at_rest();
    let truth_at = |k: usize| Vector3::new(k as f64, -2.0 * k as f64, 0.5 + k as f64);
    for delay in [0, 1, 3, MAX_TRUTH_DELAY] {
        let mut truth = TruthEstimator::<f64>::delayed(delay).unwrap();
        for k in 0..3 * MAX_TRUTH_DELAY {
            truth.observe_truth(&truth_at(k));
            let e = truth.estimate(&input).unwrap();
            let expected = if k >= delay {
                truth_at(k - delay)
            } else {
                Vector3::zeros()
            };
            assert_eq!(e.mean, expected, "delay {delay}, step {k}");
            truth.update(&input, &e, &Vector3::zeros(), 1e-3).unwrap();
        }
    }
    assert_eq!(
        TruthEstimator::<f64>::delayed(MAX_TRUTH_DELAY + 1).err(),
        Some(uam_core::Error::Invalid {
            field: "delay_steps",
            problem: Problem::OutOfRange
        })
    );
}

/// With the truth as the feed-forward (the hybrid's structure with a perfect learner),
/// INDI on the residual has nothing left to estimate: with perfect sensors its part of
/// the estimate is what a finite-differenced gyro and a modelled rotor lag make of a
/// zero residual, a small fraction of the disturbance, while INDI alone, estimating the
/// whole of it, lags it through its filter by much more. The flight then tracks the
/// command as the truth's does.
#[test]
fn beside_the_truth_indi_has_nothing_left_to_estimate() {
    let (model, cl, steps) = disturbed();
    let indi = || IndiEstimator::new(&model, INDI_CUTOFF_HZ, 1e-3).unwrap();
    // The largest error of the estimate against the recorded disturbance after the
    // filter's first 50 ms, the largest disturbance, and the final attitude (deg).
    let fly = |estimator: &mut dyn DisturbanceEstimator<f64>| {
        let (mut worst, mut largest) = (0.0f64, 0.0f64);
        let mut state = cl.hover_state();
        cl.run(
            &mut state,
            &FlightPlan::commands(&steps),
            3000,
            &mut MeanWind::new(Vector3::new(8.0, -4.0, 0.0)).unwrap(),
            estimator,
            |s| {
                if s.time >= 0.05 {
                    worst = worst.max((s.estimate - s.disturbance).amax());
                }
                largest = largest.max(s.disturbance.amax());
            },
        )
        .unwrap();
        (worst, largest, state.euler().map(f64::to_degrees))
    };
    let (residual, largest, e) = fly(&mut TruthFeedForward::new(indi()));
    let (alone, _, _) = fly(&mut indi());
    let (_, _, floor) = fly(&mut TruthEstimator::new());
    assert!(
        largest > 1.0,
        "the conditions should disturb the vehicle: {largest}"
    );
    // Measured: 0.07 % of the disturbance beside the truth, 1.2 % alone.
    assert!(residual < 1e-3 * largest, "{residual} of {largest}");
    assert!(
        alone > 10.0 * residual,
        "INDI alone {alone}, beside the truth {residual}"
    );
    assert!((e - floor).amax() < 1e-3, "{e} against the truth's {floor}");
    // Outside a simulator it refuses as the truth does.
    let outside = TruthFeedForward::new(indi());
    assert!(outside.wants_truth());
    assert_eq!(
        outside.estimate(&at_rest()).err(),
        Some(uam_core::Error::Invalid {
            field: "true_disturbance",
            problem: Problem::Missing
        })
    );
}
