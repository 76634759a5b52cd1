//! INDI's estimate and its Butterworth filter against closed forms: the filter's
//! frequency response and a reference design, and INDI's small-step response against the
//! exact discretisation of the linear loop it should leave untouched on the model's own
//! plant. Its zero steady error under case 1's constant disturbance is in `estimator.rs`,
//! flown by the same case-1 loop as the observer's.

use nalgebra::{Complex, SMatrix, SVector, Vector3};
use uam_core::environment::NoDisturbance;
use uam_core::estimation::{
    Butterworth2, DisturbanceEstimator, DisturbanceObserver, EstimatorInput, IndiEstimator,
    NoEstimate,
};
use uam_core::sim::{ClosedLoop, FlightPlan, StepCommand};
use uam_core::{
    AllocationMethod, Autopilot, AutopilotGains, Error, Measurement, NUM_ROTORS, Plant, Problem,
    VehicleParams,
};

/// |H(e^{jωΔt})| of the filter at `hz`.
fn gain(f: &Butterworth2<f64>, hz: f64, dt: f64) -> f64 {
    let (b, a) = f.coefficients();
    let w = -2.0 * std::f64::consts::PI * hz * dt;
    let z1 = Complex::new(w.cos(), w.sin());
    let num = z1 * z1 * b[2] + z1 * b[1] + b[0];
    let den = z1 * z1 * a[1] + z1 * a[0] + 1.0;
    (num.norm_sqr() / den.norm_sqr()).sqrt()
}

#[test]
fn butterworth_has_unit_dc_gain_and_minus_3_db_at_its_cutoff() {
    for (fc, dt) in [(20.0, 1e-3), (5.0, 1e-2), (400.0, 1e-3), (1.0, 2e-3)] {
        let f = Butterworth2::new(fc, dt).unwrap();
        assert!((gain(&f, 0.0, dt) - 1.0).abs() < 1e-12, "{fc} Hz DC");
        assert!(
            (gain(&f, fc, dt) - 0.5f64.sqrt()).abs() < 1e-12,
            "{fc} Hz cutoff"
        );
        // Maximally flat and monotone below the cutoff; −12 dB/octave well above it
        // (while below Nyquist's warping).
        let mut last = 1.0;
        for i in 1..=20 {
            let g = gain(&f, fc * f64::from(i) / 20.0, dt);
            assert!(g <= last + 1e-15);
            last = g;
        }
        if fc * dt < 0.02 {
            let octave = gain(&f, 8.0 * fc, dt) / gain(&f, 16.0 * fc, dt);
            assert!((octave / 4.0 - 1.0).abs() < 0.08, "{fc} Hz: {octave}");
        }
    }
}

#[test]
fn butterworth_matches_scipys_design() {
    // scipy.signal.butter(2, 20 / 500) (20 Hz at 1 kHz; scipy 1.x, bilinear with prewarping).
    let f = Butterworth2::<f64>::new(20.0, 1e-3).unwrap();
    let (b, a) = f.coefficients();
    let want_b = [
        0.00362168151492864,
        0.00724336302985728,
        0.00362168151492864,
    ];
    let want_a = [-1.822694925196308, 0.8371816512560226];
    for i in 0..3 {
        assert!((b[i] - want_b[i]).abs() < 1e-15, "b{i} {}", b[i]);
    }
    for i in 0..2 {
        assert!((a[i] - want_a[i]).abs() < 1e-15, "a{} {}", i + 1, a[i]);
    }
}

#[test]
fn butterworth_in_time_settles_and_attenuates_a_sine_at_its_cutoff() {
    let (fc, dt) = (20.0, 1e-3);
    let f = Butterworth2::new(fc, dt).unwrap();
    // Held at its input; the rounding of b and a is amplified by 1/(1 + a₁ + a₂) ≈ 69 at DC.
    let mut s = f.settled(3.0);
    for _ in 0..100 {
        assert!((f.step(&mut s, 3.0) - 3.0f64).abs() < 3.0 * 100.0 * f64::EPSILON);
    }
    // A sine at the cutoff, after its transient: amplitude 1/√2.
    let mut s = f.settled(0.0);
    let mut peak: f64 = 0.0;
    for k in 0..4000 {
        let y = f.step(
            &mut s,
            (2.0 * std::f64::consts::PI * fc * dt * k as f64).sin(),
        );
        if k >= 2000 {
            peak = peak.max(y.abs());
        }
    }
    assert!((peak - 0.5f64.sqrt()).abs() < 2e-3, "{peak}");
}

#[test]
fn butterworth_refuses_a_cutoff_it_cannot_have() {
    let bad = |fc: f64, dt: f64| match Butterworth2::new(fc, dt) {
        Err(Error::Invalid { field, problem }) => (field, problem),
        other => panic!("{fc} Hz, {dt} s: {other:?}"),
    };
    assert_eq!(bad(500.0, 1e-3), ("cutoff_hz", Problem::AboveNyquist));
    assert_eq!(bad(600.0, 1e-3), ("cutoff_hz", Problem::AboveNyquist));
    assert_eq!(bad(0.0, 1e-3).0, "cutoff_hz");
    assert_eq!(bad(-1.0, 1e-3).0, "cutoff_hz");
    assert_eq!(bad(f64::NAN, 1e-3).0, "cutoff_hz");
    assert_eq!(bad(f64::INFINITY, 1e-3).0, "cutoff_hz");
    assert_eq!(bad(20.0, 0.0).0, "dt");
    assert_eq!(bad(20.0, f64::NAN).0, "dt");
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

/// e^A by scaling and squaring of its Taylor series (‖A‖ here is ~0.1, so 2⁴ and 18 terms
/// are well below f64 rounding).
fn expm(a: SMatrix<f64, 4, 4>) -> SMatrix<f64, 4, 4> {
    let scaled = a / 16.0;
    let (mut sum, mut term) = (
        SMatrix::<f64, 4, 4>::identity(),
        SMatrix::<f64, 4, 4>::identity(),
    );
    for k in 1..18 {
        term = term * scaled / f64::from(k);
        sum += term;
    }
    (0..4).fold(sum, |m, _| m * m)
}

/// The roll loop linearised: x = (φ, p, M), φ̇ = p, ṗ = M/I_x, τ_a Ṁ = M_c − M, the rotor
/// lag exact; M_c held over each period at I_x((φ_c − φ)/τ_φ − p)/τ_p, eqs. 13 and 28 for
/// a pure roll (no gyroscopic term, no estimate). The roll angle at each period start.
fn linear_roll(phi_c: f64, dt: f64, steps: usize) -> Vec<f64> {
    let p = VehicleParams::<f64>::paper();
    let g = AutopilotGains::<f64>::paper();
    let (ix, tau) = (p.inertia.x, p.actuator_time_constant);
    // The ZOH discretisation by the exponential of [[A, B], [0, 0]] Δt.
    let mut aug = SMatrix::<f64, 4, 4>::zeros();
    aug[(0, 1)] = 1.0;
    aug[(1, 2)] = 1.0 / ix;
    aug[(2, 2)] = -1.0 / tau;
    aug[(2, 3)] = 1.0 / tau;
    let e = expm(aug * dt);
    let (phi_m, gam) = (
        e.fixed_view::<3, 3>(0, 0).into_owned(),
        e.fixed_view::<3, 1>(0, 3).into_owned(),
    );
    let mut x = SVector::<f64, 3>::zeros();
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        out.push(x[0]);
        let mc = ix * ((phi_c - x[0]) / g.tau_outer.x - x[1]) / g.tau_inner.x;
        x = phi_m * x + gam * mc;
    }
    out
}

#[test]
fn indi_leaves_the_models_own_plant_to_the_linear_loop() {
    // On the model's plant without disturbance INDI's actuator model explains every
    // acceleration, so its estimate stays ~0 through the transient (where the rotor lag
    // makes the commanded and acting moments differ) and a small roll step follows the
    // linear loop; an estimator without the lag would not.
    let model = VehicleParams::<f64>::paper();
    let (dt, n, phi_c) = (1e-3, 1500, 0.5f64.to_radians());
    let want = linear_roll(phi_c, dt, n);
    let cl = ClosedLoop::new(
        Plant::new(model, [false; NUM_ROTORS]).unwrap(),
        autopilot(model),
        dt,
        1,
    )
    .unwrap();
    let steps = [StepCommand {
        time: 0.0,
        euler: Vector3::new(phi_c, 0.0, 0.0),
    }];
    let fly = |estimator: &mut dyn DisturbanceEstimator<f64>| {
        let (mut roll, mut estimate) = (Vec::new(), 0.0f64);
        let mut state = cl.hover_state();
        cl.run(
            &mut state,
            &FlightPlan::commands(&steps),
            n,
            &mut NoDisturbance,
            estimator,
            |s| {
                roll.push(s.euler.x);
                estimate = estimate.max(s.estimate.amax());
            },
        )
        .unwrap();
        (roll, estimate)
    };
    for (name, (roll, estimate)) in [
        ("none", fly(&mut NoEstimate)),
        (
            "indi",
            fly(&mut IndiEstimator::new(&model, 20.0, dt).unwrap()),
        ),
    ] {
        let worst = roll
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-6 * phi_c,
            "{name}: {worst} rad off the linear loop"
        );
        // The roll acceleration peaks near 0.1 rad/s²; the estimate is 5 orders below.
        assert!(estimate < 1e-6, "{name}: estimate up to {estimate}");
    }
    // Chen's observer takes the rotor lag for a disturbance during the transient.
    let (_, lagged) = fly(&mut DisturbanceObserver::new(&model, Vector3::repeat(30.0)).unwrap());
    assert!(lagged > 1e-3, "observer: {lagged}");
    // The step is a real transient (a quarter of it is done by 0.3 s).
    assert!(want[300] > 0.25 * phi_c && want[300] < phi_c);
}

fn input(rates: Vector3<f64>) -> EstimatorInput<f64> {
    EstimatorInput {
        time: 0.0,
        measurement: Measurement {
            euler: Vector3::zeros(),
            rates,
            velocity: Vector3::zeros(),
        },
        command: Vector3::zeros(),
    }
}

#[test]
fn indi_estimate_has_no_side_effect_and_update_filters_the_residual() {
    // Rotors off (M = 0), a constant d on p alone: p_k = d k Δt exactly, so every y is d,
    // and the filter settled on the first y holds it.
    let model = VehicleParams::<f64>::paper();
    let dt = 1e-3;
    let mut indi = IndiEstimator::new(&model, 20.0, dt).unwrap();
    let d = 0.7;
    let zero = Vector3::zeros();
    assert_eq!(indi.estimate(&input(zero)).unwrap().mean, zero);
    for k in 0..50 {
        let i = input(Vector3::new(d * dt * f64::from(k), 0.0, 0.0));
        let first = indi.estimate(&i).unwrap();
        assert_eq!(indi.estimate(&i).unwrap().mean, first.mean);
        if k >= 1 {
            assert!(
                (first.mean - Vector3::new(d, 0.0, 0.0)).amax() < 1e-9,
                "{k}: {}",
                first.mean
            );
        }
        indi.update(&i, &first, &zero, dt).unwrap();
    }
    indi.reset();
    assert_eq!(
        indi.estimate(&input(Vector3::new(1.0, 0.0, 0.0)))
            .unwrap()
            .mean,
        zero
    );
}

#[test]
fn indi_refuses_bad_input() {
    let model = VehicleParams::<f64>::paper();
    let mut indi = IndiEstimator::new(&model, 20.0, 1e-3).unwrap();
    let field = |r: Result<(), Error>| match r {
        Err(Error::Invalid { field, problem }) => (field, problem),
        other => panic!("{other:?}"),
    };
    let i = input(Vector3::zeros());
    let e = indi.estimate(&i).unwrap();
    assert_eq!(
        field(indi.update(&i, &e, &Vector3::zeros(), 2e-3)),
        ("dt", Problem::Changed)
    );
    assert_eq!(field(indi.update(&i, &e, &Vector3::zeros(), 0.0)).0, "dt");
    assert_eq!(
        field(indi.update(&i, &e, &Vector3::new(f64::NAN, 0.0, 0.0), 1e-3)).0,
        "allocated_moment"
    );
    let nan = input(Vector3::new(0.0, f64::NAN, 0.0));
    assert_eq!(field(indi.estimate(&nan).map(|_| ())).0, "rates");
    assert_eq!(
        field(indi.update(&nan, &e, &Vector3::zeros(), 1e-3)).0,
        "rates"
    );
    let mut bad = model;
    bad.actuator_time_constant = 0.0;
    assert!(matches!(
        IndiEstimator::new(&bad, 20.0, 1e-3),
        Err(Error::Invalid {
            field: "actuator_time_constant",
            ..
        })
    ));
    assert!(matches!(
        IndiEstimator::new(&model, 500.0, 1e-3),
        Err(Error::Invalid {
            field: "cutoff_hz",
            problem: Problem::AboveNyquist
        })
    ));
}
