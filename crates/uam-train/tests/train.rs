//! The trainer (likelihood, gradient, posterior, prediction) against the independent
//! references of `uam-core/tests/reference`.
#![allow(clippy::needless_range_loop)]

use nalgebra::SVector;
use uam_core::gp::{GaussianProcess, Hyperparameters, Kernel, Normalisation, VarianceKind};
use uam_core::{Error, Problem};

#[path = "../../uam-core/tests/reference/mod.rs"]
mod reference;
use reference::*;
use uam_core::gp::KernelKind;
use uam_train::{
    TrainError, TrainOptions, TrainingHyperparameters, TrainingSet, log_marginal_likelihood,
    log_marginal_likelihood_and_gradient, log_marginal_likelihoods, posterior,
};

fn naive_lml<const N: usize, const D: usize>(
    x: &[[f64; D]; N],
    y: &[f64; N],
    h: &TrainingHyperparameters,
    floor: f64,
) -> f64 {
    let (xn, yn, _, _) = naive_standardise(x, y);
    let ell = if h.kind == KernelKind::Isotropic {
        vec![h.length_scales[0]; D]
    } else {
        h.length_scales.clone()
    };
    Naive::new(xn, yn, ell, h.signal_variance, h.noise_variance + floor).lml()
}

#[test]
fn lml_matches_naive_reference() {
    let (x, y) = data::<25, 4>(21);
    let set = TrainingSet::new(&flat(&x), &y, 4).expect("set");
    let opts = TrainOptions::default();
    for h in [
        TrainingHyperparameters::ard(0.9, vec![0.7, 1.2, 2.0, 3.1], 0.03),
        TrainingHyperparameters::isotropic(1.4, 1.3, 0.005),
    ] {
        let lml = log_marginal_likelihood(&set, &h, &opts).expect("lml");
        let reference = naive_lml(&x, &y, &h, opts.noise_floor);
        println!(
            "lml {lml} vs naive {reference}: rel {:.1e}",
            rel(lml, reference)
        );
        assert!(rel(lml, reference) < 1e-10, "{lml} vs {reference}");
    }
}

/// The batch against the naive reference, in order, for any number of threads; a θ of
/// the wrong length or where K_y overflows is reported in its slot.
#[test]
fn batch_likelihoods_match_naive_reference_in_order() {
    let (x, y) = data::<25, 4>(22);
    let set = TrainingSet::new(&flat(&x), &y, 4).expect("set");
    let opts = TrainOptions::default();
    let mut thetas: Vec<Vec<f64>> = (0..9)
        .map(|i| {
            let t = f64::from(i);
            vec![
                0.3 * t - 1.0,
                0.1 * t,
                -0.2 * t,
                0.5,
                1.0 - 0.1 * t,
                -3.0 - 0.4 * t,
            ]
        })
        .collect();
    thetas.push(vec![0.0; 3]);
    thetas.push(vec![f64::MAX.ln(), 0.0, 0.0, 0.0, 0.0, f64::MAX.ln()]);
    for threads in [1, 2, 4, 20] {
        let values = log_marginal_likelihoods(&set, KernelKind::Ard, &opts, &thetas, threads);
        assert_eq!(values.len(), thetas.len());
        for (theta, v) in thetas[..9].iter().zip(&values) {
            let h = TrainingHyperparameters::from_log(KernelKind::Ard, 4, theta).expect("theta");
            let reference = naive_lml(&x, &y, &h, opts.noise_floor);
            let v = v.expect("value");
            assert!(rel(v, reference) < 1e-10, "{v} vs {reference}");
        }
        assert_eq!(
            values[9],
            Err(TrainError::Invalid(Error::Invalid {
                field: "theta",
                problem: Problem::WrongSize
            }))
        );
        assert!(matches!(
            values[10],
            Err(TrainError::KernelNotPositiveDefinite { .. })
        ));
    }
}

/// Central finite differences in θ; relative error 1e-6 (relative to max(|g|, 1),
/// the likelihood being of order n).
#[test]
fn gradient_matches_finite_differences() {
    let (x, y) = data::<25, 4>(8);
    let set = TrainingSet::new(&flat(&x), &y, 4).expect("set");
    let opts = TrainOptions { noise_floor: 1e-6 };
    for h in [
        TrainingHyperparameters::ard(0.9, vec![0.7, 1.2, 2.0, 3.1], 0.03),
        TrainingHyperparameters::isotropic(1.4, 1.3, 0.005),
    ] {
        let (lml, grad) = log_marginal_likelihood_and_gradient(&set, &h, &opts).expect("grad");
        assert_eq!(lml, log_marginal_likelihood(&set, &h, &opts).expect("lml"));
        let theta = h.to_log();
        assert_eq!(grad.len(), theta.len());
        let step = 1e-5;
        for p in 0..theta.len() {
            let eval = |delta: f64| {
                let mut t = theta.clone();
                t[p] += delta;
                let hp = TrainingHyperparameters::from_log(h.kind, 4, &t).expect("theta");
                log_marginal_likelihood(&set, &hp, &opts).expect("lml")
            };
            let fd = (eval(step) - eval(-step)) / (2.0 * step);
            let err = (grad[p] - fd).abs() / grad[p].abs().max(1.0);
            println!(
                "{:?} θ[{p}]: analytic {:.9} fd {:.9} err {err:.1e}",
                h.kind, grad[p], fd
            );
            assert!(err < 1e-6, "θ[{p}]: analytic {} vs fd {fd}", grad[p]);
        }
    }
}

/// A model trained here and loaded into the core predicts as the core's own fit.
#[test]
fn trained_model_matches_core_fit() {
    const N: usize = 50;
    const D: usize = 7;
    let (x, y) = data::<N, D>(42);
    let set = TrainingSet::new(&flat(&x), &y, D).expect("set");
    let ell = vec![1.2, 1.5, 1.9, 2.2, 2.6, 3.0, 3.5];
    let h = TrainingHyperparameters::ard(1.1, ell.clone(), 0.01);
    let post = posterior(&set, &h, &TrainOptions::default()).expect("posterior");
    assert_eq!(post.jitter, 0.0);
    let trained = post.to_gaussian_process::<f64, N, D>().expect("from_parts");

    let norm = Normalisation::standardise(&x, &y).expect("normalisation");
    // Same normalisation, bit for bit.
    assert_eq!(trained.normalisation(), &norm);
    let hyper = Hyperparameters {
        kernel: Kernel::Ard {
            length_scales: SVector::from_column_slice(&ell),
        },
        signal_variance: 1.1,
        noise_variance: post.noise_variance,
    };
    let core = GaussianProcess::<f64, N, D>::fit(&x, &y, hyper, norm).expect("fit");
    let mut rng = Rng(3);
    let mut worst = (0.0f64, 0.0f64);
    for i in 0..40 {
        let q = if i < 10 { x[i] } else { query::<D>(&mut rng) };
        let q = SVector::from(q);
        let (m1, v1) = trained.mean_and_variance(&q, VarianceKind::Predictive);
        let (m2, v2) = core.mean_and_variance(&q, VarianceKind::Predictive);
        assert!(rel(m1, m2) < 1e-12, "mean {m1} vs {m2}");
        assert!(rel(v1, v2) < 1e-12, "variance {v1} vs {v2}");
        worst = (worst.0.max(rel(m1, m2)), worst.1.max(rel(v1, v2)));
    }
    println!(
        "trained vs core fit: worst relative mean {:.1e}, variance {:.1e}",
        worst.0, worst.1
    );
    // The log marginal likelihood reported with the posterior is the same number.
    assert_eq!(
        post.log_marginal_likelihood,
        log_marginal_likelihood(&set, &h, &TrainOptions::default()).expect("lml")
    );
    // And an f32 model from the same parts loads and agrees to f32 precision.
    let t32 = post
        .to_gaussian_process::<f32, N, D>()
        .expect("f32 from_parts");
    let q = SVector::from(x[3]);
    let q32 = q.map(|v| v as f32);
    assert!((t32.mean(&q32) as f64 - trained.mean(&q)).abs() < 1e-3 * set.output_scale());
}

#[test]
fn trainer_reports_singular_kernel_and_bad_sizes() {
    let (x0, y0) = data::<6, 2>(9);
    let x: Vec<f64> = (0..12).flat_map(|i| x0[i / 2]).collect();
    let y: Vec<f64> = (0..12).map(|i| y0[i / 2]).collect();
    let set = TrainingSet::new(&x, &y, 2).expect("set");
    // Duplicates, no noise, no floor: jitter takes over.
    let h = TrainingHyperparameters::isotropic(1.0, 0.8, 0.0);
    let post = posterior(&set, &h, &TrainOptions { noise_floor: 0.0 }).expect("jitter");
    assert!(post.jitter > 0.0);
    assert!(post.alpha.iter().all(|a| a.is_finite()));
    // A diagonal that overflows exhausts the schedule: actionable message.
    let huge = TrainingHyperparameters::isotropic(f64::MAX, 0.8, f64::MAX);
    match posterior(&set, &huge, &TrainOptions::default()) {
        Err(e @ TrainError::KernelNotPositiveDefinite { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("increase noise_floor or remove duplicate inputs"),
                "{msg}"
            );
        }
        other => panic!("expected a not-positive-definite error, got {other:?}"),
    }
    fn wrong<T>(field: &'static str) -> Result<T, Error> {
        Err(Error::Invalid {
            field,
            problem: Problem::WrongSize,
        })
    }
    assert_eq!(TrainingSet::new(&x[..5], &y, 2), wrong("inputs"));
    assert_eq!(TrainingSet::new(&x, &[], 2), wrong("targets"));
    assert_eq!(
        TrainingHyperparameters::from_log(KernelKind::Ard, 2, &[0.0; 3]),
        wrong("theta")
    );
    assert_eq!(
        log_marginal_likelihood(
            &set,
            &TrainingHyperparameters::ard(1.0, vec![1.0], 0.1),
            &TrainOptions::default()
        ),
        Err(TrainError::Invalid(Error::Invalid {
            field: "length_scales",
            problem: Problem::WrongSize
        }))
    );
    assert_eq!(
        post.to_gaussian_process::<f64, 11, 2>().err(),
        Some(Error::Invalid {
            field: "inputs",
            problem: Problem::WrongSize
        })
    );
}

/// The any-size `Predictor` (one point and batch, both variance kinds) against the core
/// model built from the same posterior, and against the naive reference.
#[test]
fn predictor_matches_core_model() {
    use uam_train::Predictor;
    const N: usize = 50;
    const D: usize = 7;
    let (x, y) = data::<N, D>(11);
    let set = TrainingSet::new(&flat(&x), &y, D).expect("set");
    let h = TrainingHyperparameters::ard(1.3, vec![1.1, 1.4, 1.8, 2.1, 2.7, 3.2, 3.9], 0.02);
    let post = posterior(&set, &h, &TrainOptions::default()).expect("posterior");
    let core = post.to_gaussian_process::<f64, N, D>().expect("core");
    let pred = Predictor::new(&post).expect("predictor");
    let mut rng = Rng(17);
    let m = 300; // more than two blocks
    let queries: Vec<[f64; D]> = (0..m)
        .map(|i| if i < 20 { x[i] } else { query::<D>(&mut rng) })
        .collect();
    let flat_q: Vec<f64> = queries.iter().flat_map(|q| q.iter().copied()).collect();
    for kind in [VarianceKind::Latent, VarianceKind::Predictive] {
        let mut mean = vec![0.0; m];
        let mut var = vec![0.0; m];
        pred.predict(&flat_q, &mut mean, Some((&mut var, kind)))
            .expect("predict");
        let mut mean_only = vec![0.0; m];
        pred.predict(&flat_q, &mut mean_only, None)
            .expect("predict");
        assert_eq!(mean, mean_only);
        for (i, q) in queries.iter().enumerate() {
            let (mc, vc) = core.mean_and_variance(&SVector::from(*q), kind);
            let (m1, v1) = pred.mean_and_variance_one(q, kind);
            assert!(rel(mean[i], mc) < 1e-12, "batch mean {} vs {mc}", mean[i]);
            assert!(rel(m1, mc) < 1e-12 && rel(pred.mean_one(q), mc) < 1e-12);
            // Variances: relative to the prior variance (they may be tiny at the data).
            let prior = set.output_scale().powi(2) * 1.3;
            assert!(
                (var[i] - vc).abs() < 1e-12 * prior,
                "batch var {} vs {vc}",
                var[i]
            );
            assert!((v1 - vc).abs() < 1e-12 * prior);
        }
    }
    let mut short = vec![0.0; 3];
    assert!(pred.predict(&flat_q[..20], &mut short, None).is_err());
}
