//! Control allocation for the over-actuated octa-rotor (section 3.3).
//!
//! The effectiveness matrix Ψ (eq. 52) maps the eight rotor throttles to the wrench
//! `[ΣF_z, L, M, N]`. Two allocators share it:
//!
//! * [`AllocationMethod::PseudoInverse`]: the paper's u = Ψ⁺ w (eqs. 53-54), then clipped
//!   to [0, 1].
//! * [`AllocationMethod::SaturationAware`] (default): Ψ⁺w when no rotor saturates;
//!   otherwise any in-range throttle that produces w exactly (using the null space of Ψ,
//!   which the pseudo-inverse ignores); and when w is out of reach, a bounded weighted
//!   least squares in which roll and pitch keep priority over thrust, and thrust over
//!   yaw (the weights are [`PRIORITY_WEIGHTS`]). The bounded problems are small
//!   strictly convex QPs solved exactly by a primal active-set method.
//!
//! Both report the wrench they could not produce.
//!
//! # Cost and iteration bound of the saturation-aware allocator
//!
//! Each bounded least squares, min ½‖A u − b‖² + ½ε‖u − u_ref‖² over 0 ≤ u ≤ 1 with A the
//! 4 × 8 weighted Ψ and u_ref = Ψ⁺w, is solved by the primal active-set method (Nocedal &
//! Wright, *Numerical Optimization*, 2nd ed., algorithm 16.3) from clip(Ψ⁺w) with each
//! clipped rotor held on its bound. One iteration solves the subproblem of its working set
//! with a single Cholesky factorisation of size at most 4 (the normal equations of at most
//! four free rotors, or the 4 × 4 A_F A_Fᵀ + εI for more; AᵀA and AAᵀ are computed when Ψ
//! is loaded), then a ratio test and the multipliers: at most about 230 multiply-adds,
//! 4 square roots and 12 divisions. At a subproblem minimiser every held rotor whose
//! multiplier has the wrong sign is freed at once, until a step is blocked at once
//! (α = 0) by a rotor of the last such release; from then on one at a time (the textbook
//! rule).
//!
//! The weighted problem is solved first; the equally weighted one (does any in-range
//! throttle produce w?) only when the weighted optimum does not already prove w out of
//! reach. So an allocation solves at most two problems of at most [`MAX_ITERATIONS`](crate::control::bounded_least_squares::MAX_ITERATIONS) = 16
//! iterations each, plus at most two polish steps (a 4 × 4 Cholesky each): at most about
//! 8 000 multiply-adds, 136 square roots and 420 divisions, whatever the input; typically
//! 1 to 6 iterations in all (`cargo bench -p uam-core --bench flights` prints the flights').
//!
//! What is proven and what is measured:
//! * the cost bound above holds for every input (the iteration cap);
//! * every iterate lies in the box and the objective never increases, so even an
//!   allocation stopped at the cap is in range, and its weighted objective (and so its
//!   roll and pitch error) is no larger than that of the pseudo-inverse clipped, where it
//!   starts: the property the tests check against the paper's allocator;
//! * the method reaches the exact optimum in finitely many iterations (AᵀA + εI is
//!   positive definite, the objective strictly decreases from one subspace minimiser to
//!   the next, so no working set recurs), but that argument bounds the iterations only by
//!   the number of working sets, 3⁸;
//! * that the optimum is reached within the cap is measured, not proven: 2.2 million
//!   random wrenches in f64 (within and far beyond reach, 100 000 for each of 22
//!   rotor-health masks with failed and degraded rotors) and 440 000 in f32 needed at most
//!   13 iterations in all, and the test `allocation_bound` checks 4000 more on every run. [`AllocationReport::converged`] says
//!   at run time whether the optimum was reached.

// The small fixed-size linear algebra below reads as the formulas with index loops.
#![allow(clippy::needless_range_loop)]

use crate::control::BoundedLeastSquares;
use crate::control::Weighting;
use crate::control::cholesky_solve;
use crate::control::dot4;
use crate::error::{Error, Problem, finite};
use crate::vehicle::clip_unit;
pub use crate::vehicle::{Effectiveness, Throttle};
use crate::vehicle::{NUM_ROTORS, VehicleParams};
use crate::{Real, c};
use nalgebra::{SMatrix, Vector3, Vector4};

/// A body-frame wrench: collective force along body z and the three moments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench<T: Real> {
    /// ΣF_z (N); negative is up (FRD body frame).
    pub thrust: T,
    /// (L, M, N) (N·m).
    pub moment: Vector3<T>,
}

impl<T: Real> Wrench<T> {
    /// As the vector [ΣF_z, L, M, N].
    pub fn to_vector(&self) -> Vector4<T> {
        Vector4::new(self.thrust, self.moment.x, self.moment.y, self.moment.z)
    }

    /// From the vector [ΣF_z, L, M, N].
    pub fn from_vector(v: &Vector4<T>) -> Self {
        Wrench {
            thrust: v.x,
            moment: Vector3::new(v.y, v.z, v.w),
        }
    }
}

/// Which allocator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AllocationMethod {
    /// Moore-Penrose pseudo-inverse then clipping (eqs. 53-54).
    PseudoInverse,
    /// Roll/pitch first, then thrust, then yaw (default).
    #[default]
    SaturationAware,
}

/// The result of one allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation<T: Real> {
    /// Rotor throttles, each in [0, 1]; failed rotors are 0.
    pub throttle: [T; NUM_ROTORS],
    /// The wrench these throttles produce, Ψ u.
    pub achieved: Wrench<T>,
    /// Commanded minus achieved wrench: what the rotors could not produce.
    pub unallocated: Wrench<T>,
}

/// How the saturation-aware allocator's active-set method went for one allocation
/// ([`Allocator::allocate_with_report`]). Kept apart from [`Allocation`], whose 128 bytes
/// (f64) the control step copies without a `memcpy` call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AllocationReport {
    /// Active-set iterations (subproblem solves): 0 when Ψ⁺w was in range (and for the
    /// pseudo-inverse), at most 2 × [`MAX_ITERATIONS`](crate::control::bounded_least_squares::MAX_ITERATIONS).
    pub iterations: u32,
    /// Whether every bounded least squares stopped at its optimum rather than at
    /// [`MAX_ITERATIONS`](crate::control::bounded_least_squares::MAX_ITERATIONS) (always so in the tests; see the module documentation). When
    /// not, the throttle is still in range and no worse than Ψ⁺w clipped.
    pub converged: bool,
}

/// The allocator: configuration only (Ψ, Ψ⁺, rotor health, method); allocation is a
/// pure function of the commanded wrench. [`Allocator::set_health`] reloads Ψ and Ψ⁺ in
/// place when a rotor is reported failed or degraded, without allocating (as PX4's
/// allocator zeroes the effectiveness of a failed motor and reloads its matrix).
///
/// # Example
///
/// The hover wrench (ΣF_z = −m g, no moment) with every rotor working gives eight equal
/// throttles m g / (8 η T_max), whose thrust sums to m g. A wrench within reach is
/// produced exactly: Ψ Ψ⁺ = I, and nothing is left unallocated.
///
/// ```
/// use nalgebra::{Matrix4, Vector3};
/// use uam_core::{AllocationMethod, Allocator, VehicleParams, Wrench};
///
/// fn main() -> Result<(), uam_core::Error> {
///     let vehicle = VehicleParams::<f64>::paper();
///     let allocator = Allocator::new(&vehicle, AllocationMethod::default(), [false; 8])?;
///     let (weight, rotor_max) = (vehicle.mass * vehicle.gravity, vehicle.rotor_thrust_max());
///     let hover = allocator.allocate(&Wrench { thrust: -weight, moment: Vector3::zeros() })?;
///     let each = weight / (8.0 * rotor_max); // 0.499 for the paper's vehicle
///     assert!(hover.throttle.iter().all(|u| (u - each).abs() < 1e-12));
///     assert!((hover.throttle.iter().sum::<f64>() * rotor_max - weight).abs() < 1e-9);
///
///     let psi_psi_plus = allocator.effectiveness() * allocator.pseudo_inverse();
///     assert!((psi_psi_plus - Matrix4::identity()).norm() < 1e-12);
///     let moment = Vector3::new(500.0, -300.0, 50.0); // N·m
///     let manoeuvre = allocator.allocate(&Wrench { thrust: -weight, moment })?;
///     assert!((manoeuvre.achieved.moment - moment).norm() < 1e-9);
///     assert!(manoeuvre.unallocated.to_vector().norm() < 1e-9);
///     Ok(())
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocator<T: Real> {
    pub(crate) params: VehicleParams<T>,
    pub(crate) effectiveness: Effectiveness<T>,
    pub(crate) pinv: SMatrix<T, NUM_ROTORS, 4>,
    pub(crate) health: [T; NUM_ROTORS],
    pub(crate) failed: [bool; NUM_ROTORS],
    pub(crate) method: AllocationMethod,
    /// Per-axis normalisation (the axis authority about hover) for the least-squares stage.
    pub(crate) axis_scale: Vector4<T>,
    /// The least-squares data of the equally weighted problem (does w lie within reach?).
    pub(crate) exact: Weighting<T>,
    /// The least-squares data of the problem with [`PRIORITY_WEIGHTS`].
    pub(crate) priority: Weighting<T>,
}

/// Priority weights of the saturation-aware allocator on the normalised errors of
/// [ΣF_z, L, M, N]: roll and pitch first, then thrust, then yaw.
pub const PRIORITY_WEIGHTS: [f64; 4] = [1e-2, 1.0, 1.0, 1e-4];

impl<T: Real> Allocator<T> {
    /// Build Ψ from the rotor geometry of `params` (eq. 52), with `failed` rotors removed.
    pub fn new(
        params: &VehicleParams<T>,
        method: AllocationMethod,
        failed: [bool; NUM_ROTORS],
    ) -> Result<Self, Error> {
        let params = params.validated()?;
        if params.torque_coefficient == T::zero() {
            // Ψ has a zero yaw row: no rotor set can control yaw, whichever failed.
            return Err(Error::invalid("torque_coefficient", Problem::NotPositive));
        }
        let k = params.rotor_thrust_max();
        let half = c::<T>(NUM_ROTORS as f64 / 2.0);
        let axis_scale = Vector4::new(
            k * half,
            k * params.arm[1] * half,
            k * params.arm[0] * half,
            k * params.torque_coefficient * half,
        );
        let mut allocator = Allocator {
            params,
            effectiveness: SMatrix::zeros(),
            pinv: SMatrix::zeros(),
            health: [T::one(); NUM_ROTORS],
            failed: [false; NUM_ROTORS],
            method,
            axis_scale,
            exact: Weighting::zero(),
            priority: Weighting::zero(),
        };
        allocator.set_health(&failed.map(|f| if f { T::zero() } else { T::one() }))?;
        Ok(allocator)
    }

    /// Reload Ψ (each column scaled by its rotor's health h_i ∈ [0, 1]; 0 is failed) and
    /// Ψ⁺ = Ψᵀ (Ψ Ψᵀ)⁻¹ (eq. 54). On error (a health outside [0, 1], field `"health"`;
    /// or rotors that can no longer control all four axes,
    /// [`Error::AllocationRankDeficient`]) the allocator is left as it was.
    pub fn set_health(&mut self, health: &[T; NUM_ROTORS]) -> Result<(), Error> {
        for &h in health {
            if !(finite("health", h)? >= T::zero() && h <= T::one()) {
                return Err(Error::invalid("health", Problem::OutOfRange));
            }
        }
        let mut psi = self.params.effectiveness(&[false; NUM_ROTORS]);
        for (i, &h) in health.iter().enumerate() {
            if h != T::one() {
                let scaled = psi.column(i) * h;
                psi.set_column(i, &scaled);
            }
        }
        // Ψ⁺ = Ψᵀ (Ψ Ψᵀ)⁻¹ (eq. 54), through a Cholesky solve rather than an inverse
        // (nalgebra's: see `cholesky_solve` for why the core keeps three).
        let gram = psi * psi.transpose();
        let chol = gram.cholesky().ok_or(Error::AllocationRankDeficient)?;
        // Reject a numerically singular Gram matrix (pivot ratio of the factor).
        let l = chol.l();
        let diag = l.diagonal();
        if diag.min() <= diag.max() * c::<T>(1e-6) {
            return Err(Error::AllocationRankDeficient);
        }
        self.pinv = chol.solve(&psi).transpose();
        self.exact = Weighting::new(&psi, &self.axis_scale, &[1.0; 4]);
        self.priority = Weighting::new(&psi, &self.axis_scale, &PRIORITY_WEIGHTS);
        self.effectiveness = psi;
        self.health = *health;
        self.failed = health.map(|h| h == T::zero());
        Ok(())
    }

    /// The health of each rotor as the allocator knows it, in [0, 1].
    pub fn health(&self) -> &[T; NUM_ROTORS] {
        &self.health
    }

    /// The effectiveness matrix Ψ (eq. 52).
    pub fn effectiveness(&self) -> &Effectiveness<T> {
        &self.effectiveness
    }

    /// The pseudo-inverse Ψ⁺ (eq. 54).
    pub fn pseudo_inverse(&self) -> &SMatrix<T, NUM_ROTORS, 4> {
        &self.pinv
    }

    /// The allocation method.
    pub fn method(&self) -> AllocationMethod {
        self.method
    }

    /// Which rotors are marked failed.
    pub fn failed(&self) -> [bool; NUM_ROTORS] {
        self.failed
    }

    /// Allocate a commanded wrench to rotor throttles.
    pub fn allocate(&self, command: &Wrench<T>) -> Result<Allocation<T>, Error> {
        self.allocate_with_report(command)
            .map(|(allocation, _)| allocation)
    }

    /// [`Allocator::allocate`], with how its active-set method went.
    #[inline(always)]
    pub fn allocate_with_report(
        &self,
        command: &Wrench<T>,
    ) -> Result<(Allocation<T>, AllocationReport), Error> {
        finite("thrust_command", command.thrust)?;
        for i in 0..3 {
            finite("moment_command", command.moment[i])?;
        }
        let w = command.to_vector();
        let u_pinv = self.pinv * w;
        let (u, iterations, converged) = match self.method {
            AllocationMethod::PseudoInverse => (u_pinv.map(clip_unit), 0, true),
            // Ψ⁺w in the box: the common case, and then identical to the paper.
            AllocationMethod::SaturationAware
                if u_pinv.iter().all(|&u| (T::zero()..=T::one()).contains(&u)) =>
            {
                (u_pinv, 0, true)
            }
            AllocationMethod::SaturationAware => {
                let (u, iterations, converged) = self.prioritised(&w, &u_pinv.into());
                (Throttle::from(u), iterations, converged)
            }
        };
        let achieved = self.effectiveness * u;
        let mut throttle = [T::zero(); NUM_ROTORS];
        for (t, &ui) in throttle.iter_mut().zip(u.iter()) {
            *t = ui;
        }
        let allocation = Allocation {
            throttle,
            achieved: Wrench::from_vector(&achieved),
            unallocated: Wrench::from_vector(&(w - achieved)),
        };
        Ok((
            allocation,
            AllocationReport {
                iterations,
                converged,
            },
        ))
    }

    /// Saturation-aware allocation when Ψ⁺w (`u_pinv`) leaves the box (`allocate` returns
    /// Ψ⁺w itself when it does not), with the active-set iterations it took and whether
    /// each bounded least squares reached its optimum:
    /// 1. (Ψ⁺w in the box: in `allocate`.)
    /// 2. otherwise, if any throttle in the box produces w, that one (closest to Ψ⁺w):
    ///    an equally weighted bounded least squares, polished on the unsaturated rotors;
    /// 3. otherwise the bounded least squares with [`PRIORITY_WEIGHTS`], its roll and
    ///    pitch then polished on the unsaturated rotors at the expense of thrust and yaw.
    ///
    /// The weighted problem of step 3 is solved first, from clip(Ψ⁺w): when its optimum
    /// exceeds what any exact in-range throttle would cost it (`exact_bound`), w is out
    /// of reach and step 2 is skipped; otherwise step 2 starts from that optimum or from
    /// clip(Ψ⁺w), whichever is lower for its own objective.
    ///
    /// Out of line, so that the common, unsaturated step stays small.
    #[inline(never)]
    pub(crate) fn prioritised(
        &self,
        w: &Vector4<T>,
        u_pinv: &[T; NUM_ROTORS],
    ) -> ([T; NUM_ROTORS], u32, bool) {
        let tol = c::<T>(1e-9).max(T::default_epsilon() * c(100.0));
        let weighted = BoundedLeastSquares::new(&self.priority, w, u_pinv);
        let best = weighted.solve(weighted.clipped_start(&self.failed));
        let (mut iterations, mut converged) = (best.iterations, best.converged);
        // Margin ×2 and tol² for round-off.
        let bound = weighted.exact_bound() * c(2.0) + tol * tol;
        if !(best.converged && weighted.objective(&best.point.u) > bound) {
            let equal = BoundedLeastSquares::new(&self.exact, w, u_pinv);
            let clipped = equal.clipped_start(&self.failed);
            let start = if equal.objective(&best.point.u) <= equal.objective(&clipped.u) {
                best.point
            } else {
                clipped
            };
            let solved = equal.solve(start);
            iterations += solved.iterations;
            converged &= solved.converged;
            let exact = self.polish(w, &solved.point.u, &[true; 4]);
            let residual =
                (w - self.effectiveness * Throttle::from(exact)).component_div(&self.axis_scale);
            if residual.amax() <= tol {
                return (exact, iterations, converged);
            }
        }
        let roll_pitch = [false, true, true, false];
        (
            self.polish(w, &best.point.u, &roll_pitch),
            iterations,
            converged,
        )
    }

    /// Remove the remaining error of the `rows` of the wrench with the unsaturated
    /// rotors (minimum-norm step on their columns), as far as the box allows; kept only
    /// if it reduces the normalised error of those rows.
    pub(crate) fn polish(
        &self,
        w: &Vector4<T>,
        u: &[T; NUM_ROTORS],
        rows: &[bool; 4],
    ) -> [T; NUM_ROTORS] {
        let margin = c::<T>(1e-12);
        let psi = &self.effectiveness;
        let columns: [[T; 4]; NUM_ROTORS] =
            core::array::from_fn(|i| [psi[(0, i)], psi[(1, i)], psi[(2, i)], psi[(3, i)]]);
        let column = |i: usize| columns[i];
        // The error of the kept rows (the others set to zero) of throttle v.
        let error_of = |v: &[T; NUM_ROTORS]| {
            let mut e = [w.x, w.y, w.z, w.w];
            for (i, &vi) in v.iter().enumerate() {
                let col = column(i);
                for r in 0..4 {
                    e[r] -= col[r] * vi;
                }
            }
            for r in 0..4 {
                if !rows[r] {
                    e[r] = T::zero();
                }
            }
            e
        };
        let size = |e: &[T; 4]| {
            let mut sum = T::zero();
            for r in 0..4 {
                let x = e[r] / self.axis_scale[r];
                sum += x * x;
            }
            sum
        };
        let free = |i: usize| !self.failed[i] && u[i] > margin && u[i] < T::one() - margin;
        let error = error_of(u);
        // Gram matrix (lower triangle) of the free columns in the kept rows; rows left out
        // get an identity block, so that it stays invertible and their multipliers are 0.
        let mut gram = [[T::zero(); 4]; 4];
        for i in (0..NUM_ROTORS).filter(|&i| free(i)) {
            let col = column(i);
            for r in 0..4 {
                for t in 0..=r {
                    gram[r][t] += col[r] * col[t];
                }
            }
        }
        for k in (0..4).filter(|&k| !rows[k]) {
            for t in 0..4 {
                gram[k][t] = T::zero();
                gram[t][k] = T::zero();
            }
            gram[k][k] = T::one();
        }
        let Some(z) = cholesky_solve(&gram, &error) else {
            return *u;
        };
        let mut step = [T::zero(); NUM_ROTORS];
        let mut alpha = T::one();
        for i in (0..NUM_ROTORS).filter(|&i| free(i)) {
            step[i] = dot4(&column(i), &z);
            let target = u[i] + step[i];
            if target > T::one() {
                alpha = alpha.min((T::one() - u[i]) / step[i]);
            } else if target < T::zero() {
                alpha = alpha.min(-u[i] / step[i]);
            }
        }
        let mut polished = *u;
        for i in 0..NUM_ROTORS {
            polished[i] = clip_unit(u[i] + step[i] * alpha);
        }
        // The free columns may be rank-deficient in these rows (a co-axial pair has
        // identical roll and pitch columns); keep the step only if it helps.
        if size(&error_of(&polished)) <= size(&error) {
            polished
        } else {
            *u
        }
    }
}
