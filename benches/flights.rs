//! `cargo bench -p uam-core --bench flights`: the time of every autopilot step over
//! whole flights at 1 kHz (outer + inner loop + allocation, f64, no estimator), for the
//! worst case of the saturation-aware allocator: case 1, case 2 with the plant's inertia
//! +30 % and the mid-flight rotor failure, set up as `uamgpr.scenarios` sets them up
//! (`case1`, `case2_plus30`, `rotor_failure_midflight`). Prints a histogram of step times
//! (log-spaced bins), the worst step, the mean and the 99th percentile.
//!
//! Each step is timed with `std::time::Instant` around `ClosedLoop::control` (the events
//! due, the sensors and the compensated step: estimate → control → allocate → update);
//! the timer's own
//! overhead (about 30 ns on this machine, printed) is included. The flights are
//! deterministic, so each is flown `REPEATS` times: the first flight's times are the raw
//! figures, with whatever the operating system did meanwhile (preemption shows as steps
//! of tens of µs); the minimum of each step over the repeats is that step's own cost.
//! The flight is stepped with `ClosedLoop`'s single-step API (`start`, `control`,
//! `advance`), on which `ClosedLoop::run` is built; the bench checks that it ends in
//! `run`'s state.

use nalgebra::{Vector3, Vector4};
use std::hint::black_box;
use std::time::Instant;
use uam_core::environment::Constant;
use uam_core::estimation::NoEstimate;
use uam_core::sim::{ClosedLoop, Event, FlightPlan, StepCommand, TimedEvent};
use uam_core::{
    AllocationMethod, Allocator, Autopilot, AutopilotGains, NUM_ROTORS, Plant, PlantState,
    VehicleParams, Wrench,
};

const DT: f64 = 1e-3;
const REPEATS: usize = 5;

/// One scenario of `uamgpr.scenarios`.
struct Flight {
    name: &'static str,
    /// Plant inertia over the model's (case 2: 1.3).
    inertia_factor: f64,
    /// Constant disturbance on (ṗ, q̇, ṙ), deg/s².
    disturbance_deg: [f64; 3],
    /// (time s, roll, pitch, yaw deg).
    steps: &'static [(f64, f64, f64, f64)],
    events: Vec<TimedEvent<f64>>,
    duration: f64,
}

fn flights() -> [Flight; 3] {
    const CASE1: &[(f64, f64, f64, f64)] = &[(0.0, 10.0, 10.0, 0.0)];
    const CASE2: &[(f64, f64, f64, f64)] = &[
        (0.0, 10.0, 10.0, 0.0),
        (5.0, 20.0, -10.0, 0.0),
        (10.0, -20.0, 20.0, 0.0),
        (15.0, -10.0, -20.0, 0.0),
        (20.0, 0.0, 0.0, 10.0),
    ];
    [
        Flight {
            name: "case1 (d = (50, 50, 0) deg/s², step (10, 10, 0) deg, 10 s)",
            inertia_factor: 1.0,
            disturbance_deg: [50.0, 50.0, 0.0],
            steps: CASE1,
            events: Vec::new(),
            duration: 10.0,
        },
        Flight {
            name: "case2_plus30 (the same d, plant inertia 1.3x, five steps, 25 s)",
            inertia_factor: 1.3,
            disturbance_deg: [50.0, 50.0, 0.0],
            steps: CASE2,
            events: Vec::new(),
            duration: 25.0,
        },
        Flight {
            name: "rotor_failure_midflight (hold (10, 10, 0) deg, rotor 1 fails at 3 s, told at 3.2 s, 10 s)",
            inertia_factor: 1.0,
            disturbance_deg: [0.0; 3],
            steps: CASE1,
            events: vec![TimedEvent {
                time: 3.0,
                event: Event::RotorFault {
                    rotor: 0,
                    health: 0.0,
                    detection_delay: 0.2,
                },
            }],
            duration: 10.0,
        },
    ]
}

/// The plant (inertia scaled) and the autopilot (the nominal model).
fn parts(flight: &Flight) -> (Plant<f64>, Autopilot<f64>) {
    let model = VehicleParams::<f64>::paper();
    let plant = Plant::new(
        model.with_inertia_scaled(flight.inertia_factor),
        [false; NUM_ROTORS],
    )
    .unwrap();
    let autopilot = Autopilot::new(
        model,
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; NUM_ROTORS],
    )
    .unwrap();
    (plant, autopilot)
}

fn closed_loop(flight: &Flight) -> ClosedLoop<f64> {
    let (plant, autopilot) = parts(flight);
    ClosedLoop::new(plant, autopilot, DT, 1).unwrap()
}

fn commands(flight: &Flight) -> Vec<StepCommand<f64>> {
    flight
        .steps
        .iter()
        .map(|&(time, r, p, y)| StepCommand {
            time,
            euler: Vector3::new(r, p, y).map(f64::to_radians),
        })
        .collect()
}

fn disturbance(flight: &Flight) -> Constant<f64> {
    Constant::new(Vector3::from(flight.disturbance_deg).map(f64::to_radians)).unwrap()
}

/// Active-set iterations of the allocation of wrench `w` (out of the timed region).
fn iterations(allocator: &Allocator<f64>, w: &Vector4<f64>) -> u32 {
    let (_, report) = allocator
        .allocate_with_report(&Wrench::from_vector(w))
        .unwrap();
    report.iterations
}

/// What one flight measured.
struct Record {
    /// Time of each autopilot step (ns).
    step_ns: Vec<f64>,
    /// Whether Ψ⁺w left the box at that step (the saturation-aware path ran).
    saturated: Vec<bool>,
    /// Active-set iterations of each step.
    iterations: Vec<u32>,
    /// The commanded wrench of each step.
    wrench: Vec<Vector4<f64>>,
    end: PlantState<f64>,
}

/// The flight stepped by `ClosedLoop`'s single-step API, with perfect sensors and no
/// estimator, timing each step's control half (`ClosedLoop::control`: events, sensors,
/// the compensated step), not the plant's integration (`ClosedLoop::advance`).
fn fly(flight: &Flight, cl: &ClosedLoop<f64>) -> Record {
    let commands = commands(flight);
    let plan = FlightPlan {
        commands: &commands,
        events: &flight.events,
    };
    let steps = (flight.duration / DT).round() as usize;
    let mut d = disturbance(flight);
    let mut state = cl.hover_state();
    let mut record = Record {
        step_ns: Vec::with_capacity(steps),
        saturated: Vec::with_capacity(steps),
        iterations: Vec::with_capacity(steps),
        wrench: Vec::with_capacity(steps),
        end: state,
    };
    let mut run = cl.start(&plan).unwrap();
    for _ in 0..steps {
        let start = Instant::now();
        let control = cl.control(
            black_box(&mut run),
            &plan,
            black_box(&state),
            &mut d,
            &mut NoEstimate,
        );
        let elapsed = start.elapsed();
        let out = &control.unwrap().step.output;
        record.step_ns.push(elapsed.as_nanos() as f64);
        let w = out.allocation.achieved.to_vector() + out.allocation.unallocated.to_vector();
        let allocator = run.autopilot().allocator();
        let u_pinv = allocator.pseudo_inverse() * w;
        record
            .saturated
            .push(u_pinv.iter().any(|u| !(0.0..=1.0).contains(u)));
        record.iterations.push(iterations(allocator, &w));
        record.wrench.push(w);
        cl.advance(&mut run, &mut state, &mut d, |_| {}).unwrap();
    }
    record.end = state;
    record
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn report(label: &str, ns: &[f64], saturated: &[bool]) {
    let mut sorted = ns.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mean = ns.iter().sum::<f64>() / ns.len() as f64;
    let (worst_at, worst) = ns
        .iter()
        .copied()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let sat: Vec<f64> = ns
        .iter()
        .zip(saturated)
        .filter(|(_, s)| **s)
        .map(|(t, _)| *t)
        .collect();
    let sat_mean = if sat.is_empty() {
        0.0
    } else {
        sat.iter().sum::<f64>() / sat.len() as f64
    };
    println!(
        "  {label}: worst {:.3} µs (step {worst_at}, t = {:.3} s), mean {:.3} µs, median {:.3} µs, p99 {:.3} µs, p99.9 {:.3} µs; saturated steps: {} of {}, mean {:.3} µs",
        worst / 1e3,
        worst_at as f64 * DT,
        mean / 1e3,
        percentile(&sorted, 50.0) / 1e3,
        percentile(&sorted, 99.0) / 1e3,
        percentile(&sorted, 99.9) / 1e3,
        sat.len(),
        ns.len(),
        sat_mean / 1e3,
    );
    // Log-spaced bins, four per decade, from 10 ns.
    let bin = |t: f64| ((t.max(10.0) / 10.0).log10() * 4.0).floor() as usize;
    let bins = bin(sorted[sorted.len() - 1]) + 1;
    let mut counts = vec![0usize; bins];
    let mut sat_counts = vec![0usize; bins];
    for (&t, &s) in ns.iter().zip(saturated) {
        counts[bin(t)] += 1;
        sat_counts[bin(t)] += usize::from(s);
    }
    for (b, (&n, &s)) in counts.iter().zip(&sat_counts).enumerate() {
        if n == 0 {
            continue;
        }
        let lo = 10.0 * 10f64.powf(b as f64 / 4.0);
        let hi = 10.0 * 10f64.powf((b + 1) as f64 / 4.0);
        // Bar length: 4 per decade of the count.
        let bar = "#".repeat(((n as f64).log10() + 1.0).round() as usize * 4);
        println!(
            "    {:>9.3} – {:>9.3} µs {:>6} (saturated {:>5}) {bar}",
            lo / 1e3,
            hi / 1e3,
            n,
            s
        );
    }
}

fn main() {
    // The timer's own cost: back-to-back `Instant::now()` pairs.
    let mut overhead: Vec<f64> = (0..10_000)
        .map(|_| {
            let t = Instant::now();
            t.elapsed().as_nanos() as f64
        })
        .collect();
    overhead.sort_by(f64::total_cmp);
    println!(
        "timer overhead (Instant::now + elapsed, included in every figure): median {:.0} ns",
        percentile(&overhead, 50.0)
    );
    for flight in flights() {
        let cl = closed_loop(&flight);
        let runs: Vec<Record> = (0..REPEATS).map(|_| fly(&flight, &cl)).collect();
        // The written-out loop is ClosedLoop::run's: the same end state.
        let commands = commands(&flight);
        let plan = FlightPlan {
            commands: &commands,
            events: &flight.events,
        };
        let mut state = cl.hover_state();
        cl.run(
            &mut state,
            &plan,
            runs[0].step_ns.len(),
            &mut disturbance(&flight),
            &mut NoEstimate,
            |_| {},
        )
        .unwrap();
        assert_eq!(
            state, runs[0].end,
            "the timed loop must fly ClosedLoop::run's flight"
        );
        let first = &runs[0];
        let fastest: Vec<f64> = (0..first.step_ns.len())
            .map(|k| {
                runs.iter()
                    .map(|r| r.step_ns[k])
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let max_iterations = first.iterations.iter().max().unwrap();
        println!(
            "{}: {} steps, most active-set iterations in a step {max_iterations}",
            flight.name,
            first.step_ns.len()
        );
        report("one flight", &first.step_ns, &first.saturated);
        report(
            &format!("each step's fastest of {REPEATS} flights"),
            &fastest,
            &first.saturated,
        );
        let mut order: Vec<usize> = (0..fastest.len()).collect();
        order.sort_by(|&a, &b| fastest[b].total_cmp(&fastest[a]));
        for &k in &order[..3] {
            let w = first.wrench[k];
            println!(
                "  slow step {k} (t = {:.3} s): fastest {:.3} µs, {} iterations, wrench [{:.1}, {:.1}, {:.1}, {:.1}]",
                k as f64 * DT,
                fastest[k] / 1e3,
                first.iterations[k],
                w.x,
                w.y,
                w.z,
                w.w
            );
        }
    }
}
