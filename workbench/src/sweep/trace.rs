//! Convergence traces: accuracy against iterations for one query, from whichever source a solver
//! offers.
//!
//! * **native** — the solver's own per-iteration record within one solve (ray shooting: after
//!   every pivot and Newton step, the certified bounds so far and the time since the solve
//!   started), for any solver the registry can switch to tracing (`SolverChoice::solve_traced`),
//!   read back through `PreparedGrasp::trace`. [`Tracer`] prepares a separate instance with
//!   tracing on, so the timed solves of the sweep are never slowed by recording.
//! * **budget** — for any solver whose settings have `max_iterations` (clarabel's interior-point
//!   limit for the SOCP and the LPs, the pivot limit of ray shooting): the same query solved again
//!   with `max_iterations = k` for k = 1, 2, …, each solve timed on its own; row k is what the
//!   solver returns when stopped after k iterations, and its time the cost of getting there. New
//!   solvers get it through the registry without any change here.
//!
//! * **facet** — for the polytope hierarchy: its own query observed, through the registry's
//!   traced solve like a native trace (`HierarchyPrepared::answer` with an observer): step 1 the
//!   located facet's query-time certificate (`σ_up` of its forces, `σ_lo = u_Fᵀd / h_W(u_F)`),
//!   then every step of the refinement the timed query runs from that facet (pivots on the
//!   stored inverse, or the Newton polish). It keeps its own name because it says where the
//!   trace starts; a traced instance is prepared apart from the timed one, as for native traces.
//!
//! A trace step records the bounds and σ the solver holds after step k; the sweep adds the true
//! relative error against σ*. The steps of a budget trace run cold, so the sweep records none for
//! warm-started trajectory queries, whose answers depend on the previous query.

use std::time::Instant;

use grasp_solvers::{Grasp, Magnitude, PreparedGrasp, SolverChoice, SolverError, Status, Wrench};
use serde::{Deserialize, Serialize};

/// A duration in µs with nanosecond resolution (so that it prints as `186.867`, not
/// `186.86700000000002`).
pub fn micros(d: std::time::Duration) -> f64 {
    d.as_nanos() as f64 / 1e3
}

/// Where a run's convergence trace comes from (`trace` in a sweep's `[[runs]]`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TraceSource {
    /// Native if the solver has one, else facet for the hierarchy, else budget if it has an
    /// iteration limit, else none.
    #[default]
    Auto,
    /// The solver's own per-iteration record.
    Native,
    /// Re-solves with iteration limits 1, 2, ….
    Budget,
    /// The hierarchy's query traced from its located facet.
    Facet,
    /// No trace.
    Off,
}

/// What a solver holds after one step of a trace.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceStep {
    /// Step number, from 1.
    pub k: usize,
    /// The solver's iteration count at this step (pivots, interior-point iterations, …).
    pub iterations: usize,
    /// Oracle calls so far.
    pub oracle_calls: usize,
    /// The status a solve stopped here returns (budget traces only).
    pub status: Option<Status>,
    /// σ of the forces held (the upper bound for ray shooting).
    pub sigma: Option<f64>,
    /// Certified lower bound.
    pub lower_bound: Option<f64>,
    /// Certified upper bound.
    pub upper_bound: Option<f64>,
    /// Native: time since the solve started; budget: the time of the whole budget-k solve (µs).
    pub time_us: f64,
}

/// Whether a solver records a native per-iteration trace (`SolverChoice::solve_traced`; for
/// the hierarchy the same trace as its facet trace).
pub fn has_native_trace(choice: &SolverChoice) -> bool {
    choice.solve_traced().is_some()
}

/// Whether a method answers from a located facet whose refinement can be traced (the hierarchy).
pub fn has_facet_trace(choice: &SolverChoice) -> bool {
    matches!(choice, SolverChoice::Hierarchy(_))
}

/// A solver instance prepared with its per-solve trace on, so that its timed twin is not slowed.
pub struct Tracer {
    prepared: Box<dyn PreparedGrasp>,
}

impl Tracer {
    /// The tracing twin of `choice`, or `None` if the solver records no trace.
    pub fn prepare(
        choice: &SolverChoice,
        grasp: &Grasp,
        magnitude: Magnitude,
    ) -> Option<Result<Tracer, SolverError>> {
        let traced = choice.solve_traced()?;
        Some(
            traced
                .prepare(grasp, magnitude)
                .map(|prepared| Tracer { prepared }),
        )
    }

    /// Solves `d` and returns the steps it recorded.
    pub fn solve(&mut self, d: &Wrench) -> Result<Vec<TraceStep>, SolverError> {
        self.prepared.solve(d)?;
        Ok(self
            .prepared
            .trace()
            .iter()
            .enumerate()
            .map(|(i, row)| TraceStep {
                k: i + 1,
                iterations: row.iteration,
                oracle_calls: row.oracle_calls,
                status: None,
                sigma: row.upper_bound,
                lower_bound: (row.lower_bound > 0.0).then_some(row.lower_bound),
                upper_bound: row.upper_bound,
                time_us: row.time_us,
            })
            .collect())
    }
}

/// Budget traces of one solver on one grasp: instances with iteration limits 1, 2, …, prepared
/// on first use and kept for the grasp's other queries.
pub struct BudgetTracer {
    choice: SolverChoice,
    grasp: Grasp,
    magnitude: Magnitude,
    by_budget: Vec<Option<Box<dyn PreparedGrasp>>>,
}

impl BudgetTracer {
    /// A budget tracer for `choice` on `grasp`.
    pub fn new(choice: SolverChoice, grasp: &Grasp, magnitude: Magnitude) -> BudgetTracer {
        BudgetTracer {
            choice,
            grasp: grasp.clone(),
            magnitude,
            by_budget: Vec::new(),
        }
    }

    /// Solves `d` with iteration limits 1, 2, … up to `steps`, stopping once the limit no longer
    /// binds (the solver stopped on its own before using it all): larger limits would repeat that
    /// answer.
    pub fn solve(&mut self, d: &Wrench, steps: usize) -> Result<Vec<TraceStep>, SolverError> {
        // Grown as the steps run (most stop long before `steps`), never reserved up front.
        let mut out = Vec::new();
        for k in 1..=steps {
            if self.by_budget.len() < k {
                self.by_budget.resize_with(k, || None);
            }
            if self.by_budget[k - 1].is_none() {
                let mut settings = self.choice.settings_json();
                settings["max_iterations"] = serde_json::json!(k);
                let choice = SolverChoice::with_settings(self.choice.kind(), &settings)?;
                self.by_budget[k - 1] = Some(choice.prepare(&self.grasp, self.magnitude)?);
            }
            let prepared = self.by_budget[k - 1].as_mut().expect("prepared above");
            let start = Instant::now();
            let sol = prepared.solve(d)?;
            let time_us = micros(start.elapsed());
            out.push(TraceStep {
                k,
                iterations: sol.iterations,
                oracle_calls: sol.oracle_calls,
                status: Some(sol.status),
                sigma: sol.sigma,
                lower_bound: sol.lower_bound,
                upper_bound: sol.upper_bound,
                time_us,
            });
            // The limit binds while the solver uses all of it (whatever status it then claims:
            // a solver stopped by its limit may still call its iterate solved); a solve that
            // stops before its limit is what every larger limit returns.
            let binds = sol.iterations >= k;
            if !binds {
                break;
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use grasp_solvers::random::{GraspSampler, wrench_directions};
    use grasp_solvers::{CommonSettings, ForceDistributor, HierarchySettings};
    use rand::SeedableRng;

    #[test]
    fn native_and_budget_traces_converge_to_the_answer() {
        let grasp = GraspSampler::default()
            .sample_many(2, 1)
            .unwrap()
            .remove(0)
            .grasp;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let d = wrench_directions(&grasp, 1, &mut rng)[0];
        let m = Magnitude::NormalSum;
        let star = grasp_solvers::Socp::new(grasp_solvers::SocpSettings::reference())
            .prepare(&grasp, m)
            .unwrap()
            .solve(&d)
            .unwrap()
            .sigma
            .unwrap();
        let rs = SolverChoice::new(
            grasp_solvers::SolverKind::RayShooting,
            &CommonSettings::default(),
        )
        .unwrap();
        let steps = Tracer::prepare(&rs, &grasp, m)
            .unwrap()
            .unwrap()
            .solve(&d)
            .unwrap();
        let last = steps.last().unwrap();
        assert!(
            (last.upper_bound.unwrap() / star - 1.0).abs() < 1e-5,
            "{last:?} {star}"
        );
        // Certified bounds bracket σ* at every step.
        for s in &steps {
            if let Some(lo) = s.lower_bound {
                assert!(lo <= star * (1.0 + 1e-8), "{s:?}");
            }
            if let Some(up) = s.upper_bound {
                assert!(up >= star * (1.0 - 1e-8), "{s:?}");
            }
        }
        let socp =
            SolverChoice::new(grasp_solvers::SolverKind::Socp, &CommonSettings::default()).unwrap();
        let steps = BudgetTracer::new(socp, &grasp, m).solve(&d, 50).unwrap();
        // The limit binds until clarabel converges, then the trace stops: its last step is the
        // unlimited solve's answer.
        assert!(steps.len() > 3 && steps.len() < 50, "{}", steps.len());
        assert!(steps.last().unwrap().iterations < steps.last().unwrap().k);
        assert_eq!(steps[0].status, Some(Status::IterationLimit));
        assert!(steps[0].iterations <= 1);
        let last = steps.last().unwrap();
        assert_eq!(last.status, Some(Status::Solved));
        assert!((last.sigma.unwrap() / star - 1.0).abs() < 1e-6);
    }

    #[test]
    fn facet_traces_start_at_the_located_facet_and_reach_the_tolerance() {
        let grasp = GraspSampler::default()
            .sample_many(3, 1)
            .unwrap()
            .remove(0)
            .grasp;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for m in [Magnitude::NormalSum, Magnitude::NormalMax] {
            let mut socp = grasp_solvers::Socp::new(grasp_solvers::SocpSettings::reference())
                .prepare(&grasp, m)
                .unwrap();
            let choice = SolverChoice::Hierarchy(HierarchySettings {
                epsilon: Some(0.5),
                ..HierarchySettings::default()
            });
            let mut tracer = Tracer::prepare(&choice, &grasp, m).unwrap().unwrap();
            for d in wrench_directions(&grasp, 5, &mut rng) {
                let star = socp.solve(&d).unwrap().sigma.unwrap();
                let steps = tracer.solve(&d).unwrap();
                // Step 0 is the facet's certificate: a gap of at most the build's target (ε).
                let first = &steps[0];
                assert_eq!(first.iterations, 0);
                let gap0 = first.upper_bound.unwrap() / first.lower_bound.unwrap() - 1.0;
                assert!(gap0 <= 0.5 + 1e-9, "{m} {first:?}");
                for s in &steps {
                    if let (Some(lo), Some(up)) = (s.lower_bound, s.upper_bound) {
                        assert!(
                            lo <= star * (1.0 + 1e-8) && up >= star * (1.0 - 1e-8),
                            "{m} {s:?} {star}"
                        );
                    }
                }
                let last = steps.last().unwrap();
                let gap = last.upper_bound.unwrap() / last.lower_bound.unwrap() - 1.0;
                assert!(gap <= 1e-6 * (1.0 + 1e-9), "{m}: {last:?}");
            }
        }
        // Only the hierarchy has one.
        let socp =
            SolverChoice::new(grasp_solvers::SolverKind::Socp, &CommonSettings::default()).unwrap();
        assert!(Tracer::prepare(&socp, &grasp, Magnitude::NormalSum).is_none());
    }
}
