//! Hyperparameter training at the paper's size (N = 50 points, D = 7 inputs, ARD, f64):
//! one log marginal likelihood, one likelihood with its gradient, and one optimiser run
//! from unit hyperparameters. These are the units of `uamgpr.GaussianProcess.fit`, whose
//! speed against scikit-learn `benches/bench_gp.py` reports.
//!
//! Run with `cargo bench -p uam-train --bench train`.

use divan::{Bencher, black_box};
use uam_core::gp::KernelKind;
use uam_train::{
    BoxLbfgsOptions, FitOptions, TrainOptions, TrainingHyperparameters, TrainingSet,
    fit_hyperparameters, log_marginal_likelihood, log_marginal_likelihood_and_gradient,
};

mod common;
use common::uniform;

const N: usize = 50;
const D: usize = 7;

fn main() {
    divan::main();
}

/// A smooth function of 7 inputs in [-1, 1) plus a little noise.
fn training_set() -> TrainingSet {
    let mut state = 7;
    let inputs: Vec<f64> = (0..N * D).map(|_| uniform(&mut state)).collect();
    let targets: Vec<f64> = inputs
        .chunks_exact(D)
        .map(|x| (2.0 * x[0]).sin() + x[1] * x[3] + 0.01 * uniform(&mut state))
        .collect();
    match TrainingSet::new(&inputs, &targets, D) {
        Ok(set) => set,
        Err(e) => panic!("training set: {e}"),
    }
}

fn hyper() -> TrainingHyperparameters {
    TrainingHyperparameters::ard(1.0, (0..D).map(|k| 0.8 + 0.2 * k as f64).collect(), 1e-2)
}

#[divan::bench]
fn lml(bencher: Bencher) {
    let (set, h, opt) = (training_set(), hyper(), TrainOptions::default());
    bencher.bench_local(|| log_marginal_likelihood(black_box(&set), black_box(&h), &opt));
}

#[divan::bench]
fn lml_and_gradient(bencher: Bencher) {
    let (set, h, opt) = (training_set(), hyper(), TrainOptions::default());
    bencher
        .bench_local(|| log_marginal_likelihood_and_gradient(black_box(&set), black_box(&h), &opt));
}

#[divan::bench]
fn optimiser_run(bencher: Bencher) {
    let set = training_set();
    let p = TrainingHyperparameters::num_log_parameters(KernelKind::Ard, D);
    let start = vec![vec![0.0; p]];
    let lower: Vec<f64> = (0..p)
        .map(|i| {
            if i == p - 1 {
                1e-8f64.ln()
            } else {
                1e-2f64.ln()
            }
        })
        .collect();
    let upper: Vec<f64> = (0..p)
        .map(|i| if i == p - 1 { 0.0 } else { 1e3f64.ln() })
        .collect();
    let fit = FitOptions {
        optimiser: BoxLbfgsOptions::default(),
        threads: 1,
    };
    bencher.bench_local(|| {
        fit_hyperparameters(
            black_box(&set),
            KernelKind::Ard,
            &TrainOptions::default(),
            &start,
            &lower,
            &upper,
            &fit,
        )
    });
}
