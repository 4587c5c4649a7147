//! The relaxation LP: each friction cone (and, for the weighted magnitudes, the norm ball) replaced
//! by `k` tangent half-spaces, solved as written (see the [module docs](super)).

use super::generators::{flatness, unit_directions, weighted_cap};
use super::{LpSettings, USABLE};
use crate::clarabel_backend::{
    Accuracy, Clarabel, ClarabelClaim, Layout, Problem, UnitSolve, solve_scaled,
};
use crate::model::{Grasp, Magnitude, Wrench};
use crate::oracle::WrenchSet;
use crate::solution::{Solution, SolverError, Status};
use crate::solver::{ForceDistributor, PreparedGrasp};

/// The relaxation LP: each cone (and, for 3b, the norm ball) replaced by `k` tangent half-spaces.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LpOuter {
    /// Its settings.
    pub settings: LpSettings,
}

impl LpOuter {
    /// An outer LP with the given settings.
    pub fn new(settings: LpSettings) -> LpOuter {
        LpOuter { settings }
    }
}

/// A grasp prepared for the outer LP: the clarabel problem with everything but the wrench.
pub struct LpOuterPrepared {
    set: WrenchSet,
    layout: Layout,
    solver: Clarabel,
    generators: usize,
    /// [`LpSettings::accuracy`].
    accuracy: f64,
}

impl ForceDistributor for LpOuter {
    type Prepared = LpOuterPrepared;

    fn prepare(&self, grasp: &Grasp, magnitude: Magnitude) -> Result<LpOuterPrepared, SolverError> {
        self.settings.validate()?;
        let set = WrenchSet::new(grasp, magnitude);
        let layout = Layout::new(&set);
        let k = self.settings.generators;
        let solver = build_outer(&set, &layout, k).into_solver(self.settings.clarabel())?;
        Ok(LpOuterPrepared {
            set,
            layout,
            solver,
            generators: k,
            accuracy: self.settings.accuracy(),
        })
    }
}

impl LpOuterPrepared {
    /// Cone facets per contact with friction.
    pub fn generators(&self) -> usize {
        self.generators
    }
}

impl UnitSolve for LpOuterPrepared {
    /// One clarabel solve for the unit wrench `unit = d/‖d‖` (scaled), its answer scaled back by
    /// `scale = ‖d‖` and judged by its certificates (see the module docs).
    fn solve_unit(
        &mut self,
        unit: &Wrench,
        scale: f64,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        // As in the SOCP: u = −z_eq. On a primal-infeasibility claim the relaxation is out of
        // reach, so the true problem is too — but only the exact oracle's check of the direction
        // makes that a certificate, which `solve_certified` makes.
        let Some((claim, lower)) = self.solver.solve_certified(&self.set, unit, scale, out)? else {
            return Ok(());
        };
        let mut forces = self.layout.forces(self.solver.x());
        let residual = (self.set.resultant(&forces) - unit).norm();
        // The relaxation's forces may leave the true cones; where they do not (frictionless
        // contacts, or an optimum on the true cones), σ(f) recomputed with the true magnitudes is
        // an upper bound and the answer is judged like any feasible one.
        let sigma = self.set.sigma(&forces).max(0.0);
        let check = Accuracy::measure(&self.set, unit, &forces, sigma, lower);
        out.status = match (claim, lower) {
            _ if check.within(self.accuracy) => Status::Solved,
            (ClarabelClaim::IterationLimit, _) => Status::IterationLimit,
            (_, Some(_)) if check.feasible_to(self.accuracy) => Status::Approximate,
            // What a relaxation is: a certified lower bound (the LP's dual through the exact
            // oracle, at least the LP's own value σ_outer since h_W ≤ h_{W_outer}) and forces
            // outside the cones.
            (_, Some(_)) if residual <= USABLE => Status::Relaxed,
            _ => Status::NumericalFailure,
        };
        forces.iter_mut().flatten().for_each(|x| *x *= scale);
        out.contacts = self.set.to_contact_forces(&forces);
        match out.status {
            Status::Relaxed => out.sigma = out.lower_bound,
            // Interior-point forces, in the cones only to the accuracy: as for the SOCP, σ(f) is
            // no strict upper bound when solved; an approximate answer reports it as its upper end.
            Status::Approximate => {
                out.sigma = Some(sigma * scale);
                out.upper_bound = out.sigma;
            }
            _ => out.sigma = Some(sigma * scale),
        }
        Ok(())
    }

    fn accuracy(&self) -> f64 {
        self.accuracy
    }
}

impl PreparedGrasp for LpOuterPrepared {
    fn wrench_set(&self) -> &WrenchSet {
        &self.set
    }

    fn solve_into(&mut self, wrench: &Wrench, out: &mut Solution) -> Result<(), SolverError> {
        solve_scaled(self, wrench, out)
    }
}

/// The outer LP over the shared [`Layout`]: equilibrium and forbidden components (zero cone),
/// then per contact its cone facets (or `f1 ≥ 0` when frictionless), `t − f1 ≥ 0` for normal-max,
/// and the ball's tangent half-spaces for the weighted magnitudes (one nonnegative cone).
fn build_outer(set: &WrenchSet, layout: &Layout, k: usize) -> Problem {
    let magnitude = set.magnitude();
    let mut pb = layout.problem();
    layout.push_equilibrium(&mut pb, set);

    for (i, c) in set.contacts().iter().enumerate() {
        let f = |k| layout.force(i, k);
        let spin_weight = if c.mu_spin > 0.0 {
            c.mu / c.mu_spin
        } else {
            0.0
        };
        if c.mu == 0.0 {
            pb.push_row(&[(f(0), -1.0)], 0.0);
        } else {
            // Cone facets ŷᵀ(f2, f3, μ g4/μ_s') ≤ μ f1, multiplied through by μ as in the SOCP.
            for y in unit_directions(k, flatness(c)) {
                pb.push_row(
                    &[
                        (f(0), -c.mu),
                        (f(1), y[0]),
                        (f(2), y[1]),
                        (f(3), y[2] * spin_weight),
                    ],
                    0.0,
                );
            }
        }
        if magnitude == Magnitude::NormalMax {
            pb.push_row(&[(f(0), 1.0), (layout.t(i), -1.0)], 0.0);
        }
        if !magnitude.is_normal() {
            // Ball tangents vᵀx ≤ t_i at the inner LP's cap points, x = (f1, f2, f3, μ g4/μ_s').
            let caps = if c.mu == 0.0 {
                vec![[1.0, 0.0, 0.0, 0.0]]
            } else {
                weighted_cap(k, c.mu, flatness(c))
            };
            for v in caps {
                pb.push_row(
                    &[
                        (f(0), v[0]),
                        (f(1), v[1]),
                        (f(2), v[2]),
                        (f(3), v[3] * spin_weight),
                        (layout.t(i), -1.0),
                    ],
                    0.0,
                );
            }
        }
    }
    pb.close_nonnegative_cone();
    pb
}
