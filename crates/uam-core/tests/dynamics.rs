//! Rigid-body checks of the plant against conservation laws and closed forms.

use nalgebra::{UnitQuaternion, Vector3};
use uam_core::vehicle::Exogenous;
use uam_core::{NUM_ROTORS, Plant, PlantState, VehicleParams};

fn torque_free_plant() -> (Plant<f64>, VehicleParams<f64>) {
    let params = VehicleParams::<f64>::paper();
    (Plant::new(params, [false; NUM_ROTORS]).unwrap(), params)
}

fn energy_and_momentum(params: &VehicleParams<f64>, w: &Vector3<f64>) -> (f64, f64) {
    let h = w.component_mul(&params.inertia);
    (0.5 * w.dot(&h), h.norm())
}

#[test]
fn torque_free_motion_conserves_energy_and_angular_momentum() {
    // Rotors off (no thrust, no moment): Euler's equations alone. 60 s at 1 ms.
    let (plant, params) = torque_free_plant();
    let mut state = PlantState::at_rest(0.0);
    state.rates = Vector3::new(0.7, -0.4, 0.9);
    let (e0, h0) = energy_and_momentum(&params, &state.rates);
    let zero = [0.0; NUM_ROTORS];
    let mut worst = (0.0_f64, 0.0_f64);
    for _ in 0..60_000 {
        plant
            .step(&mut state, &zero, &Exogenous::none(), 1e-3)
            .unwrap();
        let (e, h) = energy_and_momentum(&params, &state.rates);
        worst = (
            worst.0.max((e / e0 - 1.0).abs()),
            worst.1.max((h / h0 - 1.0).abs()),
        );
    }
    assert!(worst.0 < 1e-9, "energy drift {}", worst.0);
    assert!(worst.1 < 1e-9, "angular momentum drift {}", worst.1);
    // The inertial angular momentum vector (not only its magnitude) is conserved too.
    let h_inertial = state.attitude * state.rates.component_mul(&params.inertia);
    let h_start = Vector3::new(0.7 * 40.0, -0.4 * 240.0, 0.9 * 220.0);
    assert!((h_inertial - h_start).norm() / h_start.norm() < 1e-9);
}

#[test]
fn spin_about_the_intermediate_axis_flips() {
    // Inertia (40, 240, 220): z (220) is the intermediate axis. A spin about it with a
    // tiny perturbation is unstable and reverses (Dzhanibekov effect); spins about the
    // minor (x) and major (y) axes stay put.
    let (plant, _) = torque_free_plant();
    let zero = [0.0; NUM_ROTORS];
    let run = |w0: Vector3<f64>, axis: usize| {
        let mut state = PlantState::at_rest(0.0);
        state.rates = w0;
        let mut min_along = f64::INFINITY;
        for _ in 0..60_000 {
            plant
                .step(&mut state, &zero, &Exogenous::none(), 1e-3)
                .unwrap();
            min_along = min_along.min(state.rates[axis] / w0[axis]);
        }
        min_along
    };
    assert!(
        run(Vector3::new(1e-3, 1e-3, 2.0), 2) < -0.9,
        "intermediate-axis spin did not flip"
    );
    assert!(
        run(Vector3::new(2.0, 1e-3, 1e-3), 0) > 0.99,
        "minor-axis spin is stable"
    );
    assert!(
        run(Vector3::new(1e-3, 2.0, 1e-3), 1) > 0.99,
        "major-axis spin is stable"
    );
}

#[test]
fn free_fall_and_hover_match_closed_forms() {
    let (plant, params) = torque_free_plant();
    // Free fall from rest: z = g t² / 2 (NED: down is +z), tilted attitude irrelevant.
    let mut state = PlantState::at_rest(0.0);
    state.attitude = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
    for _ in 0..2000 {
        plant
            .step(&mut state, &[0.0; NUM_ROTORS], &Exogenous::none(), 1e-3)
            .unwrap();
    }
    assert!((state.position.z - 0.5 * 9.81 * 4.0).abs() < 1e-9);
    assert!(state.position.xy().norm() < 1e-9);
    // Hover: all rotors at m g / (8 η T_max) hold position with no moment.
    let hover = params.mass * params.gravity / (8.0 * params.rotor_thrust_max());
    let mut state = PlantState::at_rest(hover);
    for _ in 0..5000 {
        plant
            .step(&mut state, &[hover; NUM_ROTORS], &Exogenous::none(), 1e-3)
            .unwrap();
    }
    assert!(state.position.norm() < 1e-9 && state.rates.norm() < 1e-12);
}

#[test]
fn rotor_lag_is_first_order_and_clipped() {
    let (plant, params) = torque_free_plant();
    let mut state = PlantState::at_rest(0.0);
    let mut cmd = [0.5; NUM_ROTORS];
    cmd[0] = 1.7; // clipped to 1
    cmd[1] = -3.0; // clipped to 0
    for _ in 0..30 {
        plant
            .step(&mut state, &cmd, &Exogenous::none(), 1e-3)
            .unwrap();
    }
    // RK4 applied to τ u̇ = 1 − u multiplies the error by the degree-4 Taylor polynomial
    // of e^{−h}, h = dt/τ, each step: an exact closed form for the discrete response.
    let h: f64 = 1e-3 / params.actuator_time_constant;
    let growth = 1.0 - h + h * h / 2.0 - h.powi(3) / 6.0 + h.powi(4) / 24.0;
    let expected = 1.0 - growth.powi(30);
    assert!((state.rotors[0] - expected).abs() < 1e-14);
    assert!(state.rotors[1].abs() < 1e-15);
    assert!((state.rotors[2] - 0.5 * expected).abs() < 1e-14);
    // ... and the continuous lag 1 − e^{−t/τ} to RK4's local accuracy.
    assert!((expected - (1.0 - (-0.03 / params.actuator_time_constant).exp())).abs() < 1e-6);
}

#[test]
fn disturbance_enters_the_rate_dynamics_directly() {
    let (plant, _) = torque_free_plant();
    let mut state = PlantState::at_rest(0.0);
    let d = Vector3::new(0.5, -0.2, 0.1);
    plant
        .step(
            &mut state,
            &[0.0; NUM_ROTORS],
            &Exogenous::angular_acceleration(d),
            1e-3,
        )
        .unwrap();
    // From rest, ω(t) = d t plus the gyroscopic term, quadratic in ω: below
    // |d|² t³ max(I)/min(I) ≈ 2e-9 · 6 after one millisecond.
    assert!((state.rates - d * 1e-3).norm() < 1e-9);
}

#[test]
fn invalid_parameters_are_errors_naming_the_field() {
    use uam_core::{Error, Problem};
    let mut p = VehicleParams::<f64>::paper();
    p.inertia.y = -1.0;
    assert_eq!(
        Plant::new(p, [false; NUM_ROTORS]).unwrap_err(),
        Error::invalid("inertia[1]", Problem::NotPositive)
    );
    let mut p = VehicleParams::<f64>::paper();
    p.actuator_time_constant = f64::NAN;
    assert_eq!(
        p.validated().unwrap_err(),
        Error::invalid("actuator_time_constant", Problem::NotFinite)
    );
    let mut p = VehicleParams::<f64>::paper();
    p.mass = 0.0;
    assert!(p.validated().unwrap_err().to_string().starts_with("mass"));
    let (plant, _) = torque_free_plant();
    let mut state = PlantState::at_rest(0.0);
    let mut cmd = [0.5; NUM_ROTORS];
    cmd[3] = f64::NAN;
    assert!(
        plant
            .step(&mut state, &cmd, &Exogenous::none(), 1e-3)
            .is_err()
    );
    assert!(
        plant
            .step(&mut state, &[0.5; 8], &Exogenous::none(), 0.0)
            .is_err()
    );
}
