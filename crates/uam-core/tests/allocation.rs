//! Property tests of control allocation.

use nalgebra::{SVector, Vector3, Vector4};
use proptest::prelude::*;
use uam_core::control::{PRIORITY_WEIGHTS, REGULARISATION};
use uam_core::{AllocationMethod, Allocator, Error, NUM_ROTORS, VehicleParams, Wrench};

fn allocator(method: AllocationMethod, failed: [bool; NUM_ROTORS]) -> Allocator<f64> {
    Allocator::new(&VehicleParams::paper(), method, failed).unwrap()
}

/// Authority of each axis about hover, the normalisation the allocator documents.
fn axis_scale() -> Vector4<f64> {
    let p = VehicleParams::<f64>::paper();
    let k = 4.0 * p.rotor_thrust_max();
    Vector4::new(k, k * p.arm[1], k * p.arm[0], k * p.torque_coefficient)
}

fn wrench(v: Vector4<f64>) -> Wrench<f64> {
    Wrench::from_vector(&v)
}

fn throttles() -> impl Strategy<Value = [f64; NUM_ROTORS]> {
    prop::array::uniform8(0.0..=1.0f64)
}

#[test]
fn effectiveness_matches_eqs_6_to_9_by_hand() {
    // Rotor 1 at (+2, +1), spin +1: F_z = -ηT, L = -y ηT, M = x ηT, N = C_q ηT.
    let a = allocator(AllocationMethod::PseudoInverse, [false; NUM_ROTORS]);
    let k = 0.85 * 925.0;
    let col = a.effectiveness().column(0).into_owned();
    assert!((col - Vector4::new(-k, -k, 2.0 * k, 0.05 * k)).norm() < 1e-9);
    // Rotor 6 (index 5) at (-2, -1), spin -1.
    let col = a.effectiveness().column(5).into_owned();
    assert!((col - Vector4::new(-k, k, -2.0 * k, -0.05 * k)).norm() < 1e-9);
    // Hover yaw authority ≈ 157 N·m and roll ≈ 3145 N·m, as NOTES.md says.
    assert!((axis_scale().w - 157.25).abs() < 0.01);
    assert!((axis_scale().y - 3145.0).abs() < 0.01);
}

#[test]
fn pseudo_inverse_is_a_right_inverse() {
    let a = allocator(AllocationMethod::PseudoInverse, [false; NUM_ROTORS]);
    let prod = a.effectiveness() * a.pseudo_inverse();
    assert!((prod - nalgebra::Matrix4::identity()).norm() < 1e-12);
}

/// Ψ of eq. 52 by hand: rotors 1,2 at (+2, +1), 3,4 (+2, −1), 5,6 (−2, −1), 7,8 (−2, +1) m;
/// spin (−1)^(i+1); column i = η T_max [−1, −y_i, x_i, s_i C_q].
fn psi_by_hand() -> nalgebra::SMatrix<f64, 4, NUM_ROTORS> {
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
    nalgebra::SMatrix::from_fn(|r, i| {
        let (x, y) = xy[i];
        let spin = if i % 2 == 0 { 1.0 } else { -1.0 };
        k * [-1.0, -y, x, spin * 0.05][r]
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn a_feasible_wrench_is_reproduced(u in throttles()) {
        // Any wrench produced by some throttle in [0, 1]^8 is reproduced exactly by the
        // saturation-aware allocator (and by the pseudo-inverse when Ψ⁺w is in range).
        let a = allocator(AllocationMethod::SaturationAware, [false; NUM_ROTORS]);
        let w = a.effectiveness() * SVector::<f64, NUM_ROTORS>::from(u);
        let out = a.allocate(&wrench(w)).unwrap();
        let err = (out.achieved.to_vector() - w).component_div(&axis_scale());
        prop_assert!(err.amax() < 1e-9, "normalised error {err}");
    }

    #[test]
    fn outputs_lie_in_the_unit_box(
        t in -20000.0..2000.0f64, l in -8000.0..8000.0f64,
        m in -15000.0..15000.0f64, n in -800.0..800.0f64,
        sat in any::<bool>(),
    ) {
        let method = if sat { AllocationMethod::SaturationAware } else { AllocationMethod::PseudoInverse };
        let a = allocator(method, [false; NUM_ROTORS]);
        let out = a.allocate(&wrench(Vector4::new(t, l, m, n))).unwrap();
        prop_assert!(out.throttle.iter().all(|&u| (0.0..=1.0).contains(&u)));
        // The reported wrench is what these throttles produce through Ψ written out by
        // hand from the rotor layout of the paper notes (not the allocator's own matrix).
        let produced = psi_by_hand() * SVector::<f64, NUM_ROTORS>::from(out.throttle);
        let err = (out.achieved.to_vector() - produced).component_div(&axis_scale());
        prop_assert!(err.amax() < 1e-12, "achieved differs from Ψ u by {err}");
    }

    #[test]
    fn roll_and_pitch_never_worse_than_pseudo_inverse_then_clip(
        t in -9000.0..0.0f64, l in -6000.0..6000.0f64,
        m in -12000.0..12000.0f64, n in -600.0..600.0f64,
    ) {
        let w = Vector4::new(t, l, m, n);
        let ours = allocator(AllocationMethod::SaturationAware, [false; NUM_ROTORS]);
        let clip = allocator(AllocationMethod::PseudoInverse, [false; NUM_ROTORS]);
        let e = |a: &Allocator<f64>| {
            let out = a.allocate(&wrench(w)).unwrap();
            let r = out.unallocated.to_vector().component_div(&axis_scale());
            (r, SVector::<f64, NUM_ROTORS>::from(out.throttle))
        };
        let (ours_r, _) = e(&ours);
        let (clip_r, clip_u) = e(&clip);
        let rp = |r: &Vector4<f64>| r.y * r.y + r.z * r.z;
        // Optimality of the weighted problem bounds our roll/pitch error by the clipped
        // allocation's, plus the lower-priority terms the clipped one pays:
        // rp(ours) ≤ rp(clip) + w_T T(clip)² + w_N N(clip)² + ε‖u_clip − Ψ⁺w‖².
        let pinv_u = clip.pseudo_inverse() * w;
        let slack = PRIORITY_WEIGHTS[0] * clip_r.x.powi(2)
            + PRIORITY_WEIGHTS[3] * clip_r.w.powi(2)
            + REGULARISATION * (clip_u - pinv_u).norm_squared();
        prop_assert!(rp(&ours_r) <= rp(&clip_r) + slack + 1e-12,
            "ours {} clip {} slack {}", rp(&ours_r), rp(&clip_r), slack);
    }

    #[test]
    fn one_failed_rotor_still_hovers(failed in 0usize..NUM_ROTORS, yaw in -50.0..50.0f64) {
        let mut mask = [false; NUM_ROTORS];
        mask[failed] = true;
        let p = VehicleParams::<f64>::paper();
        let a = allocator(AllocationMethod::SaturationAware, mask);
        let hover = Vector4::new(-p.mass * p.gravity, 0.0, 0.0, yaw);
        let out = a.allocate(&wrench(hover)).unwrap();
        prop_assert_eq!(out.throttle[failed], 0.0);
        let err = out.unallocated.to_vector().component_div(&axis_scale());
        prop_assert!(err.amax() < 1e-9, "hover with rotor {} failed: {}", failed + 1, err);
    }
}

#[test]
fn too_many_failed_rotors_is_an_error() {
    // Losing both rotors of two adjacent arms leaves no roll and pitch independence.
    let mut mask = [false; NUM_ROTORS];
    mask[..4].iter_mut().for_each(|m| *m = true);
    assert_eq!(
        Allocator::new(
            &VehicleParams::<f64>::paper(),
            AllocationMethod::default(),
            mask
        )
        .unwrap_err(),
        Error::AllocationRankDeficient
    );
}

#[test]
fn nan_command_is_an_error() {
    let a = allocator(AllocationMethod::SaturationAware, [false; NUM_ROTORS]);
    let w = Wrench {
        thrust: f64::NAN,
        moment: Vector3::zeros(),
    };
    assert!(matches!(
        a.allocate(&w),
        Err(Error::Invalid {
            field: "thrust_command",
            ..
        })
    ));
}
