//! What the clarabel-backed solvers share: the exact SOCP ([`crate::socp`]) and the
//! linearized-cone LPs ([`crate::lp`]) are all `min qᵀx s.t. Ax + s = b, s ∈ K` over scaled force
//! components, built once per grasp and re-solved per wrench.
//!
//! * [`check_settings`] / [`settings`]: the range checks and clarabel's settings for a tolerance
//!   and an iteration limit (quiet, presolve off so that `update_b` / `update_q` may re-solve new
//!   data, infeasibility tolerances no tighter than 1e-8, refinement well below the tolerance).
//! * [`Problem`]: the problem data in triplet form, built row by row, and the solver it sets up.
//! * [`Layout`]: the variables `x = (f_1, …, f_m, t…)` — four scaled components per contact, then
//!   the epigraph of the magnitude: one `t` for the max magnitudes (`σ = t`), one `t_i` per contact
//!   for `weighted-sum` (`σ = Σ t_i`), none for `normal-sum` (`σ = Σ f_i1`) — and its objective.
//! * [`Layout::push_equilibrium`]: the zero-cone block, the six equilibrium rows `Σ G_i f_i = d`
//!   (rows 0–5, whose right-hand side is the per-wrench data) followed by one row per component a
//!   contact cannot transmit (tangential force of a frictionless contact, spin of a hard finger),
//!   so that no cone coefficient is ever divided by zero.
//! * [`ClarabelClaim`]: clarabel's status, read as what it claims; the solvers turn a claim into a
//!   [`Status`](crate::Status) only through a certificate they check themselves.
//! * [`Clarabel::solve_certified`]: one solve and what its equilibrium multipliers certify through
//!   the exact oracle (the certified lower bound, or a checked infeasibility direction), the part
//!   of judging an answer that the SOCP and the outer LP share.
//! * [`UnitSolve`] / [`solve_scaled`]: the shared `solve_into` — the zero wrench answered without
//!   a solve, every other wrench solved as the unit wrench `d/‖d‖` and scaled back.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use std::time::Instant;

use crate::model::{Magnitude, Wrench};
use crate::normalize::Normalized;
use crate::oracle::{DualBound, WrenchSet};
use crate::solution::{Solution, SolverError, Status};
use crate::solver::PreparedGrasp;
use crate::verify::verify_scaled;

/// How much looser than clarabel's tolerance a `solved` answer of a clarabel-backed solver is
/// certified (see [`crate::socp`] for the derivation).
pub(crate) const ACCURACY_PER_TOLERANCE: f64 = 100.0;

/// Rows of `b` (or entries of `q`, for a problem solved as its dual) that hold the wrench.
pub(crate) const WRENCH_ROWS: [usize; 6] = [0, 1, 2, 3, 4, 5];

/// Range checks shared by every clarabel-backed solver (`name` goes into the message).
pub(crate) fn check_settings(
    name: &str,
    tolerance: f64,
    max_iterations: u32,
) -> Result<(), SolverError> {
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(SolverError::InvalidSettings(format!(
            "{name} tolerance must be in (0, 1), got {tolerance}"
        )));
    }
    if max_iterations == 0 {
        return Err(SolverError::InvalidSettings(format!(
            "{name} max_iterations must be positive"
        )));
    }
    Ok(())
}

/// clarabel's settings for a validated tolerance and iteration limit: quiet, presolve off (so
/// that `update_b` / `update_q` may re-solve new data), gap and feasibility tolerances at
/// `tolerance`.
pub(crate) fn settings(tolerance: f64, max_iterations: u32) -> DefaultSettings<f64> {
    let tol = tolerance;
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .max_iter(max_iterations)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .tol_feas(tol)
        // Infeasibility tolerances stay looser than the optimality ones: a wrench is only
        // called infeasible on a clear certificate, which the solvers then check with the oracle.
        .tol_infeas_abs(tol.max(1e-8))
        .tol_infeas_rel(tol.max(1e-8))
        // Refine the KKT solves well below the tolerance: at tolerances under 1e-8 the default
        // refinement (1e-13 relative) leaves cone violations of several times the tolerance.
        .iterative_refinement_reltol(1e-15)
        .iterative_refinement_abstol(1e-15)
        .build()
        .expect("validated settings")
}

/// clarabel's problem data `min qᵀx s.t. Ax + s = b, s ∈ K`, built in triplet form, one row at a
/// time; each cone is closed over the rows pushed since the previous one.
pub(crate) struct Problem {
    /// Number of variables.
    pub variables: usize,
    /// Rows pushed so far.
    pub rows: usize,
    /// The linear objective.
    pub q: Vec<f64>,
    /// The right-hand side, one entry per row.
    pub b: Vec<f64>,
    a_rows: Vec<usize>,
    a_cols: Vec<usize>,
    a_vals: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// First row of the cone being built.
    cone_start: usize,
}

impl Problem {
    /// An empty problem over `variables` variables with a zero objective.
    pub fn new(variables: usize) -> Problem {
        Problem {
            variables,
            rows: 0,
            q: vec![0.0; variables],
            b: vec![],
            a_rows: vec![],
            a_cols: vec![],
            a_vals: vec![],
            cones: vec![],
            cone_start: 0,
        }
    }

    /// Sets `A[row, col] = val` (zeros are not stored).
    pub fn push(&mut self, row: usize, col: usize, val: f64) {
        if val != 0.0 {
            self.a_rows.push(row);
            self.a_cols.push(col);
            self.a_vals.push(val);
        }
    }

    /// Appends the row `s = rhs − Σ coef·x` of the cone being built (for the nonnegative cone:
    /// `Σ coef·x ≤ rhs`; for the zero cone: `= rhs`).
    pub fn push_row(&mut self, entries: &[(usize, f64)], rhs: f64) {
        for &(col, val) in entries {
            self.push(self.rows, col, val);
        }
        self.rows += 1;
        self.b.push(rhs);
    }

    /// Closes the rows pushed since the last cone as a zero cone.
    pub fn close_zero_cone(&mut self) {
        let n = self.rows - self.cone_start;
        self.cones.push(SupportedConeT::ZeroConeT(n));
        self.cone_start = self.rows;
    }

    /// Closes the rows pushed since the last cone as a nonnegative cone (nothing if none).
    pub fn close_nonnegative_cone(&mut self) {
        let n = self.rows - self.cone_start;
        if n > 0 {
            self.cones.push(SupportedConeT::NonnegativeConeT(n));
        }
        self.cone_start = self.rows;
    }

    /// Appends the second-order cone `(scale_1 x_1, scale_2 x_2, …) ∈ SOC` (first entry the
    /// cone's axis) as rows `s = −(scaled variables)`.
    pub fn push_second_order_cone(&mut self, entries: &[(usize, f64)]) {
        debug_assert_eq!(self.cone_start, self.rows, "close the open cone first");
        for &(col, scale) in entries {
            self.push_row(&[(col, -scale)], 0.0);
        }
        self.cones
            .push(SupportedConeT::SecondOrderConeT(entries.len()));
        self.cone_start = self.rows;
    }

    /// clarabel's solver for this problem (`P = 0`).
    pub fn into_solver(self, settings: DefaultSettings<f64>) -> Result<Clarabel, SolverError> {
        debug_assert_eq!(self.cone_start, self.rows, "every row belongs to a cone");
        let p = CscMatrix::zeros((self.variables, self.variables));
        let a = CscMatrix::new_from_triplets(
            self.rows,
            self.variables,
            self.a_rows,
            self.a_cols,
            self.a_vals,
        );
        let solver = DefaultSolver::new(&p, &self.q, &a, &self.b, &self.cones, settings)
            .map_err(|e| SolverError::Backend(e.to_string()))?;
        Ok(Clarabel { solver })
    }
}

/// A set-up clarabel problem whose wrench rows are replaced per solve.
pub(crate) struct Clarabel {
    solver: DefaultSolver<f64>,
}

impl Clarabel {
    /// Solves with `values` in the wrench rows of `b`.
    pub fn solve_with_rhs(&mut self, values: &Wrench) -> Result<(), SolverError> {
        let values: [f64; 6] = (*values).into();
        self.solver
            .update_b(&WRENCH_ROWS.iter().zip(values.iter()))
            .map_err(|e| SolverError::Backend(format!("{e:?}")))?;
        self.solver.solve();
        Ok(())
    }

    /// Solves with `values` in the first six entries of the objective `q`.
    pub fn solve_with_objective(&mut self, values: &Wrench) -> Result<(), SolverError> {
        let values: [f64; 6] = (*values).into();
        self.solver
            .update_q(&WRENCH_ROWS.iter().zip(values.iter()))
            .map_err(|e| SolverError::Backend(format!("{e:?}")))?;
        self.solver.solve();
        Ok(())
    }

    /// What the last solve claims.
    pub fn outcome(&self) -> ClarabelClaim {
        ClarabelClaim::from(self.solver.solution.status)
    }

    /// Primal variables of the last solve.
    pub fn x(&self) -> &[f64] {
        &self.solver.solution.x
    }

    /// Dual variables (cone multipliers) of the last solve.
    pub fn z(&self) -> &[f64] {
        &self.solver.solution.z
    }

    /// Interior-point iterations of the last solve.
    pub fn iterations(&self) -> usize {
        self.solver.solution.iterations as usize
    }

    /// The direction `u = −z_eq` of the equilibrium rows: a dual point on success, the Farkas
    /// direction of a primal-infeasible problem.
    pub fn equilibrium_dual(&self) -> Wrench {
        -Wrench::from_column_slice(&self.solver.solution.z[..6])
    }

    /// Solves with the unit wrench `unit` (scaled) in the equilibrium rows and reads what the
    /// equilibrium multipliers `u` certify, by one oracle call: `out` is reset to
    /// `numerical-failure` with the iterations, the oracle call and the certified lower bound
    /// `uᵀd̂/h_W(u)` scaled back by `scale = ‖d‖`. A primal-infeasibility claim becomes
    /// `infeasible` (with `u` as its certificate) only when the exact oracle proves it; an
    /// unboundedness claim is a numerical artefact, since the objective is bounded below by 0 and
    /// its iterate is a ray, not forces. Returns `None` when `out` is then final, otherwise
    /// clarabel's claim and the certified lower bound at unit scale, for the caller to judge its
    /// forces against.
    pub fn solve_certified(
        &mut self,
        set: &WrenchSet,
        unit: &Wrench,
        scale: f64,
        out: &mut Solution,
    ) -> Result<Option<(ClarabelClaim, Option<f64>)>, SolverError> {
        self.solve_with_rhs(unit)?;
        let claim = self.outcome();
        out.reset(Status::NumericalFailure);
        out.iterations = self.iterations();
        let u = self.equilibrium_dual();
        let bound = DualBound::of(set, &u, unit);
        out.oracle_calls = 1;
        let lower = bound.lower_bound();
        out.lower_bound = lower.map(|lo| lo * scale);
        match claim {
            ClarabelClaim::PrimalInfeasible => {
                if bound.proves_infeasible() {
                    out.status = Status::Infeasible;
                    out.lower_bound = None;
                    out.set_certificate(&set.grasp().frame().direction_to_grasp_units(&u));
                }
                Ok(None)
            }
            ClarabelClaim::DualInfeasible => Ok(None),
            _ => Ok(Some((claim, lower))),
        }
    }
}

/// A clarabel-backed solver's answer for a unit wrench: `solve_unit(d̂, ‖d‖, out)` with
/// `d̂ = d/‖d‖` in scaled coordinates, writing the answer for `d` itself into `out`.
pub(crate) trait UnitSolve: PreparedGrasp {
    /// Answers the wrench `scale · unit` (scaled coordinates, `‖unit‖ = 1`).
    fn solve_unit(
        &mut self,
        unit: &Wrench,
        scale: f64,
        out: &mut Solution,
    ) -> Result<(), SolverError>;

    /// The relative accuracy a `solved` answer is certified to (`100 τ`).
    fn accuracy(&self) -> f64;
}

/// The `solve_into` of every clarabel-backed solver: the wrench checked, the zero wrench answered
/// without a solve, any other solved as its unit wrench — each solve then works at the same
/// scale, so one tolerance means the same for every wrench — and the whole timed.
pub(crate) fn solve_scaled<S: UnitSolve>(
    solver: &mut S,
    wrench: &Wrench,
    out: &mut Solution,
) -> Result<(), SolverError> {
    // Brought to unit scale first (exactly, by a power of two), so that the norm below can
    // neither underflow nor overflow.
    let normalized = Normalized::new(solver.wrench_set(), wrench)?;
    let start = Instant::now();
    let d = solver.wrench_set().scale_wrench(&normalized.wrench);
    let scale = d.norm();
    if scale == 0.0 {
        zero_wrench_answer(solver.wrench_set(), out);
    } else {
        solver.solve_unit(&(d / scale), scale, out)?;
    }
    normalized.restore(solver.wrench_set(), solver.accuracy(), out);
    out.set_time(start.elapsed());
    Ok(())
}

/// clarabel's status, read as the claim it makes (not yet a [`Status`](crate::Status)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ClarabelClaim {
    /// Optimal to the tolerances.
    Solved,
    /// Optimal to clarabel's reduced tolerances.
    AlmostSolved,
    /// A primal infeasibility certificate (to full or reduced tolerances) in `z`.
    PrimalInfeasible,
    /// A dual infeasibility (unboundedness) certificate in `x`.
    DualInfeasible,
    /// The iteration or time limit.
    IterationLimit,
    /// Insufficient progress or a numerical error; the last iterate is still there.
    Failed,
}

impl From<SolverStatus> for ClarabelClaim {
    fn from(status: SolverStatus) -> ClarabelClaim {
        match status {
            SolverStatus::Solved => ClarabelClaim::Solved,
            SolverStatus::AlmostSolved => ClarabelClaim::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                ClarabelClaim::PrimalInfeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                ClarabelClaim::DualInfeasible
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => ClarabelClaim::IterationLimit,
            _ => ClarabelClaim::Failed,
        }
    }
}

/// The variables of a force problem: `x = (f_1, …, f_m, t…)`, four scaled components `[f1, f2,
/// f3, g4]` per contact, then the magnitude's epigraph variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Layout {
    contacts: usize,
    magnitude: Magnitude,
}

impl Layout {
    /// The layout for `set`'s contacts and magnitude.
    pub fn new(set: &WrenchSet) -> Layout {
        Layout {
            contacts: set.contacts().len(),
            magnitude: set.magnitude(),
        }
    }

    /// Epigraph variables after the forces: `t` (normal-max, weighted-max), `t_i` (weighted-sum)
    /// or none (normal-sum, whose σ is linear in the forces).
    fn extra(&self) -> usize {
        match self.magnitude {
            Magnitude::NormalSum => 0,
            Magnitude::NormalMax | Magnitude::WeightedMax => 1,
            Magnitude::WeightedSum => self.contacts,
        }
    }

    /// Number of variables.
    pub fn variables(&self) -> usize {
        4 * self.contacts + self.extra()
    }

    /// Index of contact `i`'s component `k`.
    pub fn force(&self, i: usize, k: usize) -> usize {
        4 * i + k
    }

    /// Index of the epigraph variable that bounds contact `i`'s magnitude.
    pub fn t(&self, i: usize) -> usize {
        match self.magnitude {
            Magnitude::WeightedSum => 4 * self.contacts + i,
            _ => 4 * self.contacts,
        }
    }

    /// A problem over these variables with the objective σ: `Σ f_i1` for normal-sum, the sum of
    /// the epigraph variables otherwise.
    pub fn problem(&self) -> Problem {
        let mut pb = Problem::new(self.variables());
        match self.magnitude {
            Magnitude::NormalSum => (0..self.contacts).for_each(|i| pb.q[self.force(i, 0)] = 1.0),
            _ => (4 * self.contacts..self.variables()).for_each(|k| pb.q[k] = 1.0),
        }
        pb
    }

    /// The zero-cone block: the six equilibrium rows `Σ G_i f_i = d` (right-hand side 0 until a
    /// wrench is given), then `f = 0` for each component a contact cannot transmit.
    pub fn push_equilibrium(&self, pb: &mut Problem, set: &WrenchSet) {
        debug_assert_eq!(pb.rows, 0, "the equilibrium rows come first");
        for r in 0..6 {
            let entries: Vec<(usize, f64)> = set
                .contacts()
                .iter()
                .enumerate()
                .flat_map(|(i, c)| (0..4).map(move |k| (4 * i + k, c.map[(r, k)])))
                .collect();
            pb.push_row(&entries, 0.0);
        }
        for (i, c) in set.contacts().iter().enumerate() {
            let mut forbidden = vec![];
            if c.mu == 0.0 {
                forbidden.extend([1, 2]);
            }
            if c.mu_spin == 0.0 {
                forbidden.push(3);
            }
            for k in forbidden {
                pb.push_row(&[(self.force(i, k), 1.0)], 0.0);
            }
        }
        pb.close_zero_cone();
    }

    /// The scaled per-contact forces in a primal solution `x`.
    pub fn forces(&self, x: &[f64]) -> Vec<[f64; 4]> {
        x[..4 * self.contacts]
            .chunks_exact(4)
            .map(|f| [f[0], f[1], f[2], f[3]])
            .collect()
    }
}

/// The answer to the zero wrench, given without a solve: zero forces balance it exactly, so
/// σ* = 0 and both bounds are 0.
pub(crate) fn zero_wrench_answer(set: &WrenchSet, out: &mut Solution) {
    out.reset(Status::Solved);
    out.sigma = Some(0.0);
    out.lower_bound = Some(0.0);
    out.upper_bound = Some(0.0);
    out.contacts = set.to_contact_forces(&vec![[0.0; 4]; set.contacts().len()]);
}

/// How far an interior-point answer for a unit wrench `d̂` (scaled coordinates) is from what a
/// `solved` status promises, each part relative: the disagreement of σ(f) with the certified
/// lower bound, the equilibrium residual, and the worst cone violation relative to σ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Accuracy {
    /// `|σ(f) − lower| / max(σ(f), lower)`, ∞ without a lower bound.
    pub gap: f64,
    /// `‖Σ G_i f_i − d̂‖` (`‖d̂‖ = 1`).
    pub residual: f64,
    /// `max_i violation_i / σ(f)` (see [`crate::verify()`]).
    pub cone_violation: f64,
}

impl Accuracy {
    /// Measures `forces` (scaled, for the unit wrench `unit`) with σ `sigma` and the certified
    /// `lower` bound for that same unit wrench.
    pub fn measure(
        set: &WrenchSet,
        unit: &Wrench,
        forces: &[[f64; 4]],
        sigma: f64,
        lower: Option<f64>,
    ) -> Accuracy {
        let gap = match lower {
            Some(lo) if sigma.max(lo) > 0.0 => (sigma - lo).abs() / sigma.max(lo),
            _ => f64::INFINITY,
        };
        // `unit` has norm 1, so the check's relative residual is the absolute one.
        let check = verify_scaled(set, unit, forces);
        Accuracy {
            gap,
            residual: check.residual,
            cone_violation: check.cone_violation,
        }
    }

    /// Whether the forces balance the wrench and lie in the cones to `tolerance`.
    pub fn feasible_to(&self, tolerance: f64) -> bool {
        self.residual <= tolerance && self.cone_violation <= tolerance
    }

    /// Whether every part is within `tolerance`.
    pub fn within(&self, tolerance: f64) -> bool {
        self.gap <= tolerance && self.feasible_to(tolerance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Contact, Grasp};

    fn mixed_grasp() -> Grasp {
        Grasp::new(vec![
            Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02).unwrap(),
            Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.0).unwrap(),
            Contact::new(2, [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], 0.0, 0.0).unwrap(),
        ])
        .unwrap()
    }

    #[test]
    fn layout_places_forces_then_the_epigraph() {
        let grasp = mixed_grasp();
        for (magnitude, extra) in [
            (Magnitude::NormalSum, 0),
            (Magnitude::NormalMax, 1),
            (Magnitude::WeightedSum, 3),
            (Magnitude::WeightedMax, 1),
        ] {
            let layout = Layout::new(&WrenchSet::new(&grasp, magnitude));
            assert_eq!(layout.variables(), 12 + extra, "{magnitude}");
            assert_eq!(layout.force(2, 3), 11);
            let pb = layout.problem();
            // The objective is σ: normal forces for normal-sum, the epigraph variables otherwise.
            let expected: Vec<usize> = match magnitude {
                Magnitude::NormalSum => vec![0, 4, 8],
                _ => (12..12 + extra).collect(),
            };
            let nonzero: Vec<usize> = (0..pb.variables).filter(|&k| pb.q[k] != 0.0).collect();
            assert_eq!(nonzero, expected, "{magnitude}");
            if magnitude == Magnitude::WeightedSum {
                assert_eq!((layout.t(0), layout.t(2)), (12, 14));
            } else if extra == 1 {
                assert_eq!((layout.t(0), layout.t(2)), (12, 12));
            }
        }
    }

    #[test]
    fn equilibrium_rows_then_one_row_per_forbidden_component() {
        let grasp = mixed_grasp();
        let set = WrenchSet::new(&grasp, Magnitude::NormalSum);
        let layout = Layout::new(&set);
        let mut pb = layout.problem();
        layout.push_equilibrium(&mut pb, &set);
        // Six equilibrium rows; the hard finger's spin and the frictionless contact's two
        // tangential forces and spin are fixed to zero.
        assert_eq!(pb.rows, 6 + 1 + 3);
        assert_eq!(pb.cones, vec![SupportedConeT::ZeroConeT(10)]);
        assert!(pb.b.iter().all(|b| *b == 0.0));
        let entries: Vec<(usize, usize, f64)> = pb
            .a_rows
            .iter()
            .zip(&pb.a_cols)
            .zip(&pb.a_vals)
            .map(|((r, c), v)| (*r, *c, *v))
            .collect();
        for (row, col) in [(6, 7), (7, 9), (8, 10), (9, 11)] {
            assert!(
                entries.contains(&(row, col, 1.0)),
                "row {row} fixes variable {col}"
            );
        }
        // The equilibrium rows hold the scaled contact maps.
        for (i, c) in set.contacts().iter().enumerate() {
            for r in 0..6 {
                for k in 0..4 {
                    let stored = entries
                        .iter()
                        .find(|(row, col, _)| *row == r && *col == 4 * i + k)
                        .map_or(0.0, |e| e.2);
                    assert_eq!(stored, c.map[(r, k)]);
                }
            }
        }
    }

    #[test]
    fn cones_close_over_the_rows_pushed_since_the_last() {
        let mut pb = Problem::new(3);
        pb.push_row(&[(0, 1.0)], 2.0);
        pb.close_zero_cone();
        pb.close_nonnegative_cone(); // nothing pushed: no empty cone
        pb.push_row(&[(1, -1.0)], 0.0);
        pb.push_row(&[(2, -1.0), (0, 0.0)], 1.0); // zeros are not stored
        pb.close_nonnegative_cone();
        pb.push_second_order_cone(&[(0, 1.0), (1, 2.0), (2, 3.0)]);
        assert_eq!(
            pb.cones,
            vec![
                SupportedConeT::ZeroConeT(1),
                SupportedConeT::NonnegativeConeT(2),
                SupportedConeT::SecondOrderConeT(3)
            ]
        );
        assert_eq!(pb.rows, 6);
        assert_eq!(pb.b, vec![2.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        assert_eq!(pb.a_vals, vec![1.0, -1.0, -1.0, -1.0, -2.0, -3.0]);
    }

    #[test]
    fn every_clarabel_status_is_read_as_a_claim() {
        use SolverStatus::*;
        for (status, claim) in [
            (Solved, ClarabelClaim::Solved),
            (AlmostSolved, ClarabelClaim::AlmostSolved),
            (PrimalInfeasible, ClarabelClaim::PrimalInfeasible),
            (AlmostPrimalInfeasible, ClarabelClaim::PrimalInfeasible),
            (DualInfeasible, ClarabelClaim::DualInfeasible),
            (AlmostDualInfeasible, ClarabelClaim::DualInfeasible),
            (MaxIterations, ClarabelClaim::IterationLimit),
            (MaxTime, ClarabelClaim::IterationLimit),
            (NumericalError, ClarabelClaim::Failed),
            (InsufficientProgress, ClarabelClaim::Failed),
            (Unsolved, ClarabelClaim::Failed),
        ] {
            assert_eq!(ClarabelClaim::from(status), claim, "{status:?}");
        }
    }

    #[test]
    fn accuracy_measures_the_gap_the_residual_and_the_cones() {
        let grasp = mixed_grasp();
        let set = WrenchSet::new(&grasp, Magnitude::NormalSum);
        // Forces inside every cone (0.3² + 0.2² ≤ 0.5², a hard finger without spin, a
        // frictionless push), for the wrench they produce.
        let forces = vec![
            [1.0, 0.3, 0.2, 0.0],
            [1.0, 0.1, -0.2, 0.0],
            [0.5, 0.0, 0.0, 0.0],
        ];
        let d = set.resultant(&forces);
        let unit = d / d.norm();
        let scaled: Vec<[f64; 4]> = forces.iter().map(|f| f.map(|x| x / d.norm())).collect();
        let sigma = set.sigma(&scaled);
        let exact = Accuracy::measure(&set, &unit, &scaled, sigma, Some(sigma));
        assert_eq!(exact.gap, 0.0);
        assert!(exact.residual < 1e-15 && exact.cone_violation < 1e-15);
        assert!(exact.within(1e-12));
        // A lower bound 1% below σ is a 1% gap; no bound is an infinite one.
        let loose = Accuracy::measure(&set, &unit, &scaled, sigma, Some(0.99 * sigma));
        assert!(
            (loose.gap - 0.01).abs() < 1e-12 && !loose.within(1e-3) && loose.feasible_to(1e-12)
        );
        assert_eq!(
            Accuracy::measure(&set, &unit, &scaled, sigma, None).gap,
            f64::INFINITY
        );
        // Friction beyond the cone is a violation relative to σ.
        let mut slipping = scaled.clone();
        slipping[0][1] *= 2.0;
        let a = Accuracy::measure(&set, &unit, &slipping, sigma, Some(sigma));
        assert!(a.cone_violation > 0.05 && a.residual > 0.05 && !a.feasible_to(1e-3));
    }
}
