//! Closed-loop checks of the two-loop autopilot against the paper's analytic consequences.

use nalgebra::Vector3;
use uam_core::control::ExternalCommand;
use uam_core::environment::Constant;
use uam_core::estimation::NoEstimate;
use uam_core::sim::{ClosedLoop, FlightPlan, StepCommand};
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Error, Measurement, NUM_ROTORS, Plant, Problem,
    VehicleParams,
};

fn closed_loop(d_deg: [f64; 3], plant_inertia_scale: f64) -> (ClosedLoop<f64>, Constant<f64>) {
    let model = VehicleParams::<f64>::paper();
    let plant = Plant::new(
        model.with_inertia_scaled(plant_inertia_scale),
        [false; NUM_ROTORS],
    );
    let autopilot = Autopilot::new(
        model,
        AutopilotGains::paper(),
        AllocationMethod::SaturationAware,
        [false; NUM_ROTORS],
    )
    .unwrap();
    let d = Vector3::from(d_deg).map(f64::to_radians);
    (
        ClosedLoop::new(plant.unwrap(), autopilot, 1e-3, 1).unwrap(),
        Constant::new(d).unwrap(),
    )
}

fn final_euler_deg(
    (cl, d): &(ClosedLoop<f64>, Constant<f64>),
    command_deg: [f64; 3],
    seconds: f64,
) -> Vector3<f64> {
    let mut d = *d;
    let steps = [StepCommand {
        time: 0.0,
        euler: Vector3::from(command_deg).map(f64::to_radians),
    }];
    let mut state = cl.hover_state();
    let mut last = Vector3::zeros();
    cl.run(
        &mut state,
        &FlightPlan::commands(&steps),
        (seconds / 1e-3) as usize,
        &mut d,
        &mut NoEstimate,
        |s| last = s.euler,
    )
    .unwrap();
    last.map(f64::to_degrees)
}

#[test]
fn case1_uncompensated_bias_is_tau_outer_times_tau_inner_times_d() {
    // NOTES.md: a constant rate disturbance d leaves a bias τ_outer τ_inner d:
    // 0.5 s · 0.1 s · 50 deg/s² = 2.5 deg on roll and pitch.
    let cl = closed_loop([50.0, 50.0, 0.0], 1.0);
    let e = final_euler_deg(&cl, [10.0, 10.0, 0.0], 10.0);
    assert!((e.x - 12.5).abs() < 0.1, "roll {}", e.x);
    assert!((e.y - 12.5).abs() < 0.1, "pitch {}", e.y);
    assert!(e.z.abs() < 0.1, "yaw {}", e.z);
}

#[test]
fn nominal_step_settles_on_the_command_and_holds_altitude() {
    let (cl, mut d) = closed_loop([0.0; 3], 1.0);
    let steps = [StepCommand {
        time: 0.0,
        euler: Vector3::new(10f64, -10.0, 5.0).map(f64::to_radians),
    }];
    let mut state = cl.hover_state();
    let mut worst_altitude = 0.0_f64;
    cl.run(
        &mut state,
        &FlightPlan::commands(&steps),
        10_000,
        &mut d,
        &mut NoEstimate,
        |s| {
            worst_altitude = worst_altitude.max(s.position.z.abs());
        },
    )
    .unwrap();
    let e = state.euler().map(f64::to_degrees);
    assert!((e - Vector3::new(10.0, -10.0, 5.0)).norm() < 1e-3, "{e}");
    // The tilt-compensated collective keeps the vertical speed zero up to the transient.
    assert!(
        worst_altitude < 0.05,
        "altitude excursion {worst_altitude} m"
    );
}

#[test]
fn inertia_error_without_disturbance_still_converges() {
    // With no disturbance, a ±30 % inertia error only changes the transient: at rest the
    // inner loop's commanded acceleration is zero whatever the inertia.
    for scale in [0.7, 1.3] {
        let cl = closed_loop([0.0; 3], scale);
        let e = final_euler_deg(&cl, [10.0, 10.0, 0.0], 10.0);
        assert!(
            (e - Vector3::new(10.0, 10.0, 0.0)).norm() < 1e-3,
            "scale {scale}: {e}"
        );
    }
}

#[test]
fn euler_singularity_is_an_error_not_a_nan() {
    let ap = Autopilot::new(
        VehicleParams::<f64>::paper(),
        AutopilotGains::paper(),
        AllocationMethod::default(),
        [false; NUM_ROTORS],
    )
    .unwrap();
    let m = Measurement {
        euler: Vector3::new(0.0, 89f64.to_radians(), 0.0),
        rates: Vector3::zeros(),
        velocity: Vector3::zeros(),
    };
    assert_eq!(
        ap.step(&m, &Vector3::zeros(), &Vector3::zeros())
            .unwrap_err(),
        Error::EulerSingularity { axis: "pitch" }
    );
    let mut bad = m;
    bad.euler.y = 0.0;
    bad.rates.x = f64::NAN;
    assert!(matches!(
        ap.step(&bad, &Vector3::zeros(), &Vector3::zeros()),
        Err(Error::Invalid { field: "rates", .. })
    ));
}

/// Finite inputs whose moment command overflows: the error names the input that caused
/// it (its overflow), not the derived command; τ below 1/f64::MAX is refused at once.
#[test]
fn an_overflowing_command_names_the_input_that_caused_it() {
    let paper = AutopilotGains::<f64>::paper();
    let ap = Autopilot::new(
        VehicleParams::<f64>::paper(),
        paper,
        AllocationMethod::default(),
        [false; NUM_ROTORS],
    )
    .unwrap();
    let level = Measurement {
        euler: Vector3::zeros(),
        rates: Vector3::zeros(),
        velocity: Vector3::zeros(),
    };
    let huge = Vector3::new(0.0, 0.0, f64::MAX);
    let overflow = |field| Err(Error::invalid(field, Problem::Overflow));
    let fast = Measurement {
        rates: huge,
        ..level
    };
    assert_eq!(
        ap.step(&fast, &Vector3::zeros(), &Vector3::zeros())
            .map(|_| ()),
        overflow("rates")
    );
    let roll = Vector3::new(f64::MAX, 0.0, 0.0);
    assert_eq!(
        ap.step(&level, &roll, &Vector3::zeros()).map(|_| ()),
        overflow("command")
    );
    assert_eq!(
        ap.step(&level, &Vector3::zeros(), &huge).map(|_| ()),
        overflow("disturbance_estimate")
    );
    let external = ExternalCommand::Rates(huge);
    assert_eq!(
        ap.step_with(&level, &Vector3::zeros(), &Vector3::zeros(), &external)
            .map(|_| ()),
        overflow("external.rates")
    );
    // A gain whose 1/τ is finite but huge (1e307 /s) overflows the inner loop:
    // I_xx (p_c − p)/τ_p = 40 · 2 · 1e307 for a 1 rad roll error.
    let stiff = AutopilotGains {
        tau_inner: Vector3::repeat(1e-307),
        ..paper
    };
    let ap = Autopilot::new(
        VehicleParams::paper(),
        stiff,
        AllocationMethod::default(),
        [false; NUM_ROTORS],
    )
    .unwrap();
    let command = Vector3::new(1.0, 0.0, 0.0);
    assert_eq!(
        ap.step(&level, &command, &Vector3::zeros()).map(|_| ()),
        overflow("tau_inner")
    );
    // A time constant whose reciprocal is not a number is refused when the gains are built.
    let subnormal = AutopilotGains {
        tau_outer: Vector3::new(0.5, 5e-324, 0.5),
        ..paper
    };
    assert_eq!(
        subnormal.validated(),
        Err(Error::invalid("tau_outer[1]", Problem::Overflow))
    );
}

#[test]
fn compensating_the_true_disturbance_removes_the_bias() {
    // Feeding d̂ = d to the inner loop (eqs. 28-30) cancels it exactly.
    let (cl, mut dist) = closed_loop([50.0, 50.0, 0.0], 1.0);
    let d = Vector3::new(50f64, 50.0, 0.0).map(f64::to_radians);
    let steps = [StepCommand {
        time: 0.0,
        euler: Vector3::new(10f64, 10.0, 0.0).map(f64::to_radians),
    }];
    let mut state = cl.hover_state();
    cl.run(
        &mut state,
        &FlightPlan::commands(&steps),
        10_000,
        &mut dist,
        &mut uam_core::estimation::Oracle(d),
        |_| {},
    )
    .unwrap();
    let e = state.euler().map(f64::to_degrees);
    assert!((e - Vector3::new(10.0, 10.0, 0.0)).norm() < 1e-3, "{e}");
}
