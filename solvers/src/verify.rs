//! Independent checking of any solver's forces: equilibrium, friction cones and σ, recomputed from
//! the forces alone.
//!
//! No solver is trusted on its own word. [`verify`] takes the per-contact forces a solver returned
//! (grasp units) and recomputes, in the scaled wrench coordinates of
//! [`WrenchFrame`](crate::WrenchFrame):
//!
//! * the equilibrium residual `‖Σ_i G_i f_i − d‖ / ‖d‖` (absolute when `d = 0`);
//! * the worst friction-cone violation, in normal-force units and relative to σ (absolute when
//!   σ = 0): for contact i, `max(0, −f1, q_i − f1)` with `q_i = sqrt((f2² + f3²)/μ² + f4²/μ_s²)`,
//!   where a component the contact cannot transmit (tangential force on a frictionless contact,
//!   spin on a hard finger, in scaled units) counts in full instead of being divided by zero;
//! * σ of the forces under the chosen magnitude.

use serde::Serialize;

use crate::model::{ContactForce, Wrench};
use crate::normalize::times_pow2;
use crate::oracle::{SupportOracle, WrenchSet};

/// What [`verify`] recomputed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Verification {
    /// `‖Σ G_i f_i − d‖ / ‖d‖` in scaled coordinates.
    pub residual: f64,
    /// Worst cone violation relative to σ.
    pub cone_violation: f64,
    /// σ of the forces.
    pub sigma: f64,
}

impl Verification {
    /// Whether residual and cone violation are both within `tolerance`.
    pub fn passes(&self, tolerance: f64) -> bool {
        self.residual <= tolerance && self.cone_violation <= tolerance
    }
}

/// Recomputes equilibrium, cone feasibility and σ of `forces` for the wrench `wrench` (grasp
/// units), under the set's grasp and magnitude. A force list of the wrong length is reported as an
/// infinite residual.
pub fn verify(set: &WrenchSet, wrench: &Wrench, forces: &[ContactForce]) -> Verification {
    if forces.len() != set.contacts().len() {
        return Verification {
            residual: f64::INFINITY,
            cone_violation: f64::INFINITY,
            sigma: f64::NAN,
        };
    }
    // Everything divided by a common power of two (exact), in grasp units before the frame
    // change and again after it, so that neither `c × f` nor the squares in the norms below
    // underflow (wrenches below 1e-154) or overflow (above 1e154).
    let exponent = |values: &mut dyn Iterator<Item = f64>| {
        let largest = values.fold(0.0f64, |m, x| m.max(x.abs()));
        if largest > 0.0 && largest.is_finite() {
            largest.log2().floor() as i32
        } else {
            0
        }
    };
    let k1 = exponent(
        &mut forces
            .iter()
            .flat_map(|f| f.components())
            .chain(wrench.iter().copied()),
    );
    let unit_forces: Vec<ContactForce> = forces
        .iter()
        .map(|f| ContactForce {
            normal_force: times_pow2(f.normal_force, -k1),
            tangential: f.tangential.map(|x| times_pow2(x, -k1)),
            spin: times_pow2(f.spin, -k1),
            force: f.force.map(|x| times_pow2(x, -k1)),
        })
        .collect();
    let mut scaled = set.to_scaled_forces(&unit_forces);
    let mut d = set.scale_wrench(&wrench.map(|x| times_pow2(x, -k1)));
    let k2 = exponent(&mut scaled.iter().flatten().chain(d.iter()).copied());
    scaled
        .iter_mut()
        .flatten()
        .for_each(|x| *x = times_pow2(*x, -k2));
    d.iter_mut().for_each(|x| *x = times_pow2(*x, -k2));
    let k = k1 + k2;
    let v = verify_scaled(set, &d, &scaled);
    // The zero cases are absolute, so they carry the common scale back.
    Verification {
        residual: if d.norm() > 0.0 {
            v.residual
        } else {
            times_pow2(v.residual, k)
        },
        cone_violation: if v.sigma > 0.0 {
            v.cone_violation
        } else {
            times_pow2(v.cone_violation, k)
        },
        sigma: times_pow2(v.sigma, k),
    }
}

/// The scaled answer check, the one every solver's certification goes through (the engine's,
/// the hierarchy's, the clarabel backend's, and [`verify`] itself): for scaled per-contact
/// `forces` and the scaled wrench `d`, the residual `‖Σ_i G_i f_i − d‖ / ‖d‖` (absolute when
/// `d = 0`), the worst cone violation relative to σ (absolute when σ = 0) and σ, all recomputed
/// through `oracle`. The caller passes as many forces as the oracle has contacts.
pub fn verify_scaled<O: SupportOracle + ?Sized>(
    oracle: &O,
    d: &Wrench,
    forces: &[[f64; 4]],
) -> Verification {
    let r = (oracle.resultant(forces) - d).norm();
    let dn = d.norm();
    let residual = if dn > 0.0 { r / dn } else { r };
    let sigma = oracle.sigma(forces);
    let worst = oracle.cone_violation(forces);
    let cone_violation = if sigma > 0.0 { worst / sigma } else { worst };
    Verification {
        residual,
        cone_violation,
        sigma,
    }
}

#[cfg(test)]
mod tests {
    use crate::oracle::cone_violation;

    #[test]
    fn violation_of_each_kind_of_contact() {
        assert_eq!(cone_violation(0.5, 0.02, &[1.0, 0.3, 0.0, 0.0]), 0.0);
        assert!((cone_violation(0.5, 0.0, &[1.0, 0.6, 0.0, 0.0]) - 0.2).abs() < 1e-15);
        assert!((cone_violation(0.5, 0.0, &[1.0, 0.0, 0.0, 0.1]) - 0.1).abs() < 1e-15);
        assert!((cone_violation(0.0, 0.0, &[1.0, 0.0, 0.3, 0.0]) - 0.3).abs() < 1e-15);
        assert!((cone_violation(0.5, 0.02, &[-1.0, 0.0, 0.0, 0.0]) - 1.0).abs() < 1e-15);
        // On the boundary exactly: (0.3/0.5)² + (0.016/0.02)² = 0.36 + 0.64 = 1.
        assert!(cone_violation(0.5, 0.02, &[1.0, 0.3, 0.0, 0.016]) < 1e-15);
    }
}
