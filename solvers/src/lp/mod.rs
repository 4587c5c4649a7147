//! The linearized-friction-cone baselines: each contact's unit force set replaced by a polytope,
//! solved as a linear program by clarabel (zero and nonnegative cones only, `P = 0`).
//!
//! This is what most grasping and control libraries ship (GraspIt!: 20 cone edges, Dex-Net: 8,
//! MuJoCo / TSID / Crocoddyl: 4). Use it to measure what the linearization costs in accuracy and
//! time against the exact SOCP ([`crate::socp`]) and the oracle-based methods; it is not the
//! project's method. Two polytopes per contact, with `k` = [`LpSettings::generators`]
//! (docs/method.md §8):
//!
//! * [`LpInner`] (conservative, [`inner`]): `K_i = { f ∈ F_i : ‖f‖ ≤ 1 }` is replaced by
//!   `conv(0, g_i1, …, g_ik)` with `k` points `g_ij ∈ K_i` of unit magnitude. Then
//!
//!   ```text
//!       f_i = Σ_j α_ij g_ij,  α ≥ 0,  Σ_i Σ_j α_ij G_i g_ij = d
//!       sum magnitudes  min Σ_ij α_ij            max magnitudes  min t,  Σ_j α_ij ≤ t
//!   ```
//!
//!   and `‖f_i‖ ≤ Σ_j α_ij` by the triangle inequality, so its forces are feasible and
//!   `σ_inner ≥ σ*`.
//! * [`LpOuter`] (relaxation, [`outer`]): the cone is replaced by `k` tangent half-spaces and, for
//!   the weighted magnitudes (3b), the norm `‖f_i‖ ≤ t_i` by tangent half-spaces `vᵀx_i ≤ t_i` of
//!   the unit ball. The LP's feasible set contains the true one, so `σ_outer ≤ σ*` — but its forces
//!   may leave the true cones by up to the facets' overhang, and [`crate::verify()`] reports it.
//!
//! Generator placement ([`generators`]), in the cone's own round coordinates: write a contact's
//! tangential/spin part as `y = (f2/μ, f3/μ, g4/μ_s')` (scaled spin `g4`, `μ_s' = μ_s/L`; hard
//! fingers drop the last entry); the cone is `‖y‖ ≤ f1`. A set of `k` unit directions `ŷ`
//! ([`unit_directions`]) gives
//!
//! ```text
//!     normal (3a), inner    g = [1, μ ŷ1, μ ŷ2, μ_s' ŷ3]                on the cap f1 = 1
//!     normal (3a), outer    μ f1 − ŷ1 f2 − ŷ2 f3 − ŷ3 (μ/μ_s') g4 ≥ 0      tangent to the cone
//! ```
//!
//! For the weighted norm (3b), in `x = (f1, f2, f3, μ g4/μ_s')` the set `K_i` is the circular cone
//! of half-angle `θ_max = atan μ` cut by the unit ball; the `k` inner generators are points of its
//! unit cap ([`weighted_cap`]); the outer LP keeps the `k` cone facets above and adds the ball's
//! tangent half-spaces at those same `k` cap points. Frictionless contacts are exact in both LPs
//! (`K_i` is a segment).
//!
//! The inner LP is handed to clarabel as its dual, `max uᵀd s.t. (G_i g_ij)ᵀu ≤ 1` (sum) or
//! `≤ s_i, Σ s_i ≤ 1` (max), over `6 (+ m)` variables: the `α` are its multipliers. That halves
//! the KKT system against the primal form (one variable and one nonnegativity row per generator);
//! each wrench then replaces the objective's six entries (`update_q`). The outer LP is solved as
//! written, each wrench replacing its six equality right-hand sides (`update_b`). Both are built
//! once in [`ForceDistributor::prepare`](crate::ForceDistributor::prepare), presolve off, on the
//! shared clarabel backend.
//!
//! As for the SOCP, each wrench is solved as the unit wrench `d̂ = d/‖d‖` and scaled back (a zero
//! wrench is answered with zero forces without a solve), and the status is what the solver checks
//! itself, with the exact oracle, from the answer alone ([`DualBound`](crate::DualBound) for every
//! dual direction). The stated accuracy is [`LpSettings::accuracy`], `100 τ` for the same reasons
//! ([`crate::socp`]).
//!
//! * Upper bound (inner only). After the solve, negative round-off in `α` is clipped to 0, so every
//!   force is an exact non-negative combination of points of `K_i`. clarabel leaves an equilibrium
//!   residual `r = d − Σ G_i f_i` of its tolerance *relative to the size of the terms* `Σ α_ij
//!   ‖G_i g_ij‖`, not to `‖d‖`, because generators cancel each other. So `r` is cancelled with the
//!   inner LP's own answers for the twelve wrenches `±e_k`, solved once in `prepare`:
//!   `α ← α + Σ_k |r_k| α(sign(r_k) e_k)`. The forces stay non-negative combinations of
//!   generators, now balance `d` to second order, and `σ(f)` is reported as a certified
//!   `upper_bound`. When an axis wrench the residual needs is itself out of the inner polytope's
//!   reach (a grasp that is not force closure, or too few generators), the residual is left in
//!   place and no upper bound is claimed.
//! * Lower bound (both). Each LP's dual gives a direction `u`: the inner dual form's variables, the
//!   outer LP's equality multipliers `u = −z_eq`. For *any* `u`, `uᵀd / h_W(u)` with the exact
//!   support function ([`crate::oracle`]) bounds σ* from below, so one oracle call turns either
//!   dual into a certified `lower_bound`. For the outer LP it is at least `σ_outer` (since
//!   `h_W ≤ h_{W_outer}`, up to the LP's tolerance), for the inner LP at most `σ_inner`.
//! * Statuses, both (docs/method.md §2.6): judged against σ* itself, not the LP's own optimum.
//!   Feasible forces (the inner LP's always, the outer LP's when they happen to lie in the true
//!   cones) with `σ(f)` and the certified lower bound within the accuracy are `solved`; further
//!   apart, `approximate` (the inner LP's usual answer: the linearization error is far above
//!   `100 τ`). Outer forces outside the cones are `relaxed`: `sigma` is then the certified lower
//!   bound, at least the LP's own value, with no upper bound.
//! * Otherwise `reduced-accuracy` when the forces balance `d̂` within 1e-6, `iteration-limit` at
//!   the limit, `numerical-failure` else.
//! * Infeasibility. A wrench is reported [`Status::Infeasible`](crate::Status::Infeasible) only
//!   when a Farkas direction passes [`DualBound::proves_infeasible`](crate::DualBound) on the true
//!   set. For the outer LP that is its own (the relaxation out of reach implies the true problem
//!   out of reach, but only the checked direction makes it a certificate). The inner polytope can
//!   miss wrenches the cones reach, and any direction separating `d` from the inner polytope will
//!   do for clarabel — most do not separate it from `W`. So when the inner LP's own direction
//!   proves nothing, the outer LP of the same grasp (built in `prepare`) settles the miss: if the
//!   relaxation cannot reach `d` either, its checked direction proves `d` infeasible; otherwise the
//!   miss is [`Status::NumericalFailure`](crate::Status::NumericalFailure) with the better of the
//!   two certified lower bounds, never `infeasible`.
//!
//! `sigma` is `σ(f)` of the returned forces for the inner LP; for the outer one, the certified
//! lower bound when `relaxed`, else `σ(f)` with the true magnitudes; never negative.
//!
//! Accuracy against σ* and time against the SOCP by `k` are measured in
//! `results/2026-12-13-baselines/` (`lp-*.txt`) and, with the design measurements that chose the
//! dual form and the generator placement, in `results/2026-12-13-clarabel-certificates/`. Soft
//! fingers converge like `1/k` (directions on a sphere), hard ones like `1/k²` (on a circle); the
//! inner LP's `prepare` costs twelve extra solves (the axis answers).
//!
//! ```
//! use grasp_solvers::{Contact, ForceDistributor, Grasp, LpInner, LpOuter, Magnitude, PreparedGrasp,
//!     Wrench};
//!
//! let grasp = Grasp::new(vec![
//!     Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02)?,
//!     Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.02)?,
//! ])?;
//! let lift = Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0); // σ* = 2 under normal-sum
//! let inner = LpInner::default().prepare(&grasp, Magnitude::NormalSum)?.solve(&lift)?;
//! let outer = LpOuter::default().prepare(&grasp, Magnitude::NormalSum)?.solve(&lift)?;
//! assert!(outer.sigma.unwrap() <= 2.0 + 1e-7 && inner.sigma.unwrap() >= 2.0 - 1e-7);
//! // The inner forces are feasible, so σ(f) is a certified upper bound.
//! assert_eq!(inner.upper_bound, inner.sigma);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use clarabel::solver::DefaultSettings;
use serde::{Deserialize, Serialize};

use crate::clarabel_backend;
use crate::solution::SolverError;

pub mod generators;
pub mod inner;
pub mod outer;

pub use generators::{unit_directions, weighted_cap};
pub use inner::{LpInner, LpInnerPrepared};
pub use outer::{LpOuter, LpOuterPrepared};

/// Settings of both linearized-cone LPs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LpSettings {
    /// Generators (inner) or cone facets (outer) per contact, `k`.
    pub generators: usize,
    /// clarabel's gap and feasibility tolerances (absolute and relative).
    pub tolerance: f64,
    /// Interior-point iteration limit.
    pub max_iterations: u32,
}

impl Default for LpSettings {
    fn default() -> Self {
        LpSettings {
            generators: 16,
            tolerance: 1e-8,
            max_iterations: 200,
        }
    }
}

impl LpSettings {
    /// The fewest generators per contact: four unit directions are the fewest that positively span
    /// a soft finger's 3-D tangential/spin space, without which the outer cone is unbounded.
    pub const MIN_GENERATORS: usize = 4;
    /// The most generators per contact accepted (a guard against typos, not a solver limit).
    pub const MAX_GENERATORS: usize = 4096;

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), SolverError> {
        if !(Self::MIN_GENERATORS..=Self::MAX_GENERATORS).contains(&self.generators) {
            return Err(SolverError::InvalidSettings(format!(
                "lp generators must be in {}..={} (at least {} directions are needed to positively \
                 span a soft finger's tangential/spin space), got {}",
                Self::MIN_GENERATORS,
                Self::MAX_GENERATORS,
                Self::MIN_GENERATORS,
                self.generators
            )));
        }
        clarabel_backend::check_settings("lp", self.tolerance, self.max_iterations)
    }

    fn clarabel(&self) -> DefaultSettings<f64> {
        clarabel_backend::settings(self.tolerance, self.max_iterations)
    }

    /// The relative accuracy a `solved` answer is certified to (see the module docs):
    /// [`ACCURACY_PER_TOLERANCE`](crate::SocpSettings::ACCURACY_PER_TOLERANCE) × tolerance.
    pub fn accuracy(&self) -> f64 {
        clarabel_backend::ACCURACY_PER_TOLERANCE * self.tolerance
    }
}

/// Relative equilibrium residual up to which forces whose certificate falls short of the stated
/// accuracy are still reported as `reduced-accuracy` rather than `numerical-failure`.
const USABLE: f64 = 1e-6;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_validated() {
        assert!(LpSettings::default().validate().is_ok());
        let few = LpSettings {
            generators: 3,
            ..Default::default()
        };
        let err = few.validate().unwrap_err().to_string();
        assert!(err.contains("positively"), "{err}");
        let bad = LpSettings {
            tolerance: 0.0,
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        let parsed: LpSettings = serde_json::from_str(r#"{"generators": 32}"#).unwrap();
        assert_eq!(parsed.generators, 32);
        assert_eq!(parsed.tolerance, LpSettings::default().tolerance);
        assert!(serde_json::from_str::<LpSettings>(r#"{"facets": 32}"#).is_err());
    }
}
