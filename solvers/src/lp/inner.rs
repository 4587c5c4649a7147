//! The conservative LP: each contact's unit force set replaced by the hull of 0 and `k` of its
//! unit-magnitude points, solved in its dual form (see the [module docs](super)).

use nalgebra::Vector4;

use super::generators::{flatness, unit_directions, weighted_cap};
use super::outer::{LpOuter, LpOuterPrepared};
use super::{LpSettings, USABLE};
use crate::clarabel_backend::{Clarabel, ClarabelClaim, Problem, UnitSolve, solve_scaled};
use crate::model::{Grasp, Magnitude, Wrench};
use crate::oracle::{DualBound, ScaledContact, WrenchSet};
use crate::solution::{Solution, SolverError, Status};
use crate::solver::{ForceDistributor, PreparedGrasp};

/// The conservative LP: each `K_i` replaced by the hull of 0 and `k` of its unit-magnitude points.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LpInner {
    /// Its settings.
    pub settings: LpSettings,
}

impl LpInner {
    /// An inner LP with the given settings.
    pub fn new(settings: LpSettings) -> LpInner {
        LpInner { settings }
    }
}

/// A grasp prepared for the inner LP: the clarabel problem with everything but the wrench, the
/// generators, and the LP's own answers for the twelve ±axis wrenches.
pub struct LpInnerPrepared {
    set: WrenchSet,
    solver: Clarabel,
    /// For each α column, its contact and generator `[f1, f2, f3, g4]` (scaled).
    columns: Vec<(usize, [f64; 4])>,
    /// `G_i g_ij` of each α column.
    column_wrenches: Vec<Wrench>,
    /// The LP's α for `+e_k` (index `2k`) and `−e_k` (`2k + 1`), where it found one.
    axis_answers: Vec<Option<Vec<f64>>>,
    generators: usize,
    /// [`LpSettings::accuracy`].
    accuracy: f64,
    /// The outer LP of the same grasp, which settles the inner polytope's misses.
    relaxation: LpOuterPrepared,
}

impl ForceDistributor for LpInner {
    type Prepared = LpInnerPrepared;

    fn prepare(&self, grasp: &Grasp, magnitude: Magnitude) -> Result<LpInnerPrepared, SolverError> {
        self.settings.validate()?;
        let set = WrenchSet::new(grasp, magnitude);
        let k = self.settings.generators;
        let (problem, columns) = build_inner(&set, k);
        let solver = problem.into_solver(self.settings.clarabel())?;
        let column_wrenches = columns
            .iter()
            .map(|(i, g)| set.contacts()[*i].map * Vector4::from(*g))
            .collect();
        let mut prepared = LpInnerPrepared {
            set,
            solver,
            columns,
            column_wrenches,
            axis_answers: Vec::new(),
            generators: k,
            accuracy: self.settings.accuracy(),
            relaxation: LpOuter::new(self.settings).prepare(grasp, magnitude)?,
        };
        prepared.axis_answers = (0..12)
            .map(|j| {
                let mut e = Wrench::zeros();
                e[j / 2] = if j % 2 == 0 { 1.0 } else { -1.0 };
                prepared.axis_answer(&e)
            })
            .collect::<Result<_, _>>()?;
        Ok(prepared)
    }
}

impl LpInnerPrepared {
    /// Generators per contact with friction.
    pub fn generators(&self) -> usize {
        self.generators
    }

    /// Runs clarabel on the scaled wrench `d`: the dual form holds `−d` in its objective.
    fn run(&mut self, d: &Wrench) -> Result<(), SolverError> {
        self.solver.solve_with_objective(&-d)
    }

    /// The LP's α, read from the multipliers of the dual form and clipped at 0.
    fn alpha(&self) -> Vec<f64> {
        self.solver.z()[..self.columns.len()]
            .iter()
            .map(|a| a.max(0.0))
            .collect()
    }

    /// The LP's clipped α for the scaled axis wrench `e`, if it solved it accurately.
    fn axis_answer(&mut self, e: &Wrench) -> Result<Option<Vec<f64>>, SolverError> {
        self.run(e)?;
        if !matches!(
            self.solver.outcome(),
            ClarabelClaim::Solved | ClarabelClaim::AlmostSolved
        ) {
            return Ok(None);
        }
        let alpha = self.alpha();
        let residual = (e - self.alpha_resultant(&alpha)).norm();
        // An axis answer with a large residual would not cancel anything: leave it out.
        Ok((residual <= 1e-6).then_some(alpha))
    }

    fn alpha_resultant(&self, alpha: &[f64]) -> Wrench {
        alpha
            .iter()
            .zip(&self.column_wrenches)
            .map(|(a, w)| w * *a)
            .sum()
    }

    /// Cancels the equilibrium residual of `alpha` with the axis answers; returns whether every
    /// component could be cancelled.
    fn cancel_residual(&self, d: &Wrench, alpha: &mut [f64]) -> bool {
        let r = d - self.alpha_resultant(alpha);
        let mut complete = true;
        let extra: Vec<(f64, &Vec<f64>)> = (0..6)
            .filter(|&j| r[j] != 0.0)
            .filter_map(|j| {
                let answer = self.axis_answers[2 * j + usize::from(r[j] < 0.0)].as_ref();
                complete &= answer.is_some();
                answer.map(|a| (r[j].abs(), a))
            })
            .collect();
        for (scale, answer) in extra {
            for (a, e) in alpha.iter_mut().zip(answer) {
                *a += scale * e;
            }
        }
        complete
    }

    fn forces_from_alpha(&self, alpha: &[f64]) -> Vec<[f64; 4]> {
        let mut forces = vec![[0.0; 4]; self.set.contacts().len()];
        for (a, (i, g)) in alpha.iter().zip(&self.columns) {
            for k in 0..4 {
                forces[*i][k] += a * g[k];
            }
        }
        forces
    }

    /// The LP's objective at `alpha` (a test's check of the LP's own optimality; the status is
    /// judged against σ* instead): `Σ α_ij` (sum magnitudes) or `max_i Σ_j α_ij` (max).
    #[cfg(test)]
    fn lp_value(&self, alpha: &[f64]) -> f64 {
        if self.set.magnitude().is_sum() {
            return alpha.iter().sum();
        }
        self.per_contact(alpha.iter().copied(), |acc, a| acc + a)
            .fold(0.0, f64::max)
    }

    /// The support function of the inner polytope `W_inner` at `u`, exactly, from its columns:
    /// `max(0, max_ij (G_i g_ij)ᵀu)` (sum) or `Σ_i max(0, max_j (G_i g_ij)ᵀu)` (max).
    #[cfg(test)]
    fn inner_support(&self, u: &Wrench) -> f64 {
        let each = self.per_contact(self.column_wrenches.iter().map(|w| w.dot(u)), f64::max);
        if self.set.magnitude().is_sum() {
            each.fold(0.0, f64::max)
        } else {
            each.sum()
        }
    }

    /// Folds per-column values contact by contact (the columns are grouped by contact, in
    /// order), starting each contact at 0: one value per contact, without allocating.
    #[cfg(test)]
    fn per_contact<'a>(
        &'a self,
        values: impl Iterator<Item = f64> + 'a,
        fold: impl Fn(f64, f64) -> f64 + 'a,
    ) -> impl Iterator<Item = f64> + 'a {
        let mut values = values.zip(&self.columns).peekable();
        std::iter::from_fn(move || {
            let (first, (contact, _)) = values.next()?;
            let mut acc = fold(0.0, first);
            while let Some((v, _)) = values.next_if(|(_, (i, _))| i == contact) {
                acc = fold(acc, v);
            }
            Some(acc)
        })
    }
}

impl UnitSolve for LpInnerPrepared {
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
        self.run(unit)?;
        let claim = self.solver.outcome();
        out.reset(Status::NumericalFailure);
        out.iterations = self.solver.iterations();
        // Solved in its dual form, the roles of clarabel's primal and dual swap: u is in x, a dual
        // point on success, and an unrepresentable wrench shows as an unbounded
        // (dual-infeasible) problem with its Farkas direction u.
        let u = Wrench::from_column_slice(&self.solver.x()[..6]);
        let bound = DualBound::of(&self.set, &u, unit);
        out.oracle_calls = 1;
        out.lower_bound = bound.lower_bound().map(|lo| lo * scale);
        match claim {
            ClarabelClaim::DualInfeasible => {
                // Out of the inner polytope's reach. Only the exact oracle can say whether it is
                // out of the true cones' reach too; otherwise it is a miss, never `infeasible`.
                if bound.proves_infeasible() {
                    out.status = Status::Infeasible;
                    out.lower_bound = None;
                    out.set_certificate(&self.set.grasp().frame().direction_to_grasp_units(&u));
                    return Ok(());
                }
                return self.settle_miss(unit, scale, out);
            }
            // Objective bounded below by 0 and u = 0 feasible: a numerical artefact.
            ClarabelClaim::PrimalInfeasible => return Ok(()),
            _ => {}
        }
        let mut alpha = self.alpha();
        let complete = self.cancel_residual(unit, &mut alpha);
        let forces = self.forces_from_alpha(&alpha);
        let residual = (self.set.resultant(&forces) - unit).norm();
        // What the answer certifies about σ* itself: the forces are exact non-negative
        // combinations of points of the cones, so σ(f) bounds σ* from above when they balance d;
        // the dual u through the exact oracle bounds it from below. `solved` only when the two
        // agree within the accuracy (rare for a linearization), `approximate` when they are
        // certified but further apart — whatever the LP's own optimality says.
        let sigma_unit = self.set.sigma(&forces).max(0.0);
        let balanced = complete || residual <= self.accuracy;
        let gap = match bound.lower_bound() {
            Some(lo) if balanced && sigma_unit.max(lo) > 0.0 => {
                (sigma_unit - lo).abs() / sigma_unit.max(lo)
            }
            _ => f64::INFINITY,
        };
        out.status = match claim {
            _ if gap <= self.accuracy => Status::Solved,
            ClarabelClaim::IterationLimit => Status::IterationLimit,
            _ if complete && bound.lower_bound().is_some() => Status::Approximate,
            _ if residual <= USABLE => Status::ReducedAccuracy,
            _ => Status::NumericalFailure,
        };
        let sigma = self.set.sigma(&forces).max(0.0) * scale;
        out.sigma = Some(sigma);
        // Exact non-negative combinations of generators that balance d: a certified upper bound.
        if complete {
            out.upper_bound = Some(sigma);
        }
        let mut forces = forces;
        forces.iter_mut().flatten().for_each(|x| *x *= scale);
        out.contacts = self.set.to_contact_forces(&forces);
        Ok(())
    }
}

impl LpInnerPrepared {
    /// A wrench out of the inner polytope's reach whose Farkas direction proves nothing about the
    /// true cones (any direction separating `d` from the inner polytope will do for clarabel, and
    /// most do not separate it from `W`): the relaxation settles it. If the outer polytope, which
    /// contains `W`, cannot reach `d` either, its Farkas direction separates `d` from `W` too and,
    /// checked by the oracle, proves `d` infeasible; otherwise the miss stays
    /// `numerical-failure`, with the better of the two certified lower bounds.
    fn settle_miss(
        &mut self,
        unit: &Wrench,
        scale: f64,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        let (iterations, lower) = (out.iterations, out.lower_bound);
        self.relaxation.solve_unit(unit, scale, out)?;
        let total = out.iterations + iterations;
        out.iterations = total;
        out.oracle_calls = 2;
        if out.status != Status::Infeasible {
            let relaxed = out.lower_bound;
            out.reset(Status::NumericalFailure);
            out.iterations = total;
            out.oracle_calls = 2;
            out.lower_bound = match (lower, relaxed) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
        }
        Ok(())
    }
}

impl PreparedGrasp for LpInnerPrepared {
    fn wrench_set(&self) -> &WrenchSet {
        &self.set
    }

    fn solve_into(&mut self, wrench: &Wrench, out: &mut Solution) -> Result<(), SolverError> {
        solve_scaled(self, wrench, out)
    }
}

/// The inner LP, built as its dual so that clarabel's KKT system has `6 (+ m)` primal variables
/// instead of one per generator:
///
/// ```text
///     sum:  max uᵀd  s.t. (G_i g_ij)ᵀu ≤ 1                      for all i, j
///     max:  max uᵀd  s.t. (G_i g_ij)ᵀu ≤ s_i,  s_i ≥ 0,  Σ_i s_i ≤ 1
/// ```
///
/// as `min −dᵀu` (the objective's six entries are the per-wrench data). The multipliers of the
/// generator rows are the `α` of the primal (`Σ α_ij G_i g_ij = d`, and `Σ_j α_ij ≤ t` with `t`
/// the multiplier of `Σ s_i ≤ 1`), and `u` is a direction with `h_{W_inner}(u) ≤ 1`.
fn build_inner(set: &WrenchSet, k: usize) -> (Problem, Vec<(usize, [f64; 4])>) {
    let normal = set.magnitude().is_normal();
    let columns: Vec<(usize, [f64; 4])> = set
        .contacts()
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            inner_generators(c, normal, k)
                .into_iter()
                .map(move |g| (i, g))
        })
        .collect();
    let m = set.contacts().len();
    let is_sum = set.magnitude().is_sum();
    let mut pb = Problem::new(if is_sum { 6 } else { 6 + m });
    for (i, g) in &columns {
        let w = set.contacts()[*i].map * Vector4::from(*g);
        let mut entries: Vec<(usize, f64)> = (0..6).map(|r| (r, w[r])).collect();
        if is_sum {
            pb.push_row(&entries, 1.0);
        } else {
            entries.push((6 + i, -1.0));
            pb.push_row(&entries, 0.0);
        }
    }
    if !is_sum {
        for i in 0..m {
            pb.push_row(&[(6 + i, -1.0)], 0.0);
        }
        let all: Vec<(usize, f64)> = (0..m).map(|i| (6 + i, 1.0)).collect();
        pb.push_row(&all, 1.0);
    }
    pb.close_nonnegative_cone();
    (pb, columns)
}

/// The inner generators `[f1, f2, f3, g4]` (scaled spin) of one contact: points of `K_i` with
/// unit magnitude.
fn inner_generators(c: &ScaledContact, normal: bool, k: usize) -> Vec<[f64; 4]> {
    if c.mu == 0.0 {
        return vec![[1.0, 0.0, 0.0, 0.0]];
    }
    let soft = c.mu_spin > 0.0;
    if normal {
        unit_directions(k, flatness(c))
            .into_iter()
            .map(|y| [1.0, c.mu * y[0], c.mu * y[1], c.mu_spin * y[2]])
            .collect()
    } else {
        weighted_cap(k, c.mu, flatness(c))
            .into_iter()
            .map(|x| {
                let g4 = if soft { x[3] * c.mu_spin / c.mu } else { 0.0 };
                [x[0], x[1], x[2], g4]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Contact;
    use crate::oracle::SupportOracle;
    use crate::sampling::unit_wrench;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn grasp() -> Grasp {
        Grasp::new(vec![
            Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02).unwrap(),
            Contact::new(1, [1.0, 0.2, 0.0], [-1.0, 0.0, 0.1], 0.4, 0.0).unwrap(),
            Contact::new(2, [0.0, 1.0, 0.3], [0.0, -1.0, 0.0], 0.0, 0.0).unwrap(),
        ])
        .unwrap()
    }

    #[test]
    fn inner_support_is_the_polytopes_and_below_the_true_one() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for magnitude in Magnitude::ALL {
            let p = LpInner::new(LpSettings {
                generators: 8,
                ..Default::default()
            })
            .prepare(&grasp(), magnitude)
            .unwrap();
            for _ in 0..50 {
                let u = unit_wrench(&mut rng);
                // Brute force over the columns, contact by contact.
                let m = p.set.contacts().len();
                let mut best = vec![0.0f64; m];
                for (w, (i, _)) in p.column_wrenches.iter().zip(&p.columns) {
                    best[*i] = best[*i].max(w.dot(&u));
                }
                let expected = if magnitude.is_sum() {
                    best.iter().copied().fold(0.0, f64::max)
                } else {
                    best.iter().sum()
                };
                let h = p.inner_support(&u);
                assert!(
                    (h - expected).abs() <= 1e-15 * (1.0 + expected),
                    "{magnitude}"
                );
                // The inner polytope lies inside W.
                assert!(h <= p.set.support_value(&u) * (1.0 + 1e-12), "{magnitude}");
            }
            // The objective: Σ α, or the largest per-contact sum.
            let alpha: Vec<f64> = (0..p.columns.len()).map(|j| j as f64).collect();
            let mut sums = [0.0; 3];
            for (a, (i, _)) in alpha.iter().zip(&p.columns) {
                sums[*i] += a;
            }
            let expected = if magnitude.is_sum() {
                sums.iter().sum()
            } else {
                sums.iter().copied().fold(0.0, f64::max)
            };
            assert_eq!(p.lp_value(&alpha), expected, "{magnitude}");
        }
    }
}
