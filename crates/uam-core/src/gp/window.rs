//! The sliding window: a point appended or removed in O(n²) without refactoring (the
//! Cholesky factor updated in place).

use crate::Real;
use crate::error::{Error, Problem, finite};
use crate::gp::GaussianProcess;
use crate::gp::forward_substitution_norm;
use crate::gp::pivot_floor;
use nalgebra::SVector;

impl<T: Real, const CAP: usize, const D: usize> GaussianProcess<T, CAP, D> {
    /// Add the point (`x`, `y`) in raw units (the first `dim` entries of `x` are used) by
    /// extending the Cholesky factor with one row: L l = k(X, x̃) and
    /// L_nn = √(k(x̃, x̃) + σ_n² + jitter − lᵀl); then α by two triangular solves.
    /// O(n·dim + n²), no refactorisation, no allocation.
    ///
    /// Errors, the model unchanged: `"points"` [`Problem::WrongSize`] when the model is
    /// full; `"x"` or `"y"` not finite; `"x"` [`Problem::NotPositiveDefinite`] when the new
    /// pivot falls at or below [`pivot_floor`] (the point duplicates what the model holds
    /// so closely, for this noise, that the factor would lose positive definiteness).
    pub fn append(&mut self, x: &SVector<T, D>, y: T) -> Result<(), Error> {
        self.append_point(x, y)?;
        self.refresh_alpha();
        Ok(())
    }

    /// Remove point `index` (0 = the first stored, the oldest of a window). Deleting row
    /// and column `index` of K_y leaves the factor's leading block as it is and turns the
    /// trailing block into the factor of L₃₃L₃₃ᵀ + l lᵀ (l: column `index` below the
    /// diagonal), a rank-one *update* (not a downdate), done by the classical recurrence
    /// r = √(L_kk² + l_k²) column by column: no square root of a difference, so no
    /// cancellation and no loss of positive definiteness. Then α by two triangular solves.
    /// O((n − index)² + n²), no allocation.
    ///
    /// Errors, the model unchanged: `"index"` [`Problem::OutOfRange`] when index ≥ n.
    pub fn remove(&mut self, index: usize) -> Result<(), Error> {
        self.remove_point(index)?;
        self.refresh_alpha();
        Ok(())
    }

    /// One window slide: [`Self::append`] the point (`x`, `y`), then [`Self::remove`] the
    /// point that was at `index` before, with α updated once. Needs one free slot
    /// (n < `CAP`). O(n·dim + n²).
    ///
    /// Errors, the model unchanged: those of `append`, and `"index"`
    /// [`Problem::OutOfRange`] when index ≥ n.
    pub fn slide(&mut self, x: &SVector<T, D>, y: T, index: usize) -> Result<(), Error> {
        if index >= self.n {
            return Err(Error::invalid("index", Problem::OutOfRange));
        }
        self.append_point(x, y)?;
        self.remove_point(index)?;
        self.refresh_alpha();
        Ok(())
    }

    pub(crate) fn append_point(&mut self, x: &SVector<T, D>, y: T) -> Result<(), Error> {
        let n = self.n;
        if n >= CAP {
            return Err(Error::invalid("points", Problem::WrongSize));
        }
        for &v in &x.as_slice()[..self.dim] {
            finite("x", v)?;
        }
        finite("y", y)?;
        let mut l = [T::zero(); CAP];
        self.unit_kernel(x, Some(&mut l));
        for v in &mut l[..n] {
            *v *= self.signal_variance;
        }
        let ltl = forward_substitution_norm(&self.cholesky, &self.inv_diagonal, n, &mut l);
        let diagonal = self.signal_variance + self.noise_variance + self.jitter;
        let pivot = diagonal - ltl;
        // Written so that NaN is refused too.
        let acceptable = pivot > pivot_floor(n + 1, diagonal);
        if !acceptable {
            return Err(Error::invalid("x", Problem::NotPositiveDefinite));
        }
        let norm = self.normalisation;
        let xn: [T; D] =
            core::array::from_fn(|k| (x[k] - norm.input_offset[k]) / norm.input_scale[k]);
        self.store_point(n, &xn, (y - norm.output_offset) / norm.output_scale);
        for (col, &lj) in self.cholesky.iter_mut().zip(&l[..n]) {
            col[n] = lj;
        }
        let d = pivot.sqrt();
        self.cholesky[n][n] = d;
        self.inv_diagonal[n] = T::one() / d;
        self.n = n + 1;
        Ok(())
    }

    pub(crate) fn remove_point(&mut self, index: usize) -> Result<(), Error> {
        let n = self.n;
        if index >= n {
            return Err(Error::invalid("index", Problem::OutOfRange));
        }
        let m = n - 1;
        // Columns before `index`: drop row `index` (the leading block is unchanged).
        for col in &mut self.cholesky[..index] {
            col.copy_within(index + 1..n, index);
            col[m] = T::zero();
        }
        // The column below the diagonal that the rank-one update adds back, in the new
        // row numbering.
        let mut v = [T::zero(); CAP];
        v[index..m].copy_from_slice(&self.cholesky[index][index + 1..n]);
        // Rank-one update of the trailing block fused with the shift: new column k (rows
        // k..m) comes from old column k + 1 (rows k + 1..n) and v.
        for k in index..m {
            let (left, right) = self.cholesky.split_at_mut(k + 1);
            let (dst, src) = (&mut left[k], &right[0]);
            let lkk = src[k + 1];
            let vk = v[k];
            let r = (lkk * lkk + vk * vk).sqrt();
            let inv_lkk = T::one() / lkk;
            let (cos, sin) = (r * inv_lkk, vk * inv_lkk);
            let inv_cos = lkk / r;
            dst[k] = r;
            for ((out, &lik), vi) in dst[k + 1..m]
                .iter_mut()
                .zip(&src[k + 2..n])
                .zip(&mut v[k + 1..m])
            {
                let updated = (lik + sin * *vi) * inv_cos;
                *vi = cos * *vi - sin * updated;
                *out = updated;
            }
            dst[m] = T::zero();
            self.inv_diagonal[k] = T::one() / r;
        }
        self.cholesky[m].fill(T::zero());
        self.inputs.copy_within(index + 1..n, index);
        self.inputs[m] = [T::zero(); D];
        self.targets.copy_within(index + 1..n, index);
        self.targets[m] = T::zero();
        self.inv_diagonal[m] = T::zero();
        for row in &mut self.by_input {
            row.copy_within(index + 1..n, index);
            row[m] = T::zero();
        }
        self.n = m;
        Ok(())
    }

    /// The index of the stored point most correlated with the raw input `x` (largest
    /// k(x̃_i, x̃)); 0 for an empty model or a NaN query. O(n·dim).
    pub fn most_correlated(&self, x: &SVector<T, D>) -> usize {
        let mut e = [T::zero(); CAP];
        self.unit_kernel(x, Some(&mut e));
        let mut best = 0;
        for (i, &ei) in e[..self.n].iter().enumerate() {
            if ei > e[best] {
                best = i;
            }
        }
        best
    }
}
