//! Hyperparameter fitting: the negative log marginal likelihood minimised in a box from
//! several starts.

use crate::error::TrainError;
use crate::hyperparameters::TrainingHyperparameters;
use crate::lbfgs::{BoxLbfgsOptions, Objective, Termination, minimize_box};
use crate::likelihood::{
    Factored, factor, gradient_of, lml_of, log_marginal_likelihood_and_gradient,
};
use crate::parallel::parallel_map;
use crate::training_set::{TrainOptions, TrainingSet};
use uam_core::error::{Error, Problem};
use uam_core::gp::KernelKind;

// ---------------------------------------------------------------- hyperparameter fitting

/// −log marginal likelihood of θ for [`minimize_box`]; the gradient reuses the
/// factorisation of the value call at the same θ.
struct NegativeLogLikelihood<'a> {
    pub(crate) set: &'a TrainingSet,
    pub(crate) kind: KernelKind,
    pub(crate) options: &'a TrainOptions,
    /// θ, its hyperparameters and factored K_y from the latest value call.
    pub(crate) last: Option<(Vec<f64>, TrainingHyperparameters, Factored)>,
}

impl Objective for NegativeLogLikelihood<'_> {
    type Error = TrainError;
    fn value(&mut self, theta: &[f64]) -> Result<f64, TrainError> {
        self.last = None;
        let h = TrainingHyperparameters::from_log(self.kind, self.set.d, theta)?;
        let f = factor(self.set, &h, self.options)?;
        let lml = lml_of(self.set, &f);
        self.last = Some((theta.to_vec(), h, f));
        Ok(-lml)
    }
    fn gradient(&mut self, theta: &[f64]) -> Result<Vec<f64>, TrainError> {
        let grad = match &self.last {
            Some((at, h, f)) if at.as_slice() == theta => gradient_of(self.set, h, f),
            _ => {
                let h = TrainingHyperparameters::from_log(self.kind, self.set.d, theta)?;
                log_marginal_likelihood_and_gradient(self.set, &h, self.options)?.1
            }
        };
        Ok(grad.into_iter().map(|v| -v).collect())
    }
}

/// Options of [`fit_hyperparameters`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// The optimiser's options (on −log marginal likelihood).
    pub optimiser: BoxLbfgsOptions,
    /// Threads over which the starts are shared (1: the calling thread only).
    pub threads: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            optimiser: BoxLbfgsOptions::default(),
            threads: 1,
        }
    }
}

/// One start of [`fit_hyperparameters`]: where it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct StartOutcome {
    /// End point θ.
    pub theta: Vec<f64>,
    /// Log marginal likelihood at `theta`.
    pub log_marginal_likelihood: f64,
    /// Accepted optimiser steps.
    pub iterations: usize,
    /// Likelihood evaluations.
    pub evaluations: usize,
    /// Gradient evaluations (at the start and at accepted points).
    pub gradient_evaluations: usize,
    /// Why the optimiser stopped.
    pub termination: Termination,
}

/// The result of [`fit_hyperparameters`].
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// θ of the most likely end point.
    pub theta: Vec<f64>,
    /// Its log marginal likelihood.
    pub log_marginal_likelihood: f64,
    /// Index of that start.
    pub best: usize,
    /// Per start, in the order given: the outcome, or the error at the starting point
    /// (typically [`TrainError::KernelNotPositiveDefinite`]).
    pub starts: Vec<Result<StartOutcome, TrainError>>,
}

/// Maximise the log marginal likelihood over θ ([`TrainingHyperparameters::to_log`]) within
/// `lower ≤ θ ≤ upper`, by [`minimize_box`] on −LML with the analytic gradient, once from
/// each of `starts` (each projected onto the bounds); the most likely end point wins
/// (the first one on a tie, whatever the number of threads). The starts are independent,
/// so with [`FitOptions::threads`] > 1 they are shared among scoped threads (the results
/// are the same).
///
/// Errors: no starts (`"starts"` [`Problem::WrongSize`]), a start or bound of the wrong
/// length or not finite, invalid options, or — when no start can be evaluated — the
/// error of the first start.
pub fn fit_hyperparameters(
    set: &TrainingSet,
    kind: KernelKind,
    options: &TrainOptions,
    starts: &[Vec<f64>],
    lower: &[f64],
    upper: &[f64],
    fit: &FitOptions,
) -> Result<Fit, TrainError> {
    let options = options.validated()?;
    let optimiser = fit.optimiser.validated()?;
    let p = TrainingHyperparameters::num_log_parameters(kind, set.d);
    if starts.is_empty() {
        return Err(Error::invalid("starts", Problem::WrongSize).into());
    }
    if starts.iter().any(|s| s.len() != p) {
        return Err(Error::invalid("theta", Problem::WrongSize).into());
    }
    if lower.len() != p {
        return Err(Error::invalid("lower", Problem::WrongSize).into());
    }
    if upper.len() != p {
        return Err(Error::invalid("upper", Problem::WrongSize).into());
    }
    let run = |start: &Vec<f64>| -> Result<StartOutcome, TrainError> {
        let objective = NegativeLogLikelihood {
            set,
            kind,
            options: &options,
            last: None,
        };
        let m = minimize_box(objective, start, lower, upper, &optimiser)?;
        Ok(StartOutcome {
            theta: m.x,
            log_marginal_likelihood: -m.value,
            iterations: m.iterations,
            evaluations: m.evaluations,
            gradient_evaluations: m.gradient_evaluations,
            termination: m.termination,
        })
    };
    let outcomes = parallel_map(starts, fit.threads, run);
    let mut best: Option<(usize, &StartOutcome)> = None;
    for (i, r) in outcomes.iter().enumerate() {
        if let Ok(o) = r {
            if best.is_none_or(|(_, b)| o.log_marginal_likelihood > b.log_marginal_likelihood) {
                best = Some((i, o));
            }
        }
    }
    let Some((index, outcome)) = best else {
        return Err(match outcomes.into_iter().next() {
            Some(Err(e)) => e,
            _ => Error::invalid("starts", Problem::WrongSize).into(),
        });
    };
    Ok(Fit {
        theta: outcome.theta.clone(),
        log_marginal_likelihood: outcome.log_marginal_likelihood,
        best: index,
        starts: outcomes,
    })
}
