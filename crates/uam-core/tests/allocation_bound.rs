//! The saturation-aware allocator's iteration bound, over wrenches within and far beyond
//! reach and rotor healths with failed and degraded rotors; and its bounded least squares
//! against an independent reference that enumerates every working set.

use nalgebra::{SMatrix, SVector, Vector4};
use proptest::prelude::*;
use uam_core::control::{MAX_ITERATIONS, PRIORITY_WEIGHTS, REGULARISATION};
use uam_core::{AllocationMethod, Allocator, Error, NUM_ROTORS, VehicleParams, Wrench};

type Psi = SMatrix<f64, 4, NUM_ROTORS>;

/// Authority of each axis about hover, the normalisation the allocator documents.
fn axis_scale() -> Vector4<f64> {
    let p = VehicleParams::<f64>::paper();
    let k = 4.0 * p.rotor_thrust_max();
    Vector4::new(k, k * p.arm[1], k * p.arm[0], k * p.torque_coefficient)
}

/// Ψ of eq. 52 by hand (rotors 1,2 at (+2, +1), 3,4 (+2, −1), 5,6 (−2, −1), 7,8 (−2, +1) m;
/// spin (−1)^(i+1); column i = η T_max [−1, −y_i, x_i, s_i C_q]), each column times its
/// rotor's health.
fn psi_by_hand(health: &[f64; NUM_ROTORS]) -> Psi {
    let k = 0.85 * 925.0;
    let xy = [
        (2.0, 1.0),
        (2.0, 1.0),
        (2.0, -1.0),
        (2.0, -1.0),
        (-2.0, -1.0),
        (-2.0, -1.0),
        (-2.0, 1.0),
        (-2.0, 1.0),
    ];
    SMatrix::from_fn(|r, i| {
        let (x, y) = xy[i];
        let spin = if i % 2 == 0 { 1.0 } else { -1.0 };
        health[i] * k * [-1.0, -y, x, spin * 0.05][r]
    })
}

/// An allocator for these rotor healths, or `None` when the rotors left cannot control
/// all four axes (then that must be the error).
fn allocator<T: uam_core::Real>(health: &[f64; NUM_ROTORS]) -> Option<Allocator<T>> {
    let params = VehicleParams::<T>::paper();
    let mut a = Allocator::new(
        &params,
        AllocationMethod::SaturationAware,
        [false; NUM_ROTORS],
    )
    .unwrap();
    match a.set_health(&health.map(nalgebra::convert)) {
        Ok(()) => Some(a),
        Err(e) => {
            assert_eq!(e, Error::AllocationRankDeficient);
            None
        }
    }
}

/// Each rotor healthy, degraded or failed.
fn healths() -> impl Strategy<Value = [f64; NUM_ROTORS]> {
    prop::array::uniform8(prop_oneof![
        4 => Just(1.0),
        1 => 0.05..1.0f64,
        1 => Just(0.0),
    ])
}

/// What the wrench is: far beyond reach, near hover, or produced by some throttle.
#[derive(Debug, Clone)]
enum Command {
    Wrench([f64; 4]),
    /// Ψ u for this u, which may lie outside the box (then the wrench may be out of reach).
    Throttle([f64; NUM_ROTORS]),
}

fn commands() -> impl Strategy<Value = Command> {
    prop_oneof![
        (
            -20000.0..2000.0f64,
            -8000.0..8000.0f64,
            -15000.0..15000.0f64,
            -2500.0..2500.0f64
        )
            .prop_map(|(t, l, m, n)| Command::Wrench([t, l, m, n])),
        (
            -4500.0..-1800.0f64,
            -1500.0..1500.0f64,
            -3000.0..3000.0f64,
            -300.0..300.0f64
        )
            .prop_map(|(t, l, m, n)| Command::Wrench([t, l, m, n])),
        prop::array::uniform8(-0.3..1.3f64).prop_map(Command::Throttle),
        prop::array::uniform8(0.0..=1.0f64).prop_map(Command::Throttle),
    ]
}

fn wrench_of(command: &Command, psi: &Psi) -> Vector4<f64> {
    match command {
        Command::Wrench(w) => Vector4::from(*w),
        Command::Throttle(u) => psi * SVector::<f64, NUM_ROTORS>::from(*u),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4000))]

    #[test]
    fn every_allocation_converges_within_the_iteration_bound(
        health in healths(),
        command in commands(),
    ) {
        let Some(a) = allocator::<f64>(&health) else { return Ok(()) };
        let psi = psi_by_hand(&health);
        let w = wrench_of(&command, &psi);
        let (out, report) = a.allocate_with_report(&Wrench::from_vector(&w)).unwrap();
        prop_assert_eq!(out, a.allocate(&Wrench::from_vector(&w)).unwrap());
        // Each bounded least squares stopped at its optimum (the KKT conditions), not at
        // the cap, within MAX_ITERATIONS subproblem solves.
        prop_assert!(report.converged, "capped at {} iterations: w {w}, health {health:?}", report.iterations);
        prop_assert!(report.iterations <= 2 * MAX_ITERATIONS);
        let u = SVector::<f64, NUM_ROTORS>::from(out.throttle);
        for i in 0..NUM_ROTORS {
            prop_assert!((0.0..=1.0).contains(&u[i]));
            if health[i] == 0.0 {
                prop_assert_eq!(u[i], 0.0);
            }
        }
        let achieved_err = (out.achieved.to_vector() - psi * u).component_div(&axis_scale());
        prop_assert!(achieved_err.amax() < 1e-12);
        // A wrench some in-range throttle produces is produced, whatever the healths.
        if let Command::Throttle(t) = &command {
            if t.iter().all(|x| (0.0..=1.0).contains(x)) {
                let err = out.unallocated.to_vector().component_div(&axis_scale());
                prop_assert!(err.amax() < 1e-9, "feasible wrench missed by {err}");
            }
        }
        // The same in f32 (where ε is 10 f32 epsilons).
        if let Some(a32) = allocator::<f32>(&health) {
            let (_, report32) = a32
                .allocate_with_report(&Wrench::from_vector(&w.map(|x| x as f32)))
                .unwrap();
            prop_assert!(report32.converged, "f32 capped: w {w}, health {health:?}");
            prop_assert!(report32.iterations <= 2 * MAX_ITERATIONS);
        }
    }
}

/// min ½‖A u − b‖² + ½ε‖u − u_ref‖² over 0 ≤ u ≤ 1 (failed rotors at 0), by enumerating
/// all 3⁸ working sets (each rotor free, at 0 or at 1): the minimiser is the minimiser of
/// its own working set's equality-constrained problem, and every working set whose
/// minimiser lies in the box gives an upper bound, so the best of those is the optimum.
fn enumerated_minimiser(
    a: &Psi,
    b: &Vector4<f64>,
    u_ref: &SVector<f64, NUM_ROTORS>,
    failed: &[bool; NUM_ROTORS],
) -> SVector<f64, NUM_ROTORS> {
    let eps = REGULARISATION;
    let h = a.transpose() * a + SMatrix::<f64, NUM_ROTORS, NUM_ROTORS>::identity() * eps;
    let g = -(a.transpose() * b) - u_ref * eps;
    let f = |u: &SVector<f64, NUM_ROTORS>| 0.5 * (u.transpose() * h * u)[0] + g.dot(u);
    let mut best = (f64::INFINITY, SVector::zeros());
    'sets: for code in 0..3usize.pow(NUM_ROTORS as u32) {
        let mut held = [None; NUM_ROTORS];
        let mut c = code;
        for i in 0..NUM_ROTORS {
            held[i] = match c % 3 {
                0 => None,
                1 => Some(0.0),
                _ => Some(1.0),
            };
            c /= 3;
            if failed[i] && held[i] != Some(0.0) {
                continue 'sets;
            }
        }
        // Free rows: H_FF x_F = −(g_F + H_FB u_B); held rows: identity.
        let mut m = h;
        let mut rhs = -g;
        for i in 0..NUM_ROTORS {
            if let Some(v) = held[i] {
                for j in 0..NUM_ROTORS {
                    rhs[j] -= h[(j, i)] * v;
                }
            }
        }
        for i in 0..NUM_ROTORS {
            if let Some(v) = held[i] {
                m.row_mut(i).fill(0.0);
                m.column_mut(i).fill(0.0);
                m[(i, i)] = 1.0;
                rhs[i] = v;
            }
        }
        let Some(chol) = m.cholesky() else { continue };
        let x = chol.solve(&rhs);
        if x.iter().all(|&v| (-1e-12..=1.0 + 1e-12).contains(&v)) {
            let x = x.map(|v| v.clamp(0.0, 1.0));
            let value = f(&x);
            if value < best.0 {
                best = (value, x);
            }
        }
    }
    best.1
}

/// The problem's A and b for these weights: rows of Ψ and w scaled by √weight / scale.
fn weighted(psi: &Psi, w: &Vector4<f64>, weights: &[f64; 4]) -> (Psi, Vector4<f64>) {
    let scale = axis_scale();
    let s = Vector4::from_fn(|r, _| weights[r].sqrt() / scale[r]);
    let mut a = *psi;
    for r in 0..4 {
        a.row_mut(r).scale_mut(s[r]);
    }
    (a, w.component_mul(&s))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn matches_the_enumerated_bounded_least_squares(
        failed in prop::option::of(0usize..NUM_ROTORS),
        command in commands(),
    ) {
        let mut health = [1.0; NUM_ROTORS];
        if let Some(i) = failed {
            health[i] = 0.0;
        }
        let failed = health.map(|h| h == 0.0);
        let a = allocator::<f64>(&health).unwrap();
        let psi = psi_by_hand(&health);
        let w = wrench_of(&command, &psi);
        // Ψ⁺ by SVD, not the allocator's Cholesky.
        let u_ref = psi.pseudo_inverse(1e-9).unwrap() * w;
        prop_assume!(u_ref.iter().any(|&u| !(0.0..=1.0).contains(&u)));
        let out = a.allocate(&Wrench::from_vector(&w)).unwrap();
        let ours = out.unallocated.to_vector().component_div(&axis_scale());
        // When some in-range throttle produces w (the equally weighted optimum leaves
        // nothing), ours does too.
        let (a1, b1) = weighted(&psi, &w, &[1.0; 4]);
        let exact = enumerated_minimiser(&a1, &b1, &u_ref, &failed);
        let exact_residual = (w - psi * exact).component_div(&axis_scale());
        if exact_residual.amax() < 1e-10 {
            prop_assert!(ours.amax() < 1e-9, "reachable w {w} missed by {ours}");
        }
        // Otherwise roll and pitch are no worse than at the weighted optimum (the polish
        // after it only reduces them).
        let (a2, b2) = weighted(&psi, &w, &PRIORITY_WEIGHTS);
        let optimum = enumerated_minimiser(&a2, &b2, &u_ref, &failed);
        let reference = (w - psi * optimum).component_div(&axis_scale());
        let rp = |r: &Vector4<f64>| r.y * r.y + r.z * r.z;
        prop_assert!(rp(&ours) <= rp(&reference) + 1e-9,
            "roll/pitch error {} above the optimum's {}: w {w}", rp(&ours), rp(&reference));
    }
}
