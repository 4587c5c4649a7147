//! Exact infeasibility certificates by Newton's method, from the approximate one a Big-M phase
//! one leaves (docs/method.md §5; [`certify_infeasible`]).
//!
//! `d` is infeasible iff some `u` has `h_W(u) = 0 < uᵀd`. The engine's phase-one direction only
//! approaches such a `u` in the limit; this finishes it: the contacts near the boundary of their
//! polar cones are held on it and the remaining artificial columns normalize, and minimum-norm
//! Newton steps solve that small system. The engine calls it a few times as its Big-M gap closes
//! and checks every certificate through the oracle before reporting it.

use nalgebra::{Matrix6, Vector4, Vector6};

use super::newton::KINK;
use crate::model::Wrench;
use crate::oracle::{CurvatureForm, SupportOracle};

/// Scratch space of [`certify_infeasible`], sized for one grasp: how each contact is held.
#[derive(Debug, Clone)]
pub struct Scratch {
    hold: Vec<Hold>,
}

impl Scratch {
    /// Scratch space for a grasp of `contacts` contacts.
    pub fn new(contacts: usize) -> Scratch {
        Scratch {
            hold: vec![Hold::Free; contacts],
        }
    }
}

/// The engine's own target for an infeasibility certificate: `h_W(u) ≤ INFEASIBLE · uᵀd/‖d‖`,
/// a certified lower bound of at least 10¹² ‖d‖. It is five orders of magnitude stricter than the
/// project's stated scale ([`DualBound::proves_infeasible`](crate::oracle::DualBound)), which every
/// reported certificate passes as well: exact certificates have `h_W(u) = 0` to rounding, and
/// the Newton finish gets there in a step or two more.
pub const INFEASIBLE: f64 = 1e-12;

/// A contact whose rim piece at the start is above `−ACTIVE · ‖G_iᵀu‖` is taken to bound the
/// certificate (see [`certify_infeasible`]).
const ACTIVE: f64 = 1e-3;

/// How [`certify_infeasible`] holds a contact on the boundary of its polar cone.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Hold {
    /// Not near its boundary: left free.
    Free,
    /// Its rim piece `r_i(u) = 0`, on this row.
    RimPiece(usize),
    /// Its dual `G_iᵀu = 0` on the components it transmits (normal; tangential with friction;
    /// spin with torsional friction), from this row on.
    Dual(usize, [bool; 4]),
}

/// The force components a contact transmits.
fn transmitted(c: &crate::oracle::ScaledContact) -> [bool; 4] {
    [true, c.mu > 0.0, c.mu > 0.0, c.mu_spin > 0.0]
}

/// Newton's method for an exact infeasibility certificate, from an approximate one.
///
/// `d` is infeasible iff some `u` has `h_W(u) = 0 < uᵀd`, and `h_W(u) = 0` iff every contact's
/// dual `G_iᵀu` lies in the polar of its friction cone: the rim piece `r_i(u)` of docs/method.md
/// §3.5 (`c1 + ρ` for 3a, `(a + μb)/sqrt(1 + μ²)` for 3b, the same zero set) is ≤ 0 for every
/// contact — for either magnitude. A phase-one direction of the simplex (`u0`) approaches such a
/// `u` only in the limit when the polar cone is curved there; this solves for the vertex it
/// approaches instead: the contacts near their boundary at `u0` are held on it (`r_i(u) = 0`),
/// and the artificial columns still in the basis keep their normalization (`uᵀa_k = 1`, one per
/// entry of `normalizers`); a contact at the apex of its polar cone (no tangential dual) is held
/// by its whole dual, `G_iᵀu = 0`, which is how lower-dimensional wrench sets are certified.
/// Minimum-norm Newton steps on that system (at most six equations);
/// the first iterate the oracle accepts — `uᵀd > 0` and `h_W(u) ≤` [`INFEASIBLE`] `· uᵀd/‖d‖` — is
/// returned. `None` when the structure does not fit (a kink, more than six equations, no
/// convergence); the caller carries on without it.
pub fn certify_infeasible<O: SupportOracle + ?Sized>(
    oracle: &O,
    d: &Wrench,
    u0: &Wrench,
    normalizers: &[Wrench],
    max_steps: usize,
    ws: &mut Scratch,
) -> Option<Wrench> {
    let set = oracle.as_wrench_set()?;
    let normal = set.magnitude().is_normal();
    let accepted = |u: &Wrench| {
        let ud = u.dot(d);
        ud > 0.0 && oracle.support_value(u) <= INFEASIBLE * ud / d.norm()
    };
    if accepted(u0) {
        return Some(*u0);
    }
    // A lower-dimensional wrench set (every contact's columns in a proper subspace) is certified
    // by linear algebra alone: u0 projected onto the complement of that span has G_iᵀu = 0 for
    // every contact, so h_W = 0 exactly.
    let mut span = Matrix6::zeros();
    for c in set.contacts() {
        for (k, held) in transmitted(c).into_iter().enumerate() {
            if held {
                let g = c.map.column(k);
                span.ger(1.0, &g, &g, 1.0);
            }
        }
    }
    let eigen = span.symmetric_eigen();
    let largest = eigen.eigenvalues.amax();
    let mut complement = Wrench::zeros();
    for k in 0..6 {
        if eigen.eigenvalues[k] <= 1e-12 * largest {
            let v = eigen.eigenvectors.column(k);
            complement += v * v.dot(u0);
        }
    }
    if complement != Wrench::zeros() && accepted(&complement) {
        return Some(complement);
    }
    // Each contact near its boundary is held on it: by its rim piece where that is smooth, and
    // where it is at the kink of no tangential dual (the apex of the polar cone), by its dual
    // itself, `G_iᵀu = 0` over the components it transmits.
    let mut rows = normalizers.len();
    for (slot, c) in ws.hold.iter_mut().zip(set.contacts()) {
        let dual = c.dual_of(u0);
        let near = -ACTIVE * dual.norm();
        *slot = match c.curvature_form(&dual, normal, KINK, true) {
            CurvatureForm::Smooth { h, .. } if h > near => Hold::RimPiece(rows),
            CurvatureForm::Smooth { .. } => Hold::Free,
            _ if dual[0] < near => Hold::Free,
            _ => Hold::Dual(rows, transmitted(c)),
        };
        rows += match *slot {
            Hold::Free => 0,
            Hold::RimPiece(_) => 1,
            Hold::Dual(_, k) => k.iter().filter(|x| **x).count(),
        };
        if rows > 6 {
            return None;
        }
    }
    if rows == 0 {
        return None;
    }
    let mut u = *u0;
    for _ in 0..max_steps {
        let mut jacobian = Matrix6::zeros();
        let mut residual = Vector6::zeros();
        for (k, a) in normalizers.iter().enumerate() {
            jacobian.set_row(k, &a.transpose());
            residual[k] = u.dot(a) - 1.0;
        }
        for (c, hold) in set.contacts().iter().zip(&ws.hold) {
            match *hold {
                Hold::Free => {}
                Hold::RimPiece(row) => {
                    let dual = c.dual_of(&u);
                    let CurvatureForm::Smooth { h, f, .. } =
                        c.curvature_form(&dual, normal, KINK, true)
                    else {
                        return None;
                    };
                    let gradient = c.map * Vector4::from(f);
                    jacobian.set_row(row, &gradient.transpose());
                    residual[row] = h;
                }
                Hold::Dual(first, components) => {
                    let held = (0..4).filter(|&k| components[k]);
                    for (row, k) in (first..).zip(held) {
                        let column = c.map.column(k);
                        jacobian.set_row(row, &column.transpose());
                        residual[row] = column.dot(&u);
                    }
                }
            }
        }
        // Minimum-norm step: δ = −Jᵀ(JJᵀ)⁻¹F over the rows in use (identity padding elsewhere).
        let mut gram = jacobian * jacobian.transpose();
        for k in rows..6 {
            gram[(k, k)] = 1.0;
        }
        let y = gram.cholesky()?.solve(&residual);
        let step = -(jacobian.transpose() * y);
        if !step.iter().all(|x| x.is_finite()) {
            return None;
        }
        u += step;
        if accepted(&u) {
            return Some(u);
        }
    }
    None
}
