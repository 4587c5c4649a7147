//! The pivot loop's 6×6 kernels written out on plain arrays: `B x`, the equilibrium residual
//! `‖B λ − d‖`, the eta update of `B⁻¹`, the dual update, and the sums and maxima the ratio test
//! needs.
//!
//! Each one performs nalgebra's own floating-point operations in nalgebra's order, so the results
//! are the same bit for bit (the tests below compare them with the plain nalgebra formulas on
//! random and ill-conditioned matrices): the engine's iterates, and with them every answer, do
//! not depend on which is used. What they shed is the generic code around the arithmetic
//! (temporaries, views, iterator adapters), which in the pivot loop cost more than the
//! arithmetic; written on fixed-size arrays the loops vectorize.
//!
//! * `B x` (nalgebra's gemv): `y_i = b_i0 x_0`, then `y_i = b_ij x_j + y_i` for `j = 1 … 5`.
//! * A norm or a dot product: `0 + a_0 b_0 + a_1 b_1 + …`, left to right.
//! * The eta update (nalgebra's `ger`): `B⁻¹_ij ← (−ρ_j/α_r) (α_i − δ_ir) + B⁻¹_ij`, ρ the old
//!   row r.

use nalgebra::{Matrix6, Vector6};

/// Column-major entries of a 6×6 matrix (`a[j][i]` is row i of column j).
#[inline(always)]
fn columns(a: &Matrix6<f64>) -> &[[f64; 6]; 6] {
    &a.data.0
}

/// `B x`, summed as nalgebra's gemv sums it.
#[inline(always)]
pub(super) fn mul(b: &Matrix6<f64>, x: &Vector6<f64>) -> Vector6<f64> {
    let b = columns(b);
    let x = &x.data.0[0];
    let mut y = [0.0; 6];
    for i in 0..6 {
        y[i] = b[0][i] * x[0];
    }
    for j in 1..6 {
        let xj = x[j];
        for i in 0..6 {
            y[i] = b[j][i] * xj + y[i];
        }
    }
    Vector6::from(y)
}

/// `aᵀb`, summed left to right from zero as nalgebra's `dot` sums six entries.
#[inline]
pub(super) fn dot(a: &Vector6<f64>, b: &Vector6<f64>) -> f64 {
    let (a, b) = (&a.data.0[0], &b.data.0[0]);
    let mut s = 0.0;
    for k in 0..6 {
        s += a[k] * b[k];
    }
    s
}

/// `Σ |v_k|`, left to right from zero (nalgebra's `v.abs().sum()`).
#[inline]
pub(super) fn abs_sum(v: &Vector6<f64>) -> f64 {
    let mut s = 0.0;
    for x in &v.data.0[0] {
        s += x.abs();
    }
    s
}

/// `max |v_k|` (nalgebra's `amax` for every vector without NaNs; a NaN entry may or may not be
/// skipped, where nalgebra's `f64::max` always skips it).
#[inline]
pub(super) fn amax(v: &Vector6<f64>) -> f64 {
    let v = &v.data.0[0];
    let mut m = v[0].abs();
    for x in &v[1..] {
        let a = x.abs();
        if a > m {
            m = a;
        }
    }
    m
}

/// The equilibrium residual `‖B λ − d‖` (nalgebra's `(b * lambda - d).norm()`).
#[inline]
pub(super) fn residual_norm(b: &Matrix6<f64>, lambda: &Vector6<f64>, d: &Vector6<f64>) -> f64 {
    let y = mul(b, lambda);
    let (y, d) = (&y.data.0[0], &d.data.0[0]);
    let mut s = 0.0;
    for k in 0..6 {
        let r = y[k] - d[k];
        s += r * r;
    }
    s.sqrt()
}

/// Row `r` of `B⁻¹` (ρ_r).
#[inline]
pub(super) fn row(a: &Matrix6<f64>, r: usize) -> Vector6<f64> {
    let a = columns(a);
    Vector6::from(std::array::from_fn(|j| a[j][r]))
}

/// The eta update of `B⁻¹` when column `r` is replaced by a point with `α = B⁻¹s`:
/// `B'⁻¹ = B⁻¹ − (α − e_r) ρ_rᵀ/α_r` (ρ_r: row r of `B⁻¹`), which divides row r by α_r and
/// eliminates α from the others, as one branch-free rank-one update.
#[inline]
pub(super) fn eta_update(binv: &mut Matrix6<f64>, r: usize, alpha: &Vector6<f64>) {
    let rho = row(binv, r).data.0[0];
    let mut shift = alpha.data.0[0];
    shift[r] -= 1.0;
    let scale = -1.0 / alpha[r];
    let b = &mut binv.data.0;
    for j in 0..6 {
        let a = scale * rho[j];
        for i in 0..6 {
            b[j][i] = a * shift[i] + b[j][i];
        }
    }
}

/// The dual after the pivot on row `r`: `u' = u + ((1 − uᵀs)/α_r) ρ_r` (ρ_r the row of `B⁻¹`
/// before the update), which keeps `u'ᵀb_j = c_j` for the staying columns and makes `u'ᵀs = 1`.
#[inline]
pub(super) fn update_dual(
    u: &mut Vector6<f64>,
    rho: &Vector6<f64>,
    s: &Vector6<f64>,
    alpha_r: f64,
) {
    let t = (1.0 - dot(u, s)) / alpha_r;
    let (u, rho) = (&mut u.data.0[0], &rho.data.0[0]);
    for k in 0..6 {
        u[k] += rho[k] * t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Random matrices and vectors over many scales, and ill-conditioned ones: nearly parallel
    /// columns (condition numbers up to ~1e12), entries spread over 30 orders of magnitude,
    /// zero and negative-zero entries.
    fn draws() -> Vec<(Matrix6<f64>, Vector6<f64>, Vector6<f64>)> {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let mut out = vec![];
        for k in 0..600 {
            let scale = 10f64.powi(rng.random_range(-15..=15));
            let mut a = Matrix6::from_fn(|_, _| rng.random_range(-1.0..1.0) * scale);
            match k % 4 {
                1 => {
                    // Two nearly parallel columns.
                    let eps = 10f64.powi(-rng.random_range(3..12));
                    let c0 = a.column(0).into_owned();
                    let noise = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0) * scale);
                    a.set_column(1, &(c0 + noise * eps));
                }
                2 => {
                    // Entries over 30 orders of magnitude.
                    a = a.map(|x| x * 10f64.powi(rng.random_range(-15..=15)));
                }
                3 => {
                    // Exact zeros of both signs, as artificial columns and support points have.
                    for i in 0..6 {
                        for j in 0..6 {
                            if rng.random_range(0..3) == 0 {
                                a[(i, j)] = if rng.random_range(0..2) == 0 {
                                    0.0
                                } else {
                                    -0.0
                                };
                            }
                        }
                    }
                }
                _ => {}
            }
            let x = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0) * scale);
            let y = Vector6::from_fn(|_, _| rng.random_range(-2.0..2.0));
            out.push((a, x, y));
        }
        out
    }

    #[test]
    fn products_sums_and_norms_are_nalgebras_bit_for_bit() {
        for (a, x, y) in draws() {
            assert_eq!(bits(mul(&a, &x).as_slice()), bits((a * x).as_slice()));
            assert_eq!(dot(&x, &y).to_bits(), x.dot(&y).to_bits());
            assert_eq!(abs_sum(&x).to_bits(), x.abs().sum().to_bits());
            assert_eq!(amax(&x).to_bits(), x.amax().to_bits());
            assert_eq!(
                residual_norm(&a, &x, &y).to_bits(),
                (a * x - y).norm().to_bits()
            );
            for r in 0..6 {
                let nalgebra_row: Vector6<f64> = a.row(r).transpose();
                assert_eq!(bits(row(&a, r).as_slice()), bits(nalgebra_row.as_slice()));
            }
        }
    }

    #[test]
    fn eta_and_dual_updates_are_nalgebras_bit_for_bit() {
        for (k, (a, x, s)) in draws().into_iter().enumerate() {
            let r = k % 6;
            // α = B⁻¹s for the inverse of a (any invertible-looking matrix serves: the update is
            // an algebraic identity, compared operation for operation).
            let alpha = mul(&a, &s);
            if alpha[r] == 0.0 {
                continue;
            }
            let mut fast = a;
            eta_update(&mut fast, r, &alpha);
            let mut plain = a;
            {
                let rho: Vector6<f64> = plain.row(r).transpose();
                let mut shift = alpha;
                shift[r] -= 1.0;
                plain.ger(-1.0 / alpha[r], &shift, &rho, 1.0);
            }
            assert_eq!(bits(fast.as_slice()), bits(plain.as_slice()), "draw {k}");
            let rho: Vector6<f64> = a.row(r).transpose();
            let mut u_fast = x;
            update_dual(&mut u_fast, &rho, &s, alpha[r]);
            let mut u_plain = x;
            u_plain += rho * ((1.0 - u_plain.dot(&s)) / alpha[r]);
            assert_eq!(
                bits(u_fast.as_slice()),
                bits(u_plain.as_slice()),
                "draw {k}"
            );
        }
    }

    #[test]
    fn the_eta_update_inverts_on_an_ill_conditioned_chain() {
        // A basis whose columns turn nearly dependent, replaced one by one: the updated inverse
        // stays an inverse to the accuracy the worst condition number on the way allows (eta
        // updates carry an error made in an ill-conditioned basis forward, which is why the
        // engine refactorizes when the weights' residual grows).
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut b = Matrix6::<f64>::identity() * 2.0;
        let mut binv = b.try_inverse().unwrap();
        let mut worst: f64 = 1.0;
        for step in 0..30 {
            let r = step % 6;
            let other = b.column((r + 1) % 6).into_owned();
            let eps = 10f64.powi(-(step as i32 % 8));
            let s = other + Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0)) * eps;
            let alpha = mul(&binv, &s);
            eta_update(&mut binv, r, &alpha);
            b.set_column(r, &s);
            let fresh = b.try_inverse().unwrap();
            worst = worst.max(b.norm() * fresh.norm());
            let err = (binv - fresh).amax() / fresh.amax();
            assert!(
                err < 1e-13 * worst,
                "step {step}: error {err:e}, worst cond {worst:e}"
            );
        }
    }
}
