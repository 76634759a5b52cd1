//! The bounded least squares of the saturation-aware allocator: an active-set method
//! on the rotor box 0 ≤ u ≤ 1 with the wrench axes weighted (see [`crate::control::allocation`]
//! for the cost and the iteration bound).
#![allow(clippy::needless_range_loop)]

use crate::vehicle::Effectiveness;
use crate::vehicle::NUM_ROTORS;
use crate::vehicle::clip_unit;
use crate::{Real, c};
use nalgebra::Vector4;

/// The least-squares data of one weighting of the wrench axes, computed when Ψ is
/// (re)loaded: A = diag(s) Ψ with s_r = √weight_r / scale_r, and the products AᵀA and
/// AAᵀ the active-set iterations use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Weighting<T: Real> {
    /// s_r.
    pub(crate) row_scale: [T; 4],
    /// The columns of A: `a[i]` is rotor i's.
    pub(crate) a: [[T; 4]; NUM_ROTORS],
    /// AᵀA.
    pub(crate) ata: [[T; NUM_ROTORS]; NUM_ROTORS],
    /// AAᵀ.
    pub(crate) aat: [[T; 4]; 4],
}

impl<T: Real> Weighting<T> {
    pub(crate) fn zero() -> Self {
        Weighting {
            row_scale: [T::zero(); 4],
            a: [[T::zero(); 4]; NUM_ROTORS],
            ata: [[T::zero(); NUM_ROTORS]; NUM_ROTORS],
            aat: [[T::zero(); 4]; 4],
        }
    }

    pub(crate) fn new(psi: &Effectiveness<T>, axis_scale: &Vector4<T>, weights: &[f64; 4]) -> Self {
        let mut wt = Self::zero();
        for r in 0..4 {
            wt.row_scale[r] = c::<T>(weights[r]).sqrt() / axis_scale[r];
        }
        for i in 0..NUM_ROTORS {
            for r in 0..4 {
                wt.a[i][r] = psi[(r, i)] * wt.row_scale[r];
            }
        }
        for i in 0..NUM_ROTORS {
            for j in 0..NUM_ROTORS {
                wt.ata[i][j] = dot4(&wt.a[i], &wt.a[j]);
            }
        }
        for r in 0..4 {
            for t in 0..4 {
                wt.aat[r][t] = (0..NUM_ROTORS).fold(T::zero(), |s, i| s + wt.a[i][r] * wt.a[i][t]);
            }
        }
        wt
    }
}

pub(crate) fn dot4<T: Real>(x: &[T; 4], y: &[T; 4]) -> T {
    x[0] * y[0] + x[1] * y[1] + x[2] * y[2] + x[3] * y[3]
}

/// Where a rotor stands in the working set of the active-set method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Bound {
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
pub(crate) struct ActiveSet<T: Real> {
    pub(crate) u: [T; NUM_ROTORS],
    pub(crate) set: [Bound; NUM_ROTORS],
}

/// The result of one bounded least squares.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Solved<T: Real> {
    pub(crate) point: ActiveSet<T>,
    /// Subproblem solves taken, 1..=[`MAX_ITERATIONS`].
    pub(crate) iterations: u32,
    /// Whether the method stopped at the optimum (KKT conditions) rather than at the cap.
    pub(crate) converged: bool,
}

/// min f(u) = ½‖A u − b‖² + ½ε‖u − u_ref‖² over 0 ≤ u ≤ 1, failed rotors held at 0,
/// with A = diag(s) Ψ and b = diag(s) w of a [`Weighting`]: AᵀA + εI is positive
/// definite, so the minimiser is unique.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BoundedLeastSquares<'a, T: Real> {
    pub(crate) wt: &'a Weighting<T>,
    pub(crate) b: [T; 4],
    pub(crate) eps: T,
    pub(crate) u_ref: [T; NUM_ROTORS],
}

impl<'a, T: Real> BoundedLeastSquares<'a, T> {
    pub(crate) fn new(wt: &'a Weighting<T>, w: &Vector4<T>, u_ref: &[T; NUM_ROTORS]) -> Self {
        let mut b = [T::zero(); 4];
        for r in 0..4 {
            b[r] = w[r] * wt.row_scale[r];
        }
        BoundedLeastSquares {
            wt,
            b,
            eps: c::<T>(REGULARISATION).max(T::default_epsilon() * c(10.0)),
            u_ref: *u_ref,
        }
    }

    pub(crate) fn objective(&self, u: &[T; NUM_ROTORS]) -> T {
        let mut r = self.b.map(|b| -b);
        let mut d = T::zero();
        for i in 0..NUM_ROTORS {
            for (k, rk) in r.iter_mut().enumerate() {
                *rk += self.wt.a[i][k] * u[i];
            }
            d += (u[i] - self.u_ref[i]) * (u[i] - self.u_ref[i]);
        }
        (dot4(&r, &r) + d * self.eps) * c(0.5)
    }

    /// An upper bound on f at any throttle in the box that makes A u = b exactly:
    /// ½ε Σ max(u_ref,i², (1 − u_ref,i)²).
    pub(crate) fn exact_bound(&self) -> T {
        let mut sum = T::zero();
        for &r in self.u_ref.iter() {
            sum += (r * r).max((T::one() - r) * (T::one() - r));
        }
        sum * self.eps * c(0.5)
    }

    /// clip(u_ref) with each clipped rotor held on its bound: with u_ref = Ψ⁺w, the
    /// pseudo-inverse-then-clip allocation.
    pub(crate) fn clipped_start(&self, failed: &[bool; NUM_ROTORS]) -> ActiveSet<T> {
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

    /// The minimiser of f over the free rotors F, the others (B) held where `p` has
    /// them: x_F = argmin ½‖A_F x − c‖² + ½ε‖x − u_ref,F‖² with c = b − A_B u_B. One
    /// Cholesky solve of size at most 4 either way:
    /// * |F| ≤ 4: the normal equations (A_FᵀA_F + εI) x = A_Fᵀc + ε u_ref,F, well
    ///   conditioned in range(A_Fᵀ) even when A_F is rank deficient (a co-axial pair has
    ///   equal thrust, roll and pitch columns);
    /// * |F| > 4: x = u_ref,F + A_Fᵀ (A_F A_Fᵀ + εI)⁻¹ (c − A_F u_ref,F), the same
    ///   solution (as (AᵀA + εI)⁻¹Aᵀ = Aᵀ(AAᵀ + εI)⁻¹), with A_F A_Fᵀ = AAᵀ − Σ_B a_i a_iᵀ.
    ///   Five rotors of this layout always span all four axes (they include a whole
    ///   co-axial pair and rotors of two other arms), so A_F A_Fᵀ is then well conditioned.
    ///
    /// `None` if a pivot of the factorisation is not positive (only with non-finite data).
    pub(crate) fn subproblem(&self, p: &ActiveSet<T>) -> Option<[T; NUM_ROTORS]> {
        let wt = self.wt;
        let mut free = [0usize; NUM_ROTORS];
        let mut held = [0usize; NUM_ROTORS];
        let (mut k, mut h) = (0, 0);
        for i in 0..NUM_ROTORS {
            if p.set[i] == Bound::Free {
                free[k] = i;
                k += 1;
            } else {
                held[h] = i;
                h += 1;
            }
        }
        let (free, held) = (&free[..k], &held[..h]);
        let mut x = p.u;
        let mut m = [[T::zero(); 4]; 4];
        let mut rhs = [T::zero(); 4];
        if k <= 4 {
            // c = b − A_B u_B; unused slots of the padded system are identity rows.
            let mut c = self.b;
            for &j in held {
                for (r, v) in c.iter_mut().enumerate() {
                    *v -= wt.a[j][r] * p.u[j];
                }
            }
            for (s, row) in m.iter_mut().enumerate() {
                row[s] = T::one();
            }
            for (s, &i) in free.iter().enumerate() {
                for (t, &j) in free[..s].iter().enumerate() {
                    m[s][t] = wt.ata[i][j];
                }
                m[s][s] = wt.ata[i][i] + self.eps;
                rhs[s] = dot4(&wt.a[i], &c) + self.eps * self.u_ref[i];
            }
            let sol = cholesky_solve(&m, &rhs)?;
            for (s, &i) in free.iter().enumerate() {
                x[i] = sol[s];
            }
        } else {
            m = wt.aat;
            rhs = self.b;
            for r in 0..4 {
                m[r][r] += self.eps;
            }
            for &i in held {
                let col = &wt.a[i];
                for r in 0..4 {
                    for t in 0..=r {
                        m[r][t] -= col[r] * col[t];
                    }
                    rhs[r] -= col[r] * p.u[i];
                }
            }
            for &i in free {
                for (r, v) in rhs.iter_mut().enumerate() {
                    *v -= wt.a[i][r] * self.u_ref[i];
                }
            }
            let z = cholesky_solve(&m, &rhs)?;
            for &i in free {
                x[i] = self.u_ref[i] + dot4(&wt.a[i], &z);
            }
        }
        Some(x)
    }

    /// The primal active-set method (Nocedal & Wright, *Numerical Optimization*,
    /// algorithm 16.3) from the feasible point `start`: solve the subproblem of the
    /// working set; step towards its minimiser as far as the box allows, holding the
    /// first rotor that reaches a bound; at the minimiser, free the held rotors whose
    /// multipliers have the wrong sign (all of them, until a step is blocked at once by a
    /// rotor of the last such release, then only the worst), or stop: the KKT conditions
    /// hold, the optimum. At most
    /// [`MAX_ITERATIONS`] subproblem solves.
    ///
    /// Every iterate is in the box and f never increases along the way (the subproblem
    /// minimiser's subspace contains the current point and f is convex), so stopping at
    /// the cap still gives an in-range throttle no worse for f than `start` (up to the
    /// final clip of free rotors within 1e-12 of a bound).
    pub(crate) fn solve(&self, start: ActiveSet<T>) -> Solved<T> {
        let tol = c::<T>(1e-12).max(T::default_epsilon() * c(100.0));
        let mut p = start;
        let mut converged = false;
        let mut iterations = 0;
        // Free every held rotor that pulls inwards at once, until a step is blocked at
        // once (α = 0) by a rotor of the last such release; from then on one at a time.
        // `released`: the rotors freed at the last subproblem minimiser.
        let mut all_at_once = true;
        let mut released = [false; NUM_ROTORS];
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
                let limit = if x[i] < -tol {
                    Some(((-p.u[i]) / (x[i] - p.u[i]), Bound::Lower))
                } else if x[i] > T::one() + tol {
                    Some(((T::one() - p.u[i]) / (x[i] - p.u[i]), Bound::Upper))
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
            if let Some((i, b)) = blocking {
                if alpha == T::zero() && released[i] {
                    all_at_once = false;
                }
                for j in 0..NUM_ROTORS {
                    p.u[j] += (x[j] - p.u[j]) * alpha;
                }
                p.set[i] = b;
                p.u[i] = if b == Bound::Upper {
                    T::one()
                } else {
                    T::zero()
                };
                continue;
            }
            p.u = x;
            // At the subproblem's minimiser: the multiplier of a held rotor is ∓∂f/∂u_i,
            // ∇f = Aᵀ(A u − b) + ε(u − u_ref).
            let mut r = self.b.map(|b| -b);
            for (col, &ui) in self.wt.a.iter().zip(p.u.iter()) {
                for (rk, &ak) in r.iter_mut().zip(col.iter()) {
                    *rk += ak * ui;
                }
            }
            let mut worst = (tol, None);
            released = [false; NUM_ROTORS];
            for i in 0..NUM_ROTORS {
                let sign = match p.set[i] {
                    Bound::Lower => -T::one(),
                    Bound::Upper => T::one(),
                    _ => continue,
                };
                let pull = (dot4(&self.wt.a[i], &r) + (p.u[i] - self.u_ref[i]) * self.eps) * sign;
                if pull > tol && all_at_once {
                    released[i] = true;
                }
                if pull > worst.0 {
                    worst = (pull, Some(i));
                }
            }
            match worst.1 {
                Some(i) => {
                    released[i] = true;
                    for j in 0..NUM_ROTORS {
                        if released[j] {
                            p.set[j] = Bound::Free;
                        }
                    }
                }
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

/// Solve M x = rhs for a symmetric positive definite 4 × 4 M given by its lower
/// triangle, by Cholesky (M = L Lᵀ); `None` unless every pivot is positive.
///
/// One of the core's three Cholesky factorisations, kept apart on purpose (issue 17):
/// nalgebra's (`Allocator::set_health`, once per health change, off the hot path), this
/// one (every saturated allocation: fixed 4 × 4 arrays, inverse pivots multiplied in), and
/// the GP's (`gp::model`, column-wise on `CAP` × `CAP` storage with the jitter schedule,
/// extended row by row in flight). Each performs its operations in its own order; one
/// in place of another would change the last bits of every allocation or prediction, and
/// so of every flight (the golden C vectors and the bit-identity digests).
pub(crate) fn cholesky_solve<T: Real>(m: &[[T; 4]; 4], rhs: &[T; 4]) -> Option<[T; 4]> {
    let mut l = [[T::zero(); 4]; 4];
    let mut inv = [T::zero(); 4];
    for j in 0..4 {
        let mut d = m[j][j];
        for p in 0..j {
            d -= l[j][p] * l[j][p];
        }
        // Positive, not zero, negative or NaN.
        if d.partial_cmp(&T::zero()) != Some(core::cmp::Ordering::Greater) {
            return None;
        }
        let pivot = d.sqrt();
        l[j][j] = pivot;
        inv[j] = T::one() / pivot;
        for i in j + 1..4 {
            let mut s = m[i][j];
            for p in 0..j {
                s -= l[i][p] * l[j][p];
            }
            l[i][j] = s * inv[j];
        }
    }
    let mut y = [T::zero(); 4];
    for i in 0..4 {
        let mut s = rhs[i];
        for p in 0..i {
            s -= l[i][p] * y[p];
        }
        y[i] = s * inv[i];
    }
    for i in (0..4).rev() {
        let mut s = y[i];
        for p in i + 1..4 {
            s -= l[p][i] * y[p];
        }
        y[i] = s * inv[i];
    }
    Some(y)
}

/// Tikhonov term (normalised throttle units) pulling the solution towards Ψ⁺w, which
/// makes the least-squares problems strictly convex so that their solution is unique.
pub const REGULARISATION: f64 = 1e-10;

/// Most active-set iterations (subproblem solves) one bounded least squares of the
/// saturation-aware allocator takes; an allocation solves at most two. See the module
/// documentation for the cost this bounds and what is proven about it.
pub const MAX_ITERATIONS: u32 = 16;
