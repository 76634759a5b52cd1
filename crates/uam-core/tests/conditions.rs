//! Real flight conditions against hand calculations: rotor drag and flapping for one rotor
//! and for the vehicle in a steady wind, the thrust moment of a CG offset, a payload by
//! the parallel-axis theorem, gusts in closed form, allocator reloads, and bad input.

use nalgebra::{UnitQuaternion, Vector3};
use uam_core::environment::{
    Disturbance, DisturbanceChange, Dryden, DrydenConfig, Gust, GustShape, MeanWind, W20_MODERATE,
};
use uam_core::sim::{Event, FlightPlan, StepCommand, TimedEvent};
use uam_core::vehicle::Exogenous;
use uam_core::vehicle::{RotorAero, RotorHubs};
use uam_core::{
    AllocationMethod, Allocator, Error, NUM_ROTORS, PayloadChange, Plant, PlantState, Problem,
    VehicleParams, Wrench,
};

fn one_rotor_at(x: f64, y: f64, z: f64) -> RotorHubs<f64> {
    let mut hubs = RotorHubs {
        x: [0.0; NUM_ROTORS],
        y: [0.0; NUM_ROTORS],
        z: [0.0; NUM_ROTORS],
    };
    hubs.x[0] = x;
    hubs.y[0] = y;
    hubs.z[0] = z;
    hubs
}

#[test]
fn one_rotor_drag_and_flapping_by_hand() {
    // No body drag: only rotor 0 has thrust (4 × T_ref, so s = 2).
    let aero = RotorAero {
        drag_area: Vector3::zeros(),
        ..RotorAero::air_taxi()
    };
    let hubs = one_rotor_at(2.0, 1.0, -0.25);
    let mut thrust = [0.0; NUM_ROTORS];
    thrust[0] = 4.0 * aero.reference_thrust;
    // Air from ahead and from the right at (3, 4, 1) m/s through the body, rotating at ω.
    let v = Vector3::new(3.0, 4.0, 1.0);
    let w = Vector3::new(0.1, -0.2, 0.3);
    let loads = aero.loads(&v, &w, &hubs, &thrust, &Vector3::zeros());
    // By hand: v_hub = v + ω × ρ with ρ = (2, 1, −0.25):
    // ω × ρ = (−0.2·−0.25 − 0.3·1, 0.3·2 − 0.1·−0.25, 0.1·1 − (−0.2)·2) = (−0.25, 0.625, 0.5).
    let (vx, vy) = (3.0 - 0.25, 4.0 + 0.625);
    let s = 2.0;
    let (kd, kf) = (6.3, 0.5);
    let h = Vector3::new(-kd * s * vx, -kd * s * vy, 0.0);
    // ρ × H = (ρ_y·0 − ρ_z H_y, ρ_z H_x − ρ_x·0, ρ_x H_y − ρ_y H_x).
    let rho_cross_h = Vector3::new(0.25 * h.y, -0.25 * h.x, 2.0 * h.y - 1.0 * h.x);
    let flap = Vector3::new(-kf * s * vy, kf * s * vx, 0.0);
    assert!((loads.force - h).norm() < 1e-12, "{} vs {h}", loads.force);
    assert!((loads.moment - (rho_cross_h + flap)).norm() < 1e-12);
    // Nose up when the air comes from ahead, left roll when it comes from the right.
    assert!(loads.moment.y > 0.0 && loads.moment.x < 0.0);
}

#[test]
fn whole_vehicle_in_a_steady_headwind_by_hand() {
    // Level hover, 10 m/s of wind from the north (air velocity through the body +10 x),
    // every rotor at the hover thrust: H-force 8 · 6.3 · 10 = 504 N back, flapping
    // 8 · 0.5 · 10 = 40 N·m, H at 0.25 m above the CG: 0.25 · 504 = 126 N·m, nose up;
    // body drag ½ · 1.225 · 1.5 · 10² = 91.875 N.
    let params = VehicleParams::<f64>::paper();
    let plant = Plant::new(params, [false; NUM_ROTORS])
        .unwrap()
        .with_aero(RotorAero::air_taxi())
        .unwrap();
    let hover = params.mass * params.gravity / (8.0 * params.rotor_thrust_max());
    let state = PlantState::at_rest(hover);
    let loads = plant.aero_loads(&state, &Vector3::new(-10.0, 0.0, 0.0));
    let drag = 0.5 * 1.225 * 1.5 * 100.0;
    assert!((loads.force - Vector3::new(-504.0 - drag, 0.0, 0.0)).norm() < 1e-9);
    assert!((loads.moment - Vector3::new(0.0, 126.0 + 40.0, 0.0)).norm() < 1e-9);
    // The same wind from the east rolls the vehicle left with the same magnitude.
    let side = plant.aero_loads(&state, &Vector3::new(0.0, -10.0, 0.0));
    assert!((side.moment - Vector3::new(-166.0, 0.0, 0.0)).norm() < 1e-9);
    // A yawed vehicle sees the wind rotated into its body axes.
    let mut yawed = state;
    yawed.attitude = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let rotated = plant.aero_loads(&yawed, &Vector3::new(0.0, -10.0, 0.0));
    assert!((rotated.moment - loads.moment).norm() < 1e-9);
}

#[test]
fn cg_offset_moment_is_r_cross_f() {
    // Hover thrust T = m g at the rotors, CG at r: about the CG the thrust gives
    // (r_i − r) × F_i summed = −r × F_total = −r × (0, 0, −T) = (−r_y T, r_x T, 0)·(−1).
    let params = VehicleParams::<f64>::paper();
    let r = Vector3::new(0.08, -0.03, 0.2);
    let plant = Plant::new(params, [false; NUM_ROTORS])
        .unwrap()
        .with_cg_offset(r)
        .unwrap();
    let hover = params.mass * params.gravity / (8.0 * params.rotor_thrust_max());
    let f = plant.forces(&[hover; NUM_ROTORS]);
    let t = params.mass * params.gravity;
    let by_hand = -r.cross(&Vector3::new(0.0, 0.0, -t));
    assert!(
        (f.moment - by_hand).norm() < 1e-9,
        "{} vs {by_hand}",
        f.moment
    );
    assert!((f.thrust + t).abs() < 1e-9);
}

#[test]
fn payload_release_follows_the_parallel_axis_theorem() {
    let params = VehicleParams::<f64>::paper();
    let mut plant = Plant::new(params, [false; NUM_ROTORS]).unwrap();
    let (m, p) = (40.0, Vector3::new(0.3, 0.0, 0.5));
    plant
        .apply_payload(&PayloadChange {
            mass: -m,
            position: p,
        })
        .unwrap();
    let m1 = params.mass - m;
    let cg = -p * m / m1;
    assert!((plant.cg_offset() - cg).norm() < 1e-12);
    // I about the new CG: I0 (about the old CG, the origin) + M0 |c|² terms − m |p − c|²
    // terms, axis by axis (I_xx = Σ m (y² + z²), …).
    let axis = |d: Vector3<f64>| {
        Vector3::new(
            d.y * d.y + d.z * d.z,
            d.x * d.x + d.z * d.z,
            d.x * d.x + d.y * d.y,
        )
    };
    let expected = params.inertia + axis(cg) * params.mass - axis(p - cg) * m;
    assert!((plant.params().inertia - expected).norm() < 1e-9);
    assert!((plant.params().mass - m1).abs() < 1e-12);
    // Releasing more than the vehicle weighs is refused, the plant unchanged.
    let before = plant;
    assert_eq!(
        plant.apply_payload(&PayloadChange {
            mass: -1000.0,
            position: Vector3::zeros(),
        }),
        Err(Error::invalid("mass", Problem::OutOfRange))
    );
    assert_eq!(plant, before);
    // Releasing 10 kg from 100 m off the centre of gravity would take away 10·100² kg·m²,
    // more than any moment of inertia the vehicle has: refused naming the position.
    assert_eq!(
        plant.apply_payload(&PayloadChange {
            mass: -10.0,
            position: Vector3::new(0.0, 100.0, 0.0),
        }),
        Err(Error::invalid("position", Problem::OutOfRange))
    );
    assert_eq!(plant, before);
}

#[test]
fn gusts_match_their_closed_forms() {
    let a = Vector3::new(4.0, -2.0, 1.0);
    let h = Vector3::new(20.0, 30.0, 10.0);
    let (onset, speed) = (1.5, 8.0);
    for shape in [GustShape::FullCosine, GustShape::RampHold] {
        let g = Gust::new(shape, onset, a, h, speed).unwrap();
        for k in 0..2000 {
            let t = k as f64 * 0.005;
            let s = speed * (t - onset);
            let got = g.at(t);
            for i in 0..3 {
                let ramp = a[i] / 2.0 * (1.0 - (std::f64::consts::PI * s / h[i]).cos());
                let want = match shape {
                    GustShape::FullCosine if (0.0..=2.0 * h[i]).contains(&s) => ramp,
                    GustShape::FullCosine => 0.0,
                    GustShape::RampHold if s < 0.0 => 0.0,
                    GustShape::RampHold if s <= h[i] => ramp,
                    GustShape::RampHold => a[i],
                };
                assert!((got[i] - want).abs() <= 1e-12, "{shape:?} t={t} axis {i}");
            }
        }
    }
    assert_eq!(
        Gust::new(
            GustShape::FullCosine,
            0.0,
            a,
            Vector3::new(1.0, -1.0, 1.0),
            1.0
        ),
        Err(Error::invalid("length[1]", Problem::NotPositive))
    );
}

#[test]
fn disturbance_changes_and_resets() {
    let state = PlantState::at_rest(0.5);
    let mut wind = MeanWind::new(Vector3::new(1.0, 2.0, 0.0)).unwrap();
    wind.apply(&DisturbanceChange::MeanWind(Vector3::new(-3.0, 0.0, 0.0)));
    assert_eq!(
        wind.sample(0.0, &state),
        Exogenous::wind(Vector3::new(-3.0, 0.0, 0.0))
    );
    wind.reset();
    assert_eq!(wind.sample(0.0, &state).wind, Vector3::new(1.0, 2.0, 0.0));
}

fn moderate(seed: u64) -> DrydenConfig<f64> {
    DrydenConfig {
        altitude: 30.0,
        wind_speed_20ft: W20_MODERATE,
        airspeed: 10.0,
        min_airspeed: 1.0,
        direction: 0.0,
        seed,
    }
}

#[test]
fn dryden_is_deterministic_and_resets() {
    let state = PlantState::at_rest(0.5);
    let mut a = Dryden::new(moderate(4), 1e-3).unwrap();
    let mut b = Dryden::new(moderate(4), 1e-3).unwrap();
    let mut c = Dryden::new(moderate(5), 1e-3).unwrap();
    let first: Vec<_> = (0..500)
        .map(|k| a.sample(k as f64 * 1e-3, &state).wind)
        .collect();
    let second: Vec<_> = (0..500)
        .map(|k| b.sample(k as f64 * 1e-3, &state).wind)
        .collect();
    let other: Vec<_> = (0..500)
        .map(|k| c.sample(k as f64 * 1e-3, &state).wind)
        .collect();
    assert_eq!(first, second);
    assert_ne!(first, other);
    a.reset();
    let again: Vec<_> = (0..500)
        .map(|k| a.sample(k as f64 * 1e-3, &state).wind)
        .collect();
    assert_eq!(first, again);
    // Altitudes outside the low-altitude form are refused.
    for h in [1.0, 400.0, f64::NAN] {
        let cfg = DrydenConfig {
            altitude: h,
            ..moderate(0)
        };
        assert!(matches!(
            Dryden::new(cfg, 1e-3),
            Err(Error::Invalid {
                field: "altitude",
                ..
            })
        ));
    }
}

#[test]
fn allocator_reload_zeroes_a_failed_column_and_keeps_a_failed_reload_out() {
    let params = VehicleParams::<f64>::paper();
    let mut alloc = Allocator::new(&params, AllocationMethod::SaturationAware, [false; 8]).unwrap();
    let fresh = Allocator::new(
        &params,
        AllocationMethod::SaturationAware,
        [true, false, false, false, false, false, false, false],
    )
    .unwrap();
    let mut health = [1.0; NUM_ROTORS];
    health[0] = 0.0;
    alloc.set_health(&health).unwrap();
    assert_eq!(alloc.effectiveness(), fresh.effectiveness());
    assert_eq!(alloc.pseudo_inverse(), fresh.pseudo_inverse());
    // Half a rotor: its column is halved, and a hover wrench is still met exactly.
    health[0] = 0.5;
    alloc.set_health(&health).unwrap();
    let full = params.effectiveness(&[false; NUM_ROTORS]);
    assert!((alloc.effectiveness().column(0) - full.column(0) * 0.5).norm() < 1e-12);
    let w = Wrench {
        thrust: -params.mass * params.gravity,
        moment: Vector3::zeros(),
    };
    assert!(alloc.allocate(&w).unwrap().unallocated.to_vector().norm() < 1e-6);
    // Losing every rotor but two is refused and leaves the allocator as it was.
    let before = alloc;
    assert_eq!(
        alloc.set_health(&[1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        Err(Error::AllocationRankDeficient)
    );
    assert_eq!(alloc, before);
    assert!(matches!(
        alloc.set_health(&[1.5; NUM_ROTORS]),
        Err(Error::Invalid {
            field: "health",
            ..
        })
    ));
}

#[test]
fn flight_plans_are_validated() {
    let ok = [StepCommand {
        time: 0.0,
        euler: Vector3::zeros(),
    }];
    let unsorted = [
        StepCommand {
            time: 1.0,
            euler: Vector3::zeros(),
        },
        StepCommand {
            time: 0.5,
            euler: Vector3::zeros(),
        },
    ];
    assert_eq!(
        FlightPlan::commands(&unsorted).validated().err(),
        Some(Error::invalid("commands", Problem::NotSorted))
    );
    let fault = |time, rotor| TimedEvent {
        time,
        event: Event::RotorFault {
            rotor,
            health: 0.0,
            detection_delay: 0.2,
        },
    };
    let cases = [
        (
            [fault(1.0, 9), fault(2.0, 0)],
            Error::invalid("rotor", Problem::OutOfRange),
        ),
        (
            [fault(2.0, 0), fault(1.0, 0)],
            Error::invalid("events", Problem::NotSorted),
        ),
        (
            [fault(f64::NAN, 0), fault(1.0, 0)],
            Error::invalid("time", Problem::NotFinite),
        ),
    ];
    for (events, err) in cases {
        let plan = FlightPlan {
            commands: &ok,
            events: &events,
        };
        assert_eq!(plan.validated().err(), Some(err));
    }
}

/// Every condition config validates itself in one place and names the bare field (the
/// binding adds the path: `turbulence.altitude`, `gusts[2].length[0]`, `events[0].health`).
#[test]
fn condition_configs_name_the_bare_field() {
    use uam_core::vehicle::SensorConfig;
    let bad = |r: Result<(), Error>| r.err().unwrap();
    let dryden = |f: fn(&mut DrydenConfig<f64>)| {
        let mut cfg = moderate(0);
        f(&mut cfg);
        bad(cfg.validated().map(drop))
    };
    assert_eq!(moderate(0).validated(), Ok(moderate(0)));
    assert_eq!(
        dryden(|c| c.altitude = 1.0),
        Error::invalid("altitude", Problem::OutOfRange)
    );
    assert_eq!(
        dryden(|c| c.wind_speed_20ft = -1.0),
        Error::invalid("wind_speed_20ft", Problem::Negative)
    );
    assert_eq!(
        dryden(|c| c.airspeed = f64::NAN),
        Error::invalid("airspeed", Problem::NotFinite)
    );
    assert_eq!(
        dryden(|c| c.min_airspeed = 0.0),
        Error::invalid("min_airspeed", Problem::NotPositive)
    );
    assert_eq!(
        dryden(|c| c.direction = f64::INFINITY),
        Error::invalid("direction", Problem::NotFinite)
    );
    assert_eq!(
        Dryden::new(moderate(0), 0.0).err(),
        Some(Error::invalid("step", Problem::NotPositive))
    );
    let gust = |amplitude, speed| {
        bad(Gust::new(
            GustShape::RampHold,
            0.0,
            amplitude,
            Vector3::new(1.0, 1.0, 1.0),
            speed,
        )
        .map(drop))
    };
    assert_eq!(
        gust(Vector3::new(0.0, 0.0, f64::NAN), 1.0),
        Error::invalid("amplitude[2]", Problem::NotFinite)
    );
    assert_eq!(
        gust(Vector3::zeros(), -1.0),
        Error::invalid("speed", Problem::NotPositive)
    );
    let aero = RotorAero::<f64>::air_taxi();
    assert_eq!(
        bad(RotorAero {
            drag_area: Vector3::new(1.0, -1.0, 1.0),
            ..aero
        }
        .validated()
        .map(drop)),
        Error::invalid("drag_area[1]", Problem::Negative)
    );
    assert_eq!(
        bad(RotorAero {
            reference_thrust: 0.0,
            ..aero
        }
        .validated()
        .map(drop)),
        Error::invalid("reference_thrust", Problem::NotPositive)
    );
    let sensors = SensorConfig::<f64>::perfect();
    assert_eq!(
        bad(SensorConfig {
            gyro_bias: Vector3::new(f64::NAN, 0.0, 0.0),
            ..sensors
        }
        .validated()
        .map(drop)),
        Error::invalid("gyro_bias[0]", Problem::NotFinite)
    );
    assert_eq!(
        bad(SensorConfig {
            gyro_noise_density: -1.0,
            ..sensors
        }
        .validated()
        .map(drop)),
        Error::invalid("gyro_noise_density", Problem::Negative)
    );
    assert_eq!(
        bad(SensorConfig {
            delay_steps: 65,
            ..sensors
        }
        .validated()
        .map(drop)),
        Error::invalid("delay_steps", Problem::OutOfRange)
    );
    assert_eq!(
        MeanWind::new(Vector3::new(0.0, f64::NAN, 0.0)).err(),
        Some(Error::invalid("east", Problem::NotFinite))
    );
    let event = |event| bad(TimedEvent { time: 1.0, event }.validated().map(drop));
    assert_eq!(
        event(Event::RotorFault {
            rotor: 0,
            health: 1.5,
            detection_delay: 0.0
        }),
        Error::invalid("health", Problem::OutOfRange)
    );
    assert_eq!(
        event(Event::RotorFault {
            rotor: 0,
            health: 0.5,
            detection_delay: -1.0
        }),
        Error::invalid("detection_delay", Problem::Negative)
    );
    assert_eq!(
        event(Event::Payload(PayloadChange {
            mass: f64::NAN,
            position: Vector3::zeros()
        })),
        Error::invalid("mass", Problem::NotFinite)
    );
    assert_eq!(
        event(Event::Payload(PayloadChange {
            mass: 1.0,
            position: Vector3::new(0.0, 0.0, f64::INFINITY)
        })),
        Error::invalid("position[2]", Problem::NotFinite)
    );
    assert_eq!(
        event(Event::Disturbance(DisturbanceChange::AngularAcceleration(
            Vector3::new(f64::NAN, 0.0, 0.0)
        ))),
        Error::invalid("rate[0]", Problem::NotFinite)
    );
}
