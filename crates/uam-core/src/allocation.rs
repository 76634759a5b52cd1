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

use crate::error::{Error, Problem, finite};
use crate::params::{NUM_ROTORS, VehicleParams};
use crate::plant::clip_unit;
use crate::{Real, c};
use nalgebra::{SMatrix, SVector, Vector3, Vector4};

/// Effectiveness matrix Ψ: rows [ΣF_z, L, M, N], one column per rotor.
pub type Effectiveness<T> = SMatrix<T, 4, NUM_ROTORS>;
/// Throttle vector, one entry per rotor.
pub type Throttle<T> = SVector<T, NUM_ROTORS>;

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
    /// Active-set iterations (subproblem solves) the saturation-aware allocator took:
    /// 0 when Ψ⁺w was in range (and for the pseudo-inverse), at most
    /// 2 × [`MAX_ITERATIONS`].
    pub iterations: u32,
    /// Whether every bounded least squares stopped at its optimum rather than at
    /// [`MAX_ITERATIONS`] (always so in the tests; see the module documentation).
    pub converged: bool,
}

/// The allocator: configuration only (Ψ, Ψ⁺, rotor health, method); allocation is a
/// pure function of the commanded wrench. [`Allocator::set_health`] reloads Ψ and Ψ⁺ in
/// place when a rotor is reported failed or degraded, without allocating (as PX4's
/// allocator zeroes the effectiveness of a failed motor and reloads its matrix).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocator<T: Real> {
    params: VehicleParams<T>,
    effectiveness: Effectiveness<T>,
    pinv: SMatrix<T, NUM_ROTORS, 4>,
    health: [T; NUM_ROTORS],
    failed: [bool; NUM_ROTORS],
    method: AllocationMethod,
    /// Per-axis normalisation (the axis authority about hover) for the least-squares stage.
    axis_scale: Vector4<T>,
}

/// Priority weights of the saturation-aware allocator on the normalised errors of
/// [ΣF_z, L, M, N]: roll and pitch first, then thrust, then yaw.
pub const PRIORITY_WEIGHTS: [f64; 4] = [1e-2, 1.0, 1.0, 1e-4];
/// Tikhonov term (normalised throttle units) pulling the solution towards Ψ⁺w, which
/// makes the least-squares problems strictly convex so that their solution is unique.
pub const REGULARISATION: f64 = 1e-10;
/// Most subproblem solves one bounded least squares of the saturation-aware allocator
/// takes (see the module documentation); an allocation solves at most two.
pub const MAX_ITERATIONS: u32 = 24;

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
        // Ψ⁺ = Ψᵀ (Ψ Ψᵀ)⁻¹ (eq. 54), through a Cholesky solve rather than an inverse.
        let gram = psi * psi.transpose();
        let chol = gram.cholesky().ok_or(Error::AllocationRankDeficient)?;
        // Reject a numerically singular Gram matrix (pivot ratio of the factor).
        let l = chol.l();
        let diag = l.diagonal();
        if diag.min() <= diag.max() * c::<T>(1e-6) {
            return Err(Error::AllocationRankDeficient);
        }
        self.pinv = chol.solve(&psi).transpose();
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
        finite("thrust_command", command.thrust)?;
        for i in 0..3 {
            finite("moment_command", command.moment[i])?;
        }
        let w = command.to_vector();
        let (u, iterations, converged) = match self.method {
            AllocationMethod::PseudoInverse => ((self.pinv * w).map(clip_unit), 0, true),
            AllocationMethod::SaturationAware => self.prioritised(&w),
        };
        let achieved = self.effectiveness * u;
        let mut throttle = [T::zero(); NUM_ROTORS];
        for (t, &ui) in throttle.iter_mut().zip(u.iter()) {
            *t = ui;
        }
        Ok(Allocation {
            throttle,
            achieved: Wrench::from_vector(&achieved),
            unallocated: Wrench::from_vector(&(w - achieved)),
            iterations,
            converged,
        })
    }

    /// Saturation-aware allocation, with the active-set iterations it took and whether
    /// each bounded least squares reached its optimum:
    /// 1. Ψ⁺w when it lies in the box (the common case, and then identical to the paper);
    /// 2. otherwise, if any throttle in the box produces w, that one (closest to Ψ⁺w):
    ///    an equally weighted bounded least squares, polished on the unsaturated rotors;
    /// 3. otherwise the bounded least squares with [`PRIORITY_WEIGHTS`], its roll and
    ///    pitch then polished on the unsaturated rotors at the expense of thrust and yaw.
    ///    It starts from the solution of step 2 when that is no worse for its objective
    ///    than clip(Ψ⁺w), else from clip(Ψ⁺w).
    fn prioritised(&self, w: &Vector4<T>) -> (Throttle<T>, u32, bool) {
        let u_pinv = self.pinv * w;
        if u_pinv.iter().all(|&u| (T::zero()..=T::one()).contains(&u)) {
            return (u_pinv, 0, true);
        }
        let tol = c::<T>(1e-9).max(T::default_epsilon() * c(100.0));
        let equal = self.least_squares(w, &[1.0; 4], &u_pinv);
        let first = equal.solve(equal.clipped_start(&self.failed));
        let exact = self.polish(w, &first.point.u, &[true; 4]);
        let residual = (w - self.effectiveness * exact).component_div(&self.axis_scale);
        if residual.amax() <= tol {
            return (exact, first.iterations, first.converged);
        }
        let weighted = self.least_squares(w, &PRIORITY_WEIGHTS, &u_pinv);
        let clipped = weighted.clipped_start(&self.failed);
        let start = if weighted.objective(&first.point.u) <= weighted.objective(&clipped.u) {
            first.point
        } else {
            clipped
        };
        let second = weighted.solve(start);
        let roll_pitch = [false, true, true, false];
        (
            self.polish(w, &second.point.u, &roll_pitch),
            first.iterations + second.iterations,
            first.converged && second.converged,
        )
    }

    /// The problem min Σ_r weight_r ((Ψu − w)_r / scale_r)² + ε‖u − u_ref‖² over
    /// 0 ≤ u ≤ 1, failed rotors held at 0.
    fn least_squares(
        &self,
        w: &Vector4<T>,
        weights: &[f64; 4],
        u_ref: &Throttle<T>,
    ) -> BoundedLeastSquares<T> {
        let mut a = self.effectiveness;
        let mut b = *w;
        for r in 0..4 {
            let s = c::<T>(weights[r]).sqrt() / self.axis_scale[r];
            a.row_mut(r).scale_mut(s);
            b[r] *= s;
        }
        BoundedLeastSquares {
            a,
            b,
            eps: c::<T>(REGULARISATION).max(T::default_epsilon() * c(10.0)),
            u_ref: *u_ref,
        }
    }

    /// Remove the remaining error of the `rows` of the wrench with the unsaturated
    /// rotors (minimum-norm step on their columns), as far as the box allows.
    fn polish(&self, w: &Vector4<T>, u: &Throttle<T>, rows: &[bool; 4]) -> Throttle<T> {
        let margin = c::<T>(1e-12);
        let mut a = self.effectiveness;
        for i in 0..NUM_ROTORS {
            if self.failed[i] || u[i] <= margin || u[i] >= T::one() - margin {
                a.column_mut(i).fill(T::zero());
            }
        }
        let mut error = w - self.effectiveness * u;
        for r in 0..4 {
            if !rows[r] {
                a.row_mut(r).fill(T::zero());
                error[r] = T::zero();
            }
        }
        // Rows left out get an identity block, so the Gram matrix stays invertible and
        // their multipliers are zero.
        let mut gram = a * a.transpose();
        for r in 0..4 {
            if !rows[r] {
                gram[(r, r)] = T::one();
            }
        }
        let Some(chol) = gram.cholesky() else {
            return *u;
        };
        let step = a.transpose() * chol.solve(&error);
        let mut alpha = T::one();
        for i in 0..NUM_ROTORS {
            let target = u[i] + step[i];
            if target > T::one() {
                alpha = alpha.min((T::one() - u[i]) / step[i]);
            } else if target < T::zero() {
                alpha = alpha.min(-u[i] / step[i]);
            }
        }
        let polished = (u + step * alpha).map(clip_unit);
        // The free columns may be rank-deficient in these rows (a co-axial pair has
        // identical roll and pitch columns); keep the step only if it helps.
        let size = |v: &Throttle<T>| {
            let mut r = (w - self.effectiveness * v).component_div(&self.axis_scale);
            for (k, &keep) in rows.iter().enumerate() {
                if !keep {
                    r[k] = T::zero();
                }
            }
            r.norm_squared()
        };
        if size(&polished) <= size(u) {
            polished
        } else {
            *u
        }
    }
}

/// Where a rotor stands in the working set of the active-set method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Bound {
    /// Strictly between its bounds (or at one, not yet held there).
    Free,
    /// Held at 0.
    Lower,
    /// Held at 1.
    Upper,
    /// A failed rotor, held at 0 for good.
    Fixed,
}

/// A feasible point of the active-set method and its working set.
#[derive(Debug, Clone, Copy)]
struct ActiveSet<T: Real> {
    u: Throttle<T>,
    set: [Bound; NUM_ROTORS],
}

/// The result of one bounded least squares.
#[derive(Debug, Clone, Copy)]
struct Solved<T: Real> {
    point: ActiveSet<T>,
    /// Subproblem solves taken, 1..=[`MAX_ITERATIONS`].
    iterations: u32,
    /// Whether the method stopped at the optimum (KKT conditions) rather than at the cap.
    converged: bool,
}

/// min f(u) = ½‖A u − b‖² + ½ε‖u − u_ref‖² over 0 ≤ u ≤ 1, failed rotors held at 0:
/// A is Ψ with its rows weighted and normalised, so AᵀA + εI is positive definite and
/// the minimiser unique.
#[derive(Debug, Clone, Copy)]
struct BoundedLeastSquares<T: Real> {
    a: Effectiveness<T>,
    b: Vector4<T>,
    eps: T,
    u_ref: Throttle<T>,
}

impl<T: Real> BoundedLeastSquares<T> {
    fn objective(&self, u: &Throttle<T>) -> T {
        let r = self.a * u - self.b;
        (r.norm_squared() + (u - self.u_ref).norm_squared() * self.eps) * c(0.5)
    }

    /// clip(u_ref) with each clipped rotor held on its bound: with u_ref = Ψ⁺w, the
    /// pseudo-inverse-then-clip allocation.
    fn clipped_start(&self, failed: &[bool; NUM_ROTORS]) -> ActiveSet<T> {
        let mut p = ActiveSet {
            u: self.u_ref.map(clip_unit),
            set: [Bound::Free; NUM_ROTORS],
        };
        for i in 0..NUM_ROTORS {
            p.set[i] = if failed[i] {
                p.u[i] = T::zero();
                Bound::Fixed
            } else if self.u_ref[i] <= T::zero() {
                Bound::Lower
            } else if self.u_ref[i] >= T::one() {
                Bound::Upper
            } else {
                Bound::Free
            };
        }
        p
    }

    /// The minimiser of f over the free rotors, the others held where `p` has them:
    /// x_F = argmin ½‖A_F x − c‖² + ½ε‖x − u_ref,F‖² with c = b − A_B u_B. One 4 × 4
    /// Cholesky solve either way:
    /// * at most 4 free rotors: the normal equations (A_FᵀA_F + εI) x = A_Fᵀc + ε u_ref,F,
    ///   of size |F| ≤ 4 (padded to 4 with identity rows), well conditioned in range(A_Fᵀ)
    ///   even when A_F is rank deficient (a co-axial pair has equal roll and pitch columns);
    /// * more: x = u_ref,F + A_Fᵀ (A_F A_Fᵀ + εI)⁻¹ (c − A_F u_ref,F) (the same solution,
    ///   by (AᵀA + εI)⁻¹Aᵀ = Aᵀ(AAᵀ + εI)⁻¹). Five or more rotors of this layout always span
    ///   all four axes (one full co-axial pair and two other arms), so A_F A_Fᵀ is then
    ///   well conditioned.
    ///
    /// `None` if the Cholesky factorisation fails (not positive definite: only with
    /// non-finite data).
    fn subproblem(&self, p: &ActiveSet<T>) -> Option<Throttle<T>> {
        let mut c = self.b;
        let mut free = [0usize; NUM_ROTORS];
        let mut k = 0;
        for i in 0..NUM_ROTORS {
            if p.set[i] == Bound::Free {
                free[k] = i;
                k += 1;
            } else {
                c -= self.a.column(i) * p.u[i];
            }
        }
        let mut x = p.u;
        if k == 0 {
            return Some(x);
        }
        if k <= 4 {
            let mut m = nalgebra::Matrix4::<T>::identity();
            let mut rhs = Vector4::<T>::zeros();
            for s in 0..k {
                let col = self.a.column(free[s]);
                for t in 0..s {
                    let v = col.dot(&self.a.column(free[t]));
                    m[(s, t)] = v;
                    m[(t, s)] = v;
                }
                m[(s, s)] = col.norm_squared() + self.eps;
                rhs[s] = col.dot(&c) + self.eps * self.u_ref[free[s]];
            }
            let sol = m.cholesky()?.solve(&rhs);
            for s in 0..k {
                x[free[s]] = sol[s];
            }
        } else {
            let mut a_free = self.a;
            for i in 0..NUM_ROTORS {
                if p.set[i] == Bound::Free {
                    c -= self.a.column(i) * self.u_ref[i];
                } else {
                    a_free.column_mut(i).fill(T::zero());
                }
            }
            let gram = a_free * a_free.transpose() + nalgebra::Matrix4::<T>::identity() * self.eps;
            let step = a_free.transpose() * gram.cholesky()?.solve(&c);
            for &i in &free[..k] {
                x[i] = self.u_ref[i] + step[i];
            }
        }
        Some(x)
    }

    /// The primal active-set method (Nocedal & Wright, Algorithm 16.3) from the feasible
    /// point `start`: solve the subproblem of the working set; step towards its minimiser
    /// as far as the box allows, holding the first rotor that reaches a bound; at the
    /// minimiser, free the held rotor whose multiplier has the wrong sign, or stop (the
    /// KKT conditions hold: the optimum). At most [`MAX_ITERATIONS`] subproblem solves.
    ///
    /// Every iterate is in the box and f never increases, so stopping at the cap still
    /// gives an in-range throttle no worse for f than `start`.
    fn solve(&self, start: ActiveSet<T>) -> Solved<T> {
        let tol = c::<T>(1e-12).max(T::default_epsilon() * c(100.0));
        let mut p = start;
        let mut converged = false;
        let mut iterations = 0;
        while iterations < MAX_ITERATIONS {
            iterations += 1;
            let Some(x) = self.subproblem(&p) else { break };
            // Longest step towards x that stays feasible.
            let mut alpha = T::one();
            let mut blocking = None;
            for i in 0..NUM_ROTORS {
                if p.set[i] != Bound::Free {
                    continue;
                }
                let step = x[i] - p.u[i];
                let limit = if x[i] < -tol {
                    Some(((-p.u[i]) / step, Bound::Lower))
                } else if x[i] > T::one() + tol {
                    Some(((T::one() - p.u[i]) / step, Bound::Upper))
                } else {
                    None
                };
                if let Some((a, b)) = limit {
                    if a < alpha {
                        alpha = a.max(T::zero());
                        blocking = Some((i, b));
                    }
                }
            }
            p.u += (x - p.u) * alpha;
            if let Some((i, b)) = blocking {
                p.set[i] = b;
                p.u[i] = if b == Bound::Upper {
                    T::one()
                } else {
                    T::zero()
                };
                continue;
            }
            // At the subproblem's minimiser: the multiplier of a held rotor is ∓∂f/∂u_i.
            let grad = self.a.transpose() * (self.a * p.u - self.b) + (p.u - self.u_ref) * self.eps;
            let mut worst = (tol, None);
            for i in 0..NUM_ROTORS {
                let pull = match p.set[i] {
                    Bound::Lower => -grad[i],
                    Bound::Upper => grad[i],
                    _ => T::zero(),
                };
                if pull > worst.0 {
                    worst = (pull, Some(i));
                }
            }
            match worst.1 {
                Some(i) => p.set[i] = Bound::Free,
                None => {
                    converged = true;
                    break;
                }
            }
        }
        p.u = p.u.map(clip_unit);
        Solved {
            point: p,
            iterations,
            converged,
        }
    }
}
