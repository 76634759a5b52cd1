//! A generic projected L-BFGS minimiser in a box. It knows nothing about Gaussian
//! processes: an [`Objective`] gives a value and a gradient.

use std::fmt;
use uam_core::error::{Error, Problem};

// ---------------------------------------------------------------- bounded optimisation

/// Options of [`minimize_box`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxLbfgsOptions {
    /// Number of (s, y) pairs kept for the inverse-Hessian approximation (≥ 1).
    pub memory: usize,
    /// Stop when the infinity norm of the projected gradient is at most this (as scipy's
    /// L-BFGS-B `pgtol`/`gtol`).
    pub gradient_tolerance: f64,
    /// Stop when (f_k − f_{k+1}) ≤ this · max(|f_k|, |f_{k+1}|, 1) (as scipy's `ftol`).
    pub relative_decrease_tolerance: f64,
    /// Largest number of iterations (accepted steps).
    pub max_iterations: usize,
    /// Largest number of objective evaluations.
    pub max_evaluations: usize,
}

impl Default for BoxLbfgsOptions {
    /// m = 10, gradient 1e-6, relative decrease 1e-10, 1000 iterations, 15 000
    /// evaluations.
    fn default() -> Self {
        BoxLbfgsOptions {
            memory: 10,
            gradient_tolerance: 1e-6,
            relative_decrease_tolerance: 1e-10,
            max_iterations: 1000,
            max_evaluations: 15_000,
        }
    }
}

impl BoxLbfgsOptions {
    pub(crate) fn validated(&self) -> Result<Self, Error> {
        if self.memory == 0 {
            return Err(Error::invalid("memory", Problem::OutOfRange));
        }
        if uam_core::error::finite("gradient_tolerance", self.gradient_tolerance)? < 0.0 {
            return Err(Error::invalid("gradient_tolerance", Problem::Negative));
        }
        let ftol = uam_core::error::finite(
            "relative_decrease_tolerance",
            self.relative_decrease_tolerance,
        )?;
        if ftol < 0.0 {
            return Err(Error::invalid(
                "relative_decrease_tolerance",
                Problem::Negative,
            ));
        }
        if self.max_evaluations == 0 {
            return Err(Error::invalid("max_evaluations", Problem::OutOfRange));
        }
        Ok(*self)
    }
}

/// Why [`minimize_box`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The projected gradient is within [`BoxLbfgsOptions::gradient_tolerance`].
    ProjectedGradient,
    /// The relative decrease of the last step is within
    /// [`BoxLbfgsOptions::relative_decrease_tolerance`].
    RelativeDecrease,
    /// [`BoxLbfgsOptions::max_iterations`] reached.
    MaxIterations,
    /// [`BoxLbfgsOptions::max_evaluations`] reached.
    MaxEvaluations,
    /// No step along the steepest-descent path decreased the objective enough (the
    /// point is a minimiser to the precision of the objective, usually).
    LineSearchFailed,
}

impl Termination {
    /// True for the two convergence tests.
    pub fn converged(self) -> bool {
        matches!(
            self,
            Termination::ProjectedGradient | Termination::RelativeDecrease
        )
    }

    /// A short description.
    pub fn describe(self) -> &'static str {
        match self {
            Termination::ProjectedGradient => "converged: projected gradient below tolerance",
            Termination::RelativeDecrease => "converged: relative decrease below tolerance",
            Termination::MaxIterations => "stopped: maximum number of iterations",
            Termination::MaxEvaluations => "stopped: maximum number of evaluations",
            Termination::LineSearchFailed => "stopped: line search found no decrease",
        }
    }
}

/// The end point of [`minimize_box`].
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// The best point found (within the bounds).
    pub x: Vec<f64>,
    /// f(x).
    pub value: f64,
    /// ∇f(x).
    pub gradient: Vec<f64>,
    /// Accepted steps.
    pub iterations: usize,
    /// Objective values computed ([`Objective::value`]).
    pub evaluations: usize,
    /// Gradients computed ([`Objective::gradient`]): at the start and at accepted points
    /// only, never at a rejected trial.
    pub gradient_evaluations: usize,
    /// Why it stopped.
    pub termination: Termination,
}

/// What [`minimize_box`] minimises: f(x), and ∇f at the point last valued. A trial point of
/// the line search that is rejected needs only f, so the two are asked for separately.
pub trait Objective {
    /// The error of an evaluation (invalid inputs of [`minimize_box`] are [`Error`]s).
    type Error: From<Error>;
    /// f(x).
    fn value(&mut self, x: &[f64]) -> Result<f64, Self::Error>;
    /// ∇f(x), asked for only right after a successful [`Objective::value`] at the same x,
    /// so that an implementation may reuse what that call computed.
    fn gradient(&mut self, x: &[f64]) -> Result<Vec<f64>, Self::Error>;
}

/// An [`Objective`] from a function that returns f(x) and ∇f(x) together (the gradient is
/// kept from the value call).
pub struct ValueAndGradient<F> {
    pub(crate) function: F,
    pub(crate) gradient: Vec<f64>,
}

impl<F> fmt::Debug for ValueAndGradient<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ValueAndGradient")
            .field("gradient", &self.gradient)
            .finish_non_exhaustive()
    }
}

impl<F> ValueAndGradient<F> {
    /// Wrap `function(x) -> (f(x), ∇f(x))`.
    pub fn new(function: F) -> Self {
        ValueAndGradient {
            function,
            gradient: Vec::new(),
        }
    }
}

impl<E: From<Error>, F: FnMut(&[f64]) -> Result<(f64, Vec<f64>), E>> Objective
    for ValueAndGradient<F>
{
    type Error = E;
    fn value(&mut self, x: &[f64]) -> Result<f64, E> {
        let (f, g) = (self.function)(x)?;
        self.gradient = g;
        Ok(f)
    }
    fn gradient(&mut self, _x: &[f64]) -> Result<Vec<f64>, E> {
        Ok(core::mem::take(&mut self.gradient))
    }
}

/// ∇f at a point just valued, if it has the right length and is finite.
fn checked_gradient<O: Objective>(objective: &mut O, x: &[f64]) -> Option<Vec<f64>> {
    objective
        .gradient(x)
        .ok()
        .filter(|g| g.len() == x.len() && g.iter().all(|v| v.is_finite()))
}

/// Infinity norm of the projected gradient, as scipy's L-BFGS-B (`projgr`): each
/// component is clipped to the distance to the bound it points towards.
fn projected_gradient_norm(x: &[f64], g: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
    let mut norm = 0.0f64;
    for i in 0..x.len() {
        let gi = if g[i] < 0.0 {
            g[i].max(x[i] - upper[i])
        } else {
            g[i].min(x[i] - lower[i])
        };
        norm = norm.max(gi.abs());
    }
    norm
}

/// Σ a_i b_i over the free variables.
fn free_dot(free: &[bool], a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..free.len() {
        if free[i] {
            s += a[i] * b[i];
        }
    }
    s
}

/// Minimise `objective` within the box `lower ≤ x ≤ upper` from `x0` (projected onto the
/// box) by a projected L-BFGS method.
///
/// The method is the projected quasi-Newton idea of Bertsekas (1982, "Projected Newton
/// methods for optimization problems with simple constraints", SIAM J. Control Optim.
/// 20(2)) with the limited-memory BFGS matrix of Nocedal (1980) — a simpler relative of
/// L-BFGS-B (Byrd, Lu, Nocedal & Zhu 1995, SIAM J. Sci. Comput. 16(5)), which uses a
/// generalised Cauchy point instead of a fixed active set. Each iteration:
///
/// 1. stop if the infinity norm of the projected gradient is within
///    [`BoxLbfgsOptions::gradient_tolerance`];
/// 2. hold fixed the variables at a bound whose gradient pushes outward; on the other
///    (free) variables, d = −H g by the two-loop recursion with the last
///    [`BoxLbfgsOptions::memory`] pairs (s, y) restricted to the free variables (pairs
///    with no positive curvature there are skipped) and H₀ = γI, γ = sᵀy / yᵀy of the
///    newest pair. Without pairs (the first iteration, or after the memory was dropped)
///    d = P(x − g) − x, the projected-gradient step in the unit metric (the direction
///    to L-BFGS-B's first Cauchy point); d = −g on the free variables when the
///    quasi-Newton direction is not a descent direction;
/// 3. backtrack along the projected path x(α) = P(x + α d) from α = 1 (from
///    min(1, 1/‖d‖₂) when the memory was dropped later) until the Armijo condition
///    f(x(α)) ≤ f(x) + 10⁻⁴ ∇f(x)ᵀ(x(α) − x) holds (safeguarded quadratic interpolation,
///    α shrinks by a factor in [0.1, 0.5]) — or, when the first trial is accepted but the
///    slope along the path there is still below 0.9 times the initial slope (the
///    curvature condition of Wolfe), doubles α while f keeps decreasing. The first
///    iteration is not expanded: like L-BFGS-B, whose first Cauchy point with every
///    variable bounded is P(x − g), it tries that point first, however far it is (on
///    multimodal objectives such as a GP likelihood, this long first step decides the
///    basin, and taking it as scipy does makes runs from the same start end at the same
///    optimum more often). A trial where the objective fails or is not
///    finite counts as no decrease. If this fails the memory is dropped and the step is
///    retried along −g; if that fails too the method stops
///    ([`Termination::LineSearchFailed`]);
/// 4. keep the pair (s, y) when sᵀy > ε yᵀy, and stop on a relative decrease within
///    [`BoxLbfgsOptions::relative_decrease_tolerance`] or at the iteration or evaluation
///    limit.
///
/// `objective` gives f(x), and ∇f(x) at the start and at each accepted point only (see
/// [`Objective`]; [`ValueAndGradient`] wraps a function that returns both). An error at
/// `x0` (or a non-finite value or gradient there, `"objective"` [`Problem::NotFinite`])
/// is returned; later errors only reject a trial point. Errors: `"x0"`, `"lower"`, `"upper"` [`Problem::WrongSize`] or
/// [`Problem::NotFinite`], `"bounds"` [`Problem::OutOfRange`] when a lower bound exceeds
/// its upper bound, and invalid options.
pub fn minimize_box<O: Objective>(
    mut objective: O,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    options: &BoxLbfgsOptions,
) -> Result<Minimum, O::Error> {
    const ARMIJO: f64 = 1e-4;
    const MAX_BACKTRACKS: usize = 40;
    const CURVATURE: f64 = 0.9;
    const MAX_EXPANSIONS: usize = 10;
    let options = options.validated()?;
    let n = x0.len();
    if lower.len() != n {
        return Err(Error::invalid("lower", Problem::WrongSize).into());
    }
    if upper.len() != n {
        return Err(Error::invalid("upper", Problem::WrongSize).into());
    }
    for i in 0..n {
        uam_core::error::finite("x0", x0[i])?;
        uam_core::error::finite("lower", lower[i])?;
        uam_core::error::finite("upper", upper[i])?;
        if lower[i] > upper[i] {
            return Err(Error::invalid("bounds", Problem::OutOfRange).into());
        }
    }
    let project = |i: usize, v: f64| v.clamp(lower[i], upper[i]);
    let mut x: Vec<f64> = (0..n).map(|i| project(i, x0[i])).collect();
    let mut f = objective.value(&x)?;
    let mut g = objective.gradient(&x)?;
    let (mut evaluations, mut gradient_evaluations) = (1, 1);
    if !f.is_finite() || g.len() != n || g.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid("objective", Problem::NotFinite).into());
    }
    let mut pairs: std::collections::VecDeque<(Vec<f64>, Vec<f64>)> =
        std::collections::VecDeque::with_capacity(options.memory);
    let mut free = vec![true; n];
    let mut d = vec![0.0; n];
    let mut trial = vec![0.0; n];
    let mut expanded = vec![0.0; n];
    let mut alphas = vec![0.0; options.memory];
    let mut iterations = 0;
    let termination = loop {
        if projected_gradient_norm(&x, &g, lower, upper) <= options.gradient_tolerance {
            break Termination::ProjectedGradient;
        }
        if iterations >= options.max_iterations {
            break Termination::MaxIterations;
        }
        for i in 0..n {
            free[i] = !((x[i] <= lower[i] && g[i] > 0.0) || (x[i] >= upper[i] && g[i] < 0.0));
        }
        // Up to two attempts: the quasi-Newton direction, then steepest descent.
        let mut accepted = None;
        for steepest in [pairs.is_empty(), true] {
            if steepest {
                pairs.clear();
            }
            if pairs.is_empty() {
                // The projected-gradient step with the unit metric: P(x − g) − x.
                for i in 0..n {
                    d[i] = if free[i] {
                        project(i, x[i] - g[i]) - x[i]
                    } else {
                        0.0
                    };
                }
            } else {
                two_loop(&free, &g, &pairs, &mut alphas, &mut d);
            }
            let mut slope = free_dot(&free, &g, &d);
            if slope.is_nan() || slope >= 0.0 {
                for i in 0..n {
                    d[i] = if free[i] { -g[i] } else { 0.0 };
                }
                slope = free_dot(&free, &g, &d);
            }
            if slope.is_nan() || slope >= 0.0 {
                break;
            }
            // The first iteration goes to P(x − g) itself (step 1, as L-BFGS-B's first
            // Cauchy point when every variable is bounded), later restarts without memory
            // start at a unit-length step.
            let first = iterations == 0;
            let mut alpha = if pairs.is_empty() && !first {
                let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
                (1.0 / norm).min(1.0)
            } else {
                1.0
            };
            let mut backtracked = false;
            for _ in 0..MAX_BACKTRACKS {
                if evaluations >= options.max_evaluations {
                    break;
                }
                for i in 0..n {
                    trial[i] = project(i, x[i] + alpha * d[i]);
                }
                let decrease: f64 = (0..n).map(|i| g[i] * (trial[i] - x[i])).sum();
                if decrease.is_nan() || decrease >= 0.0 {
                    // Nothing moves (or the projection turned the step uphill): shorter.
                    alpha *= 0.5;
                    continue;
                }
                evaluations += 1;
                let value = match objective.value(&trial) {
                    Ok(ft) if ft.is_finite() => {
                        if ft <= f + ARMIJO * decrease {
                            gradient_evaluations += 1;
                            if let Some(gt) = checked_gradient(&mut objective, &trial) {
                                accepted = Some((ft, gt));
                                break;
                            }
                            f64::INFINITY
                        } else {
                            ft
                        }
                    }
                    _ => f64::INFINITY,
                };
                // Quadratic through f, the slope along the path and the trial value.
                let slope_alpha = decrease / alpha;
                let curvature = value - f - decrease;
                let next = if value.is_finite() && curvature > 0.0 {
                    -slope_alpha * alpha * alpha / (2.0 * curvature)
                } else {
                    0.1 * alpha
                };
                alpha = next.clamp(0.1 * alpha, 0.5 * alpha);
                backtracked = true;
            }
            // Expansion (the curvature half of the weak Wolfe conditions): while the first
            // trial was accepted and the slope along the path there is still steeper than
            // 0.9 × the initial slope, double the step and keep it if it decreases f more.
            if let (Some((ft, gt)), false) = (accepted.as_mut(), backtracked || first) {
                for _ in 0..MAX_EXPANSIONS {
                    let path_slope: f64 = (0..n)
                        .filter(|&i| trial[i] > lower[i] && trial[i] < upper[i])
                        .map(|i| gt[i] * d[i])
                        .sum();
                    if path_slope >= CURVATURE * slope || evaluations >= options.max_evaluations {
                        break;
                    }
                    let longer = 2.0 * alpha;
                    for i in 0..n {
                        expanded[i] = project(i, x[i] + longer * d[i]);
                    }
                    if expanded == trial {
                        break;
                    }
                    let decrease: f64 = (0..n).map(|i| g[i] * (expanded[i] - x[i])).sum();
                    evaluations += 1;
                    let fe = match objective.value(&expanded) {
                        Ok(fe) if fe.is_finite() && fe <= f + ARMIJO * decrease && fe < *ft => fe,
                        _ => break,
                    };
                    gradient_evaluations += 1;
                    let Some(ge) = checked_gradient(&mut objective, &expanded) else {
                        break;
                    };
                    *ft = fe;
                    *gt = ge;
                    std::mem::swap(&mut trial, &mut expanded);
                    alpha = longer;
                }
            }
            if accepted.is_some() || evaluations >= options.max_evaluations || steepest {
                break;
            }
        }
        let Some((f_new, g_new)) = accepted else {
            break if evaluations >= options.max_evaluations {
                Termination::MaxEvaluations
            } else {
                Termination::LineSearchFailed
            };
        };
        iterations += 1;
        let s: Vec<f64> = (0..n).map(|i| trial[i] - x[i]).collect();
        let y: Vec<f64> = (0..n).map(|i| g_new[i] - g[i]).collect();
        let sy: f64 = s.iter().zip(&y).map(|(a, b)| a * b).sum();
        let yy: f64 = y.iter().map(|v| v * v).sum();
        if sy > f64::EPSILON * yy {
            if pairs.len() == options.memory {
                pairs.pop_front();
            }
            pairs.push_back((s, y));
        }
        let f_old = f;
        x.copy_from_slice(&trial);
        f = f_new;
        g = g_new;
        if f_old - f <= options.relative_decrease_tolerance * f_old.abs().max(f.abs()).max(1.0) {
            break Termination::RelativeDecrease;
        }
        if evaluations >= options.max_evaluations {
            break Termination::MaxEvaluations;
        }
    };
    Ok(Minimum {
        x,
        value: f,
        gradient: g,
        iterations,
        evaluations,
        gradient_evaluations,
        termination,
    })
}

/// d = −H g on the free variables (0 elsewhere) by the L-BFGS two-loop recursion over
/// `pairs` (oldest first) restricted to the free variables. `alphas` has room for every
/// pair.
fn two_loop(
    free: &[bool],
    g: &[f64],
    pairs: &std::collections::VecDeque<(Vec<f64>, Vec<f64>)>,
    alphas: &mut [f64],
    d: &mut [f64],
) {
    for i in 0..g.len() {
        d[i] = if free[i] { g[i] } else { 0.0 };
    }
    let mut gamma = 1.0;
    let mut newest = true;
    for (k, (s, y)) in pairs.iter().enumerate().rev() {
        let sy = free_dot(free, s, y);
        if sy.is_nan() || sy <= 0.0 {
            alphas[k] = f64::NAN; // skipped
            continue;
        }
        if newest {
            gamma = sy / free_dot(free, y, y);
            newest = false;
        }
        let a = free_dot(free, s, d) / sy;
        alphas[k] = a;
        for i in 0..d.len() {
            if free[i] {
                d[i] -= a * y[i];
            }
        }
    }
    for v in d.iter_mut() {
        *v *= gamma;
    }
    for (k, (s, y)) in pairs.iter().enumerate() {
        let a = alphas[k];
        if a.is_nan() {
            continue;
        }
        let b = free_dot(free, y, d) / free_dot(free, s, y);
        for i in 0..d.len() {
            if free[i] {
                d[i] += s[i] * (a - b);
            }
        }
    }
    for v in d.iter_mut() {
        *v = -*v;
    }
}
