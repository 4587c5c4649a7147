//! The reference solver: the minimum-force problem as a second-order cone program, by clarabel.
//!
//! Use it as the project's reference answer (at tight tolerance) and as the general-purpose
//! baseline the seed paper compares against; it knows nothing of the wrench set's geometry.
//! Formulation (docs/method.md §8), in clarabel's form `min qᵀx s.t. Ax + s = b, s ∈ K`, over the
//! scaled force components `x = (f_1, …, f_m[, t…])`:
//!
//! ```text
//!     normal-sum    min Σ f_i1   Σ G_i f_i = d,  (μ f_i1, f_i2, f_i3, μ f_i4/μ_si) ∈ SOC(4)
//!     normal-max    min t        same, and t − f_i1 ≥ 0
//!     weighted-sum  min Σ t_i    same, and (t_i, f_i1, f_i2, f_i3, μ_i f_i4/μ_si) ∈ SOC(5)
//!     weighted-max  min t        same, with one t for all i
//! ```
//!
//! (the friction cone is multiplied through by μ, which leaves it unchanged and keeps its rows
//! well scaled). Components a contact cannot transmit — spin for a hard finger, tangential force
//! for a frictionless contact — are fixed to zero by rows of the zero cone and dropped from the
//! cones, so no coefficient is ever divided by zero; a frictionless contact's cone is `f1 ≥ 0`.
//!
//! The problem structure (on the shared clarabel backend) is built once in
//! [`ForceDistributor::prepare`]; each wrench only replaces the six equality right-hand sides
//! (`update_b`, presolve off) and re-solves. clarabel has no warm start, so every solve is a cold
//! interior-point run.
//!
//! **The unit wrench.** clarabel's stopping tests are not scale-invariant: its absolute gap
//! tolerance, and residuals normalized by `max(1, ‖b‖ + ‖x‖ + ‖s‖)`, mean something else for a
//! wrench of norm 1e8 (a torque given about a far origin) than for one of norm 1. σ* is positively
//! homogeneous, so the solver hands clarabel `d̂ = d/‖d‖` and scales forces and bounds back by
//! `‖d‖`. A zero wrench is answered with zero forces (σ = 0 exactly) without a solve.
//!
//! **Statuses from certificates.** clarabel's status is read as a claim; the status reported is
//! what the solver checks itself, with the exact support oracle, from the answer alone:
//!
//! * The multipliers of the equilibrium rows give a direction `u = −z_eq`, and one oracle call
//!   turns it into what it certifies ([`DualBound`](crate::DualBound)): a lower bound `uᵀd / h_W(u)` on σ* for any
//!   answer, or a proof of infeasibility.
//! * `solved` — σ(f) of the returned forces and that certified lower bound agree within the
//!   stated accuracy `a =` [`SocpSettings::accuracy`], and the forces balance `d̂` and lie in the
//!   cones within `a` (residual and cone violation as [`crate::verify()`] measures them). Since the
//!   lower bound is a bound, σ ≤ σ*/(1 − a) is then certified; σ may sit below σ* by what the
//!   residual and cone violation buy. This holds whatever clarabel claimed (an iterate stopped by
//!   the iteration limit or by insufficient progress that passes is `solved`).
//! * `reduced-accuracy` — clarabel claimed an optimum (or stalled) but the check fails; the forces
//!   still balance and lie in the cones within 1e-6, and σ and the lower bound say how far apart
//!   they are. `iteration-limit` — the limit, with both numbers. `numerical-failure` — anything
//!   else, including an unboundedness claim (the objective is bounded below by 0).
//! * `infeasible` — only when clarabel claims primal infeasibility *and* its Farkas direction
//!   passes [`DualBound::proves_infeasible`](crate::DualBound::proves_infeasible); otherwise `numerical-failure`, with the lower bound
//!   the direction still certifies.
//!
//! There is no upper bound: the interior-point forces are feasible only to the accuracy.
//!
//! **Why the accuracy is [`SocpSettings::ACCURACY_PER_TOLERANCE`] (100) × the tolerance τ.**
//! clarabel stops when its relative primal–dual gap, its primal residual and its dual residual are
//! each below τ. To first order the disagreement `σ(f) − uᵀd̂/h_W(u)` is the sum of three terms,
//! one per test: the gap `qᵀx − (−bᵀz)` itself (the dual objective is `−bᵀz = uᵀd̂`); the excess
//! `h_W(u) − 1`, because each contact's block of the dual constraints reads
//! `G_iᵀu = q_i − M_iᵀz_i − r_i` with `z_i` in the (self-dual) cone and `r_i` the dual residual, so
//! that `h_{K_i}(G_iᵀu) ≤ 1 + ‖r_i‖ · max_{f ∈ K_i} ‖f‖` and the unit force sets have radius
//! `sqrt(1 + μ² + μ_s'²)`, of order 1 in scaled coordinates; and `σ(f) − qᵀx`, the epigraph rows'
//! primal residual, summed over the contacts for the sum magnitudes. Each residual is τ times
//! clarabel's normalizer, which for the unit wrench is of the order of σ̂ = σ*/‖d‖ and of the
//! number of contacts. So the disagreement is a few τ when σ̂ and the number of contacts are
//! moderate, and grows with them; 100τ leaves more than an order of magnitude of margin over what
//! the project's random and ill-conditioned grasps show, and since no a-priori bound holds in
//! general, the accuracy is checked on every answer rather than assumed. The disagreement measured
//! on the project's random and ill-conditioned sets is in `results/2026-12-13-clarabel-certificates/`.

use clarabel::solver::DefaultSettings;
use serde::{Deserialize, Serialize};

use crate::clarabel_backend::{
    self, Accuracy, Clarabel, ClarabelClaim, Layout, Problem, UnitSolve, solve_scaled,
};
use crate::model::{Grasp, Magnitude, Wrench};
use crate::oracle::WrenchSet;
use crate::solution::{Solution, SolverError, Status};
use crate::solver::{ForceDistributor, PreparedGrasp};

/// Settings of the SOCP solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SocpSettings {
    /// clarabel's gap and feasibility tolerances (absolute and relative).
    pub tolerance: f64,
    /// Interior-point iteration limit.
    pub max_iterations: u32,
}

impl Default for SocpSettings {
    fn default() -> Self {
        SocpSettings {
            tolerance: 1e-8,
            max_iterations: 200,
        }
    }
}

impl SocpSettings {
    /// The tolerance the project uses for reference answers.
    pub const REFERENCE_TOLERANCE: f64 = 1e-10;

    /// Settings for a reference answer: tolerance 1e-10.
    pub fn reference() -> Self {
        SocpSettings {
            tolerance: Self::REFERENCE_TOLERANCE,
            ..Default::default()
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), SolverError> {
        clarabel_backend::check_settings("socp", self.tolerance, self.max_iterations)
    }

    fn clarabel(&self) -> DefaultSettings<f64> {
        clarabel_backend::settings(self.tolerance, self.max_iterations)
    }

    /// How much looser than clarabel's tolerance a `solved` answer is certified: see the module
    /// docs for why.
    pub const ACCURACY_PER_TOLERANCE: f64 = clarabel_backend::ACCURACY_PER_TOLERANCE;

    /// The relative accuracy a `solved` answer is certified to: `ACCURACY_PER_TOLERANCE ×
    /// tolerance` for σ against its certified lower bound, the equilibrium residual and the cone
    /// violation.
    pub fn accuracy(&self) -> f64 {
        Self::ACCURACY_PER_TOLERANCE * self.tolerance
    }
}

/// The SOCP solver (clarabel).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Socp {
    /// Its settings.
    pub settings: SocpSettings,
}

impl Socp {
    /// An SOCP solver with the given settings.
    pub fn new(settings: SocpSettings) -> Socp {
        Socp { settings }
    }
}

/// A grasp prepared for the SOCP: the clarabel problem with everything but the wrench.
pub struct SocpPrepared {
    set: WrenchSet,
    layout: Layout,
    solver: Clarabel,
    /// [`SocpSettings::accuracy`].
    accuracy: f64,
}

impl ForceDistributor for Socp {
    type Prepared = SocpPrepared;

    fn prepare(&self, grasp: &Grasp, magnitude: Magnitude) -> Result<SocpPrepared, SolverError> {
        self.settings.validate()?;
        let set = WrenchSet::new(grasp, magnitude);
        let layout = Layout::new(&set);
        let solver = build_problem(&set, &layout).into_solver(self.settings.clarabel())?;
        Ok(SocpPrepared {
            set,
            layout,
            solver,
            accuracy: self.settings.accuracy(),
        })
    }
}

impl PreparedGrasp for SocpPrepared {
    fn wrench_set(&self) -> &WrenchSet {
        &self.set
    }

    fn solve_into(&mut self, wrench: &Wrench, out: &mut Solution) -> Result<(), SolverError> {
        solve_scaled(self, wrench, out)
    }
}

impl SocpPrepared {
    /// The relative accuracy a `solved` answer of this solver is certified to.
    pub fn accuracy(&self) -> f64 {
        self.accuracy
    }
}

impl UnitSolve for SocpPrepared {
    fn accuracy(&self) -> f64 {
        self.accuracy
    }

    /// One clarabel solve for the unit wrench `unit = d/‖d‖` (scaled), its answer scaled back by
    /// `scale = ‖d‖` and judged by its certificates (see the module docs).
    fn solve_unit(
        &mut self,
        unit: &Wrench,
        scale: f64,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        // The equilibrium rows' multipliers: a dual point on success, a Farkas direction on a
        // primal-infeasibility claim; either way one oracle call says what it certifies.
        let Some((claim, lower)) = self.solver.solve_certified(&self.set, unit, scale, out)? else {
            return Ok(());
        };
        let mut forces = self.layout.forces(self.solver.x());
        let sigma = self.set.sigma(&forces).max(0.0);
        let accuracy = Accuracy::measure(&self.set, unit, &forces, sigma, lower);
        out.status = if accuracy.within(self.accuracy) {
            Status::Solved
        } else {
            match claim {
                ClarabelClaim::IterationLimit => Status::IterationLimit,
                // Forces feasible to the accuracy with a certified lower bound further away:
                // both bounds certified, the gap too large.
                _ if accuracy.feasible_to(self.accuracy) && lower.is_some() => Status::Approximate,
                // A claimed optimum (or a stalled iterate) whose certificate falls short of the
                // stated accuracy is still an answer if its forces are usable; its σ and lower
                // bound say how far apart they are.
                _ if accuracy.feasible_to(USABLE) => Status::ReducedAccuracy,
                _ => Status::NumericalFailure,
            }
        };
        forces.iter_mut().flatten().for_each(|x| *x *= scale);
        out.sigma = Some(sigma * scale);
        if out.status == Status::Approximate {
            out.upper_bound = out.sigma;
        }
        out.contacts = self.set.to_contact_forces(&forces);
        Ok(())
    }
}

/// Relative residual and cone violation up to which forces whose σ is not certified to the
/// stated accuracy are still reported as `reduced-accuracy` rather than `numerical-failure`.
const USABLE: f64 = 1e-6;

/// The SOCP of the module docs: equilibrium and forbidden components (zero cone), then the
/// nonnegative rows (a frictionless contact's `f1 ≥ 0`; `t − f1 ≥ 0` for normal-max and for a
/// frictionless contact's weighted norm), then per contact its friction cone and, for the weighted
/// magnitudes, its norm cone.
fn build_problem(set: &WrenchSet, layout: &Layout) -> Problem {
    let magnitude = set.magnitude();
    let mut pb = layout.problem();
    layout.push_equilibrium(&mut pb, set);

    for (i, c) in set.contacts().iter().enumerate() {
        let frictionless = c.mu == 0.0;
        let f1 = layout.force(i, 0);
        if frictionless {
            pb.push_row(&[(f1, -1.0)], 0.0);
        }
        if magnitude == Magnitude::NormalMax || (!magnitude.is_normal() && frictionless) {
            pb.push_row(&[(f1, 1.0), (layout.t(i), -1.0)], 0.0);
        }
    }
    pb.close_nonnegative_cone();

    for (i, c) in set.contacts().iter().enumerate() {
        if c.mu == 0.0 {
            continue;
        }
        let spin = c.mu_spin > 0.0;
        let f = |k| layout.force(i, k);
        // Friction cone: (μ f1, f2, f3[, μ f4/μ_s]).
        let mut entries = vec![(f(0), c.mu), (f(1), 1.0), (f(2), 1.0)];
        if spin {
            entries.push((f(3), c.mu / c.mu_spin));
        }
        pb.push_second_order_cone(&entries);
        if !magnitude.is_normal() {
            // Norm cone: (t, f1, f2, f3[, μ f4/μ_s]).
            let mut entries = vec![(layout.t(i), 1.0), (f(0), 1.0), (f(1), 1.0), (f(2), 1.0)];
            if spin {
                entries.push((f(3), c.mu / c.mu_spin));
            }
            pb.push_second_order_cone(&entries);
        }
    }
    pb
}
