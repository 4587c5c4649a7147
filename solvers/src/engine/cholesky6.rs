//! A Cholesky factorization written out for symmetric matrices of at most 6×6, the sizes of the
//! Newton polish's KKT system (see [`Cholesky6`]).

/// The Cholesky factor `L` (`A = LLᵀ`) of a symmetric matrix of at most 6×6, given by its lower
/// triangle, written out for these sizes: the Newton step factors two small matrices per
/// iteration, and generic decompositions spend most of a step's time on loop control. The full
/// 6×6 case has constant bounds throughout, so it unrolls.
pub(crate) struct Cholesky6 {
    /// Row-major lower triangle, with the reciprocals of its diagonal on the diagonal (the
    /// solves multiply instead of dividing).
    l: [[f64; 6]; 6],
}

impl Cholesky6 {
    /// `None` unless the 6×6 matrix (lower triangle `a[i][j]`, `j ≤ i`) is positive definite.
    /// The full-size case of [`Cholesky6::factor_leading`], for the tests (the polish factors
    /// packed triangles, [`Cholesky6::factor_packed`]).
    #[cfg(test)]
    pub(crate) fn factor(a: &[[f64; 6]; 6]) -> Option<Cholesky6> {
        Self::factor_leading(a, 6)
    }

    /// As [`Cholesky6::factor`], from a packed lower triangle (row-major, entry `(i, j ≤ i)` at
    /// `i(i+1)/2 + j`).
    #[inline]
    pub(crate) fn factor_packed(a: &[f64; 21]) -> Option<Cholesky6> {
        Self::factor_with::<6>(|i, j| a[i * (i + 1) / 2 + j])
    }

    /// As [`Cholesky6::factor`], for the leading `n × n` block.
    #[inline]
    pub(crate) fn factor_leading(a: &[[f64; 6]; 6], n: usize) -> Option<Cholesky6> {
        let at = |i: usize, j: usize| a[i][j];
        match n {
            1 => Self::factor_with::<1>(at),
            2 => Self::factor_with::<2>(at),
            3 => Self::factor_with::<3>(at),
            4 => Self::factor_with::<4>(at),
            5 => Self::factor_with::<5>(at),
            6 => Self::factor_with::<6>(at),
            _ => None,
        }
    }

    /// The factor of the leading `N × N` block of the matrix whose lower triangle `at(i, j ≤ i)`
    /// gives, column by column, each column a separate instance so that every loop has constant
    /// bounds and unrolls (the compiler does not unroll the triangular loop nest by itself).
    #[inline(always)]
    fn factor_with<const N: usize>(at: impl Fn(usize, usize) -> f64 + Copy) -> Option<Cholesky6> {
        let mut l = [[0.0; 6]; 6];
        let done = Self::column::<N, 0>(at, &mut l)
            && Self::column::<N, 1>(at, &mut l)
            && Self::column::<N, 2>(at, &mut l)
            && Self::column::<N, 3>(at, &mut l)
            && Self::column::<N, 4>(at, &mut l)
            && Self::column::<N, 5>(at, &mut l);
        done.then_some(Cholesky6 { l })
    }

    /// Column `J` of the factor of an `N × N` block (nothing when `J ≥ N`); false when the
    /// block is not positive definite.
    #[inline(always)]
    fn column<const N: usize, const J: usize>(
        at: impl Fn(usize, usize) -> f64,
        l: &mut [[f64; 6]; 6],
    ) -> bool {
        if J >= N {
            return true;
        }
        let mut d = at(J, J);
        for k in 0..J {
            d -= l[J][k] * l[J][k];
        }
        if !(d > 0.0) {
            return false;
        }
        let inv = 1.0 / d.sqrt();
        l[J][J] = inv;
        for i in J + 1..N {
            let mut s = at(i, J);
            for k in 0..J {
                s -= l[i][k] * l[J][k];
            }
            l[i][J] = s * inv;
        }
        true
    }

    /// `b ← L⁻¹ b`.
    #[inline]
    pub(crate) fn forward(&self, b: &mut [f64; 6]) {
        let l = &self.l;
        for i in 0..6 {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * b[k];
            }
            b[i] = s * l[i][i];
        }
    }

    /// `b ← L⁻ᵀ b`.
    #[inline]
    pub(crate) fn backward(&self, b: &mut [f64; 6]) {
        let l = &self.l;
        for i in (0..6).rev() {
            let mut s = b[i];
            for k in i + 1..6 {
                s -= l[k][i] * b[k];
            }
            b[i] = s * l[i][i];
        }
    }

    /// `b ← A⁻¹ b` on the first `n` entries, for a factor of the leading `n × n` block.
    #[inline]
    pub(crate) fn solve_leading(&self, b: &mut [f64; 6], n: usize) {
        let l = &self.l;
        for i in 0..n {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * b[k];
            }
            b[i] = s * l[i][i];
        }
        for i in (0..n).rev() {
            let mut s = b[i];
            for k in i + 1..n {
                s -= l[k][i] * b[k];
            }
            b[i] = s * l[i][i];
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix6, Vector6};

    use super::*;

    fn lower(a: &Matrix6<f64>) -> [[f64; 6]; 6] {
        std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)]))
    }

    #[test]
    fn the_written_out_cholesky_solves_like_nalgebras() {
        let m = Matrix6::from_fn(|r, c| {
            ((r * 7 + c * 3) % 5) as f64 - 2.0 + if r == c { 9.0 } else { 0.0 }
        });
        let a = m * m.transpose();
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, -1.0, 0.25);
        let mut x: [f64; 6] = b.into();
        let l = Cholesky6::factor(&lower(&a)).unwrap();
        l.forward(&mut x);
        l.backward(&mut x);
        let reference = a.cholesky().unwrap().solve(&b);
        for k in 0..6 {
            assert!((x[k] - reference[k]).abs() <= 1e-12 * reference.amax());
        }
        // The packed triangle factors to the same solution.
        let mut packed = [0.0; 21];
        let mut k = 0;
        for i in 0..6 {
            for j in 0..=i {
                packed[k] = a[(i, j)];
                k += 1;
            }
        }
        let mut x: [f64; 6] = b.into();
        let l = Cholesky6::factor_packed(&packed).unwrap();
        l.forward(&mut x);
        l.backward(&mut x);
        for k in 0..6 {
            assert!((x[k] - reference[k]).abs() <= 1e-12 * reference.amax());
        }
        // A leading block, as the Schur complement of fewer multipliers uses it.
        let block = a.fixed_view::<3, 3>(0, 0).into_owned();
        let mut y = [1.0, 2.0, 3.0, 0.0, 0.0, 0.0];
        Cholesky6::factor_leading(&lower(&a), 3)
            .unwrap()
            .solve_leading(&mut y, 3);
        let reference = block
            .cholesky()
            .unwrap()
            .solve(&nalgebra::Vector3::new(1.0, 2.0, 3.0));
        for k in 0..3 {
            assert!((y[k] - reference[k]).abs() <= 1e-12 * reference.amax());
        }
        // Not positive definite: refused, as nalgebra refuses it.
        let mut bad = a;
        bad[(2, 2)] = -1.0;
        assert!(Cholesky6::factor(&lower(&bad)).is_none());
        packed[5] = -1.0; // entry (2, 2)
        assert!(Cholesky6::factor_packed(&packed).is_none());
        assert!(Cholesky6::factor_leading(&lower(&bad), 3).is_none());
    }

    /// Every leading size (each its own unrolled instance) solves its block as nalgebra's LU
    /// does, and a block that is not positive definite in its last column is refused.
    #[test]
    fn every_leading_block_solves_like_nalgebra() {
        let m = Matrix6::from_fn(|r, c| {
            ((r * 5 + c * 2) % 7) as f64 - 3.0 + if r == c { 8.0 } else { 0.0 }
        });
        let a = m * m.transpose();
        for n in 1..=6 {
            let block = a.view((0, 0), (n, n)).into_owned();
            let rhs = nalgebra::DVector::from_fn(n, |i, _| 1.0 - 0.7 * i as f64);
            let reference = block.clone().lu().solve(&rhs).unwrap();
            let mut x = [0.0; 6];
            x[..n].copy_from_slice(rhs.as_slice());
            Cholesky6::factor_leading(&lower(&a), n)
                .unwrap()
                .solve_leading(&mut x, n);
            for k in 0..n {
                assert!(
                    (x[k] - reference[k]).abs() <= 1e-12 * reference.amax(),
                    "n = {n}"
                );
            }
            let mut bad = a;
            bad[(n - 1, n - 1)] = -1.0;
            assert!(
                Cholesky6::factor_leading(&lower(&bad), n).is_none(),
                "n = {n}"
            );
        }
        assert!(Cholesky6::factor_leading(&lower(&a), 7).is_none());
    }
}
