//! The box L-BFGS on closed-form objectives, and hyperparameter fitting with it.
#![allow(clippy::needless_range_loop)]

use uam_core::{Error, Problem};

#[path = "../../uam-core/tests/reference/mod.rs"]
mod reference;
use reference::*;
use uam_core::gp::KernelKind;
use uam_train::{
    BoxLbfgsOptions, FitOptions, Minimum, TrainError, TrainOptions, TrainingHyperparameters,
    TrainingSet, ValueAndGradient, fit_hyperparameters, log_marginal_likelihood,
    log_marginal_likelihood_and_gradient, minimize_box,
};

type Objective = Result<(f64, Vec<f64>), Error>;

/// f = ½ xᵀA x − bᵀx with A = BᵀB + I (B pseudo-random, so A is SPD and coupled).
fn quadratic(p: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Rng(seed);
    let b: Vec<Vec<f64>> = (0..p)
        .map(|_| (0..p).map(|_| rng.next()).collect())
        .collect();
    (0..p)
        .map(|i| {
            (0..p)
                .map(|j| {
                    let s: f64 = (0..p).map(|k| b[k][i] * b[k][j]).sum();
                    s + if i == j { 1.0 } else { 0.0 }
                })
                .collect()
        })
        .collect()
}

fn matvec(a: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    a.iter()
        .map(|r| r.iter().zip(x).map(|(u, v)| u * v).sum())
        .collect()
}

/// Minimise f(x) = ½ xᵀA x − bᵀx with b = A x* − λ from 0, written as
/// ½ (x − x*)ᵀA (x − x*) + λᵀ(x − x*), the same function up to a constant: near x*
/// both terms are small, so f resolves x to rounding rather than to √ε (the expanded
/// form cancels to |f|·ε there and no line search can tell nearby points apart).
fn minimise_quadratic(
    a: &[Vec<f64>],
    x_star: &[f64],
    lambda: &[f64],
    lower: &[f64],
    upper: &[f64],
) -> Minimum {
    let x0 = vec![0.0; x_star.len()];
    let objective = |x: &[f64]| -> Objective {
        let e: Vec<f64> = x.iter().zip(x_star).map(|(u, v)| u - v).collect();
        let ae = matvec(a, &e);
        let f = 0.5 * ae.iter().zip(&e).map(|(u, v)| u * v).sum::<f64>()
            + lambda.iter().zip(&e).map(|(u, v)| u * v).sum::<f64>();
        Ok((f, ae.iter().zip(lambda).map(|(u, l)| u + l).collect()))
    };
    let opts = BoxLbfgsOptions {
        relative_decrease_tolerance: 0.0,
        gradient_tolerance: 1e-10,
        ..BoxLbfgsOptions::default()
    };
    minimize_box(ValueAndGradient::new(objective), &x0, lower, upper, &opts).expect("minimum")
}

#[test]
fn quadratic_with_the_optimum_inside() {
    let p = 6;
    let a = quadratic(p, 1);
    let x_star: Vec<f64> = (0..p).map(|i| 0.3 * i as f64 - 0.7).collect();
    let m = minimise_quadratic(&a, &x_star, &[0.0; 6], &[-5.0; 6], &[5.0; 6]);
    println!("{:?} in {} iterations", m.termination, m.iterations);
    assert!(m.termination.converged(), "{:?}", m.termination);
    for i in 0..p {
        assert!((m.x[i] - x_star[i]).abs() < 1e-8, "{:?} vs {x_star:?}", m.x);
    }
}

/// The optimum x* has components at both bounds: b = A x* − λ with λ > 0 where x* is
/// at its lower bound, λ < 0 at its upper bound and 0 elsewhere (the KKT conditions).
#[test]
fn quadratic_with_the_optimum_at_bounds() {
    let p = 6;
    let a = quadratic(p, 2);
    let lower = [-1.0, -1.0, -2.0, 0.0, -1.0, -3.0];
    let upper = [1.0, 2.0, 2.0, 1.0, 0.5, 3.0];
    let x_star = [-1.0, 0.4, 2.0, 0.0, 0.2, 0.5];
    let lambda = [0.8, 0.0, -1.5, 0.3, 0.0, 0.0];
    let m = minimise_quadratic(&a, &x_star, &lambda, &lower, &upper);
    println!("{:?} in {} iterations", m.termination, m.iterations);
    assert!(m.termination.converged(), "{:?}", m.termination);
    for i in 0..p {
        assert!((m.x[i] - x_star[i]).abs() < 1e-8, "{:?} vs {x_star:?}", m.x);
    }
    // Exactly on the active bounds.
    assert_eq!((m.x[0], m.x[2], m.x[3]), (-1.0, 2.0, 0.0));
}

fn rosenbrock(x: &[f64]) -> Objective {
    let mut f = 0.0;
    let mut g = vec![0.0; x.len()];
    for i in 0..x.len() - 1 {
        let (a, b) = (x[i], x[i + 1]);
        f += 100.0 * (b - a * a).powi(2) + (1.0 - a).powi(2);
        g[i] += -400.0 * a * (b - a * a) - 2.0 * (1.0 - a);
        g[i + 1] += 200.0 * (b - a * a);
    }
    Ok((f, g))
}

#[test]
fn rosenbrock_in_a_box() {
    let opts = BoxLbfgsOptions {
        relative_decrease_tolerance: 0.0,
        gradient_tolerance: 1e-9,
        ..BoxLbfgsOptions::default()
    };
    // Optimum (1, …, 1) inside, from the classical start.
    let p = 10;
    let mut x0 = vec![1.0; p];
    for i in (0..p).step_by(2) {
        x0[i] = -1.2;
    }
    let m = minimize_box(
        ValueAndGradient::new(rosenbrock),
        &x0,
        &[-2.0; 10],
        &[2.0; 10],
        &opts,
    )
    .expect("min");
    println!(
        "inside: {:?}, {} iterations, {} evaluations, f {:e}",
        m.termination, m.iterations, m.evaluations, m.value
    );
    assert!(m.termination.converged(), "{:?}", m.termination);
    assert!(m.x.iter().all(|v| (v - 1.0).abs() < 1e-6), "{:?}", m.x);
    // x₁ ≤ 0.5: the optimum is (0.5, 0.25) with ∂f/∂x₁ = −1 pushing outward.
    let m = minimize_box(
        ValueAndGradient::new(rosenbrock),
        &[-1.2, 1.0],
        &[-2.0, -2.0],
        &[0.5, 2.0],
        &opts,
    )
    .expect("min");
    println!(
        "at a bound: {:?}, {} iterations, x {:?}",
        m.termination, m.iterations, m.x
    );
    assert!(m.termination.converged(), "{:?}", m.termination);
    assert_eq!(m.x[0], 0.5);
    assert!((m.x[1] - 0.25).abs() < 1e-9, "{:?}", m.x);
    assert!((m.gradient[0] + 1.0).abs() < 1e-6);
}

#[test]
fn optimiser_errors_and_failing_regions() {
    let opts = BoxLbfgsOptions::default();
    let wrong = |field| Err::<Minimum, Error>(Error::invalid(field, Problem::WrongSize));
    assert_eq!(
        minimize_box(
            ValueAndGradient::new(rosenbrock),
            &[0.0, 0.0],
            &[0.0],
            &[1.0, 1.0],
            &opts
        ),
        wrong("lower")
    );
    assert_eq!(
        minimize_box(
            ValueAndGradient::new(rosenbrock),
            &[0.0, 0.0],
            &[2.0, 0.0],
            &[1.0, 1.0],
            &opts
        ),
        Err(Error::invalid("bounds", Problem::OutOfRange))
    );
    assert_eq!(
        minimize_box(
            ValueAndGradient::new(rosenbrock),
            &[0.0, 0.0],
            &[0.0; 2],
            &[1.0; 2],
            &BoxLbfgsOptions { memory: 0, ..opts }
        ),
        Err(Error::invalid("memory", Problem::OutOfRange))
    );
    // The objective fails for x > 1: trials there are rejected, the end point stays
    // feasible and close to the edge of the region towards the optimum at 2.
    let partial = |x: &[f64]| -> Objective {
        if x[0] > 1.0 {
            return Err(Error::invalid("x", Problem::OutOfRange));
        }
        Ok(((x[0] - 2.0).powi(2), vec![2.0 * (x[0] - 2.0)]))
    };
    let m = minimize_box(
        ValueAndGradient::new(partial),
        &[0.0],
        &[-5.0],
        &[5.0],
        &opts,
    )
    .expect("min");
    println!("failing region: {:?}, x {:?}", m.termination, m.x);
    assert!(m.x[0] <= 1.0 && m.x[0] > 0.99, "{:?}", m.x);
    // An error at the start is returned.
    assert_eq!(
        minimize_box(
            ValueAndGradient::new(partial),
            &[3.0],
            &[-5.0],
            &[5.0],
            &opts
        )
        .map(|m| m.x),
        Err(Error::invalid("x", Problem::OutOfRange))
    );
}

/// Maximum-likelihood fit of an ARD GP: the best start is a bounded local maximum
/// (small projected gradient, no better point a small step away along any
/// coordinate), not worse than any start's starting point, and identical with two
/// threads.
#[test]
fn gp_fit_reaches_a_bounded_maximum() {
    const N: usize = 40;
    const D: usize = 3;
    let (x, y) = data::<N, D>(5);
    let set = TrainingSet::new(&flat(&x), &y, D).expect("set");
    let opts = TrainOptions::default();
    let lower: Vec<f64> = [1e-3, 1e-2, 1e-2, 1e-2, 1e-8]
        .iter()
        .map(|v| f64::ln(*v))
        .collect();
    let upper: Vec<f64> = [1e3, 1e3, 1e3, 1e3, 1.0]
        .iter()
        .map(|v| f64::ln(*v))
        .collect();
    let starts = vec![
        vec![0.0, 0.0, 0.0, 0.0, (1e-2f64).ln()],
        vec![2.0, -3.0, 4.0, 1.0, -10.0],
        vec![-5.0, 5.0, -1.0, 6.0, -1.0],
    ];
    let one = fit_hyperparameters(
        &set,
        KernelKind::Ard,
        &opts,
        &starts,
        &lower,
        &upper,
        &FitOptions::default(),
    )
    .expect("fit");
    let two = fit_hyperparameters(
        &set,
        KernelKind::Ard,
        &opts,
        &starts,
        &lower,
        &upper,
        &FitOptions {
            threads: 2,
            ..FitOptions::default()
        },
    )
    .expect("fit");
    assert_eq!(one, two);
    let lml = |t: &[f64]| {
        log_marginal_likelihood(
            &set,
            &TrainingHyperparameters::from_log(KernelKind::Ard, D, t).expect("theta"),
            &opts,
        )
        .expect("lml")
    };
    for (s, r) in starts.iter().zip(&one.starts) {
        let r = r.as_ref().expect("outcome");
        println!(
            "start {s:?}: lml {:.9}, {:?}, {} iterations, {} evaluations",
            r.log_marginal_likelihood, r.termination, r.iterations, r.evaluations
        );
        assert!(r.log_marginal_likelihood >= lml(s));
        assert!(r.log_marginal_likelihood <= one.log_marginal_likelihood);
        assert_eq!(r.log_marginal_likelihood, lml(&r.theta));
        // The fit's objective reuses the value call's factorisation for the gradient
        // and skips it at rejected trials: the same run as the plain likelihood-and-
        // gradient function gives, with fewer gradients.
        let plain = minimize_box(
            ValueAndGradient::new(|t: &[f64]| {
                let h = TrainingHyperparameters::from_log(KernelKind::Ard, D, t)?;
                let (v, g) = log_marginal_likelihood_and_gradient(&set, &h, &opts)?;
                Ok::<_, TrainError>((-v, g.iter().map(|x| -x).collect()))
            }),
            s,
            &lower,
            &upper,
            &FitOptions::default().optimiser,
        )
        .expect("plain run");
        assert_eq!((&plain.x, plain.evaluations), (&r.theta, r.evaluations));
        assert_eq!(-plain.value, r.log_marginal_likelihood);
        // A gradient at the start and at every accepted step, none at rejected trials.
        assert!(r.gradient_evaluations > r.iterations);
        assert!(r.gradient_evaluations <= r.evaluations);
    }
    let count = |f: fn(&uam_train::StartOutcome) -> usize| -> usize {
        one.starts
            .iter()
            .map(|r| f(r.as_ref().expect("outcome")))
            .sum()
    };
    assert!(count(|r| r.gradient_evaluations) < count(|r| r.evaluations));
    let best = &one.theta;
    let (_, grad) = log_marginal_likelihood_and_gradient(
        &set,
        &TrainingHyperparameters::from_log(KernelKind::Ard, D, best).expect("theta"),
        &opts,
    )
    .expect("gradient");
    for p in 0..best.len() {
        let at_bound = best[p] <= lower[p] || best[p] >= upper[p];
        if !at_bound {
            assert!(grad[p].abs() < 1e-4, "θ[{p}] gradient {}", grad[p]);
        }
        for step in [-1e-4, 1e-4] {
            let mut t = best.clone();
            t[p] = (t[p] + step).clamp(lower[p], upper[p]);
            assert!(
                lml(&t) <= one.log_marginal_likelihood + 1e-9,
                "θ[{p}] {step}"
            );
        }
    }
    // A start where K_y cannot be factored is reported, and the others still run.
    let mut bad = starts.clone();
    bad.insert(0, vec![700.0, 0.0, 0.0, 0.0, 700.0]);
    let wide = vec![800.0; 5];
    let fit = fit_hyperparameters(
        &set,
        KernelKind::Ard,
        &opts,
        &bad,
        &lower,
        &wide,
        &FitOptions::default(),
    );
    match fit {
        Ok(f) => assert!(f.best > 0),
        Err(e) => panic!("{e}"),
    }
    assert!(matches!(
        fit_hyperparameters(
            &set,
            KernelKind::Ard,
            &opts,
            &[],
            &lower,
            &upper,
            &FitOptions::default()
        ),
        Err(TrainError::Invalid(_))
    ));
}
