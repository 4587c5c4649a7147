//! Iterative ray shooting: where the ray along the required wrench leaves the grasp wrench set,
//! by the revised simplex method with column generation, the support oracle doing the pricing.
//!
//! σ* is the gauge of `W` at `d` (docs/method.md §2): the master problem is the LP
//!
//! ```text
//!     σ* = min Σ_j λ_j   s.t.  Σ_j λ_j s_j = d,  λ ≥ 0,  s_j ∈ W
//! ```
//!
//! over the (infinitely many) points of `W`. A basis holds six points whose cone contains `d`; its
//! weights give feasible, balanced forces and the upper bound `σ_up = Σ λ_j`; its facet normal
//! `u = B⁻ᵀ1` goes to the oracle, and `h = h_W(u)` certifies `σ_lo = uᵀd / h`, so the relative gap
//! is exactly `h − 1`. While `h > 1 + ε` the support point `s_W(u)` lies beyond the facet and
//! enters the basis. Geometrically: the ray crosses the facet `conv(B)`; the support point beyond
//! it replaces the vertex whose removal keeps the ray crossing. `docs/method.md` §5 derives it, and
//! §6 the Newton polish that finishes most solves.
//!
//! The method stands on [`crate::engine`], as every iterative method does:
//!
//! * [`RayShooting`] / [`RayShootingPrepared`]: the [`ForceDistributor`] / [`PreparedGrasp`]
//!   interface in grasp units — cold solves, warm solves from a given [`Basis`] or from the last
//!   answer, and the in-place `solve_into`, which allocates nothing once its output has room.
//!   Its settings are flat; [`RayShootingSettings::engine`] gives the engine's part.
//! * [`engine::shoot`]: the engine itself, a free function over any
//!   [`SupportOracle`] in scaled coordinates, with a borrowed
//!   [`engine::Workspace`], an explicit [`engine::Start`] and an
//!   [`engine::Observer`]; the polytope hierarchy refines its answers with it too.
//!
//! Every answer is feasible and balances `d` up to rounding (non-negative combinations of support
//! points' forces, or the polish's multiples of maximizers), checked through the oracle before
//! it is reported, and is certified within the reported gap: `upper_bound` is σ of the returned
//! forces, `lower_bound` the best `uᵀd / h_W(u)`. A warm-start basis is checked before it is used
//! ([`Basis::check`]), so a tampered or foreign basis is an error, never an answer.
//!
//! ```
//! use grasp_solvers::{Contact, ForceDistributor, Grasp, Magnitude, PreparedGrasp, RayShooting,
//!     Solution, Status, Wrench};
//!
//! let grasp = Grasp::new(vec![
//!     Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02)?,
//!     Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.02)?,
//! ])?;
//! let mut solver = RayShooting::default().prepare(&grasp, Magnitude::NormalSum)?;
//! // A control loop owns its output and reuses it: no allocation after the first query.
//! let mut out = Solution::with_status(Status::Solved);
//! for k in 0..3 {
//!     let lift = Wrench::new(0.0, 0.0, 1.0 + 0.1 * k as f64, 0.0, 0.0, 0.0);
//!     solver.solve_into(&lift, &mut out)?;
//!     assert_eq!(out.status, Status::Solved);
//!     // σ* = 2|F| under normal-sum (docs/method.md §10), certified within 1e-6.
//!     assert!(out.relative_gap().unwrap() <= 1e-6);
//!     assert!((out.sigma.unwrap() - 2.0 * (1.0 + 0.1 * k as f64)).abs() < 1e-5);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::model::{Grasp, Magnitude, Wrench};
use crate::normalize::Normalized;
use crate::oracle::{SupportOracle, WrenchSet};
use crate::solution::{Solution, SolverError, Status, TraceRow};
use crate::solver::{ForceDistributor, PreparedGrasp};

use crate::engine::{self, EngineSettings, Report, Start, Termination, TraceRecorder, Workspace};
pub use crate::engine::{Basis, POINT_TOLERANCE};

/// Settings of the ray-shooting solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RayShootingSettings {
    /// Certified relative gap `σ_up/σ_lo − 1` at which to stop.
    pub tolerance: f64,
    /// Iteration limit: primal and dual pivots and Newton steps together.
    pub max_iterations: usize,
    /// Refactorize `B⁻¹` from `B` after this many rank-one updates.
    pub refactor_every: usize,
    /// Initial cost of an artificial column in the cold start (per unit of scaled wrench).
    pub big_m: f64,
    /// `PreparedGrasp::solve` warm-starts from the previous answer's basis (a setting of the
    /// prepared solver; [`engine::shoot`] is told its start explicitly).
    pub warm_start: bool,
    /// `PreparedGrasp::solve` records a per-iteration trace (bounds, gap, time), readable with
    /// [`PreparedGrasp::trace`] (a setting of the prepared solver; [`engine::shoot`] takes an
    /// observer).
    pub trace: bool,
    /// Dual smoothing weight α ∈ [0, 1): price at `α π_best + (1 − α) u`, where `π_best` is the
    /// dual point of the best lower bound so far (Wentges, "Weighted Dantzig–Wolfe
    /// decomposition", 1997). 0 prices at the basis normal `u` alone.
    pub dual_smoothing: f64,
    /// Try the Newton polish of the dual once the certified gap is below this (0 disables it).
    pub newton_gap: f64,
    /// Newton steps per polish.
    pub newton_steps: usize,
    /// Polish warm starts too ([`EngineSettings::newton_warm`]). Off by default: along a trajectory the warm basis is usually one
    /// or two pivots from a certified answer, cheaper than Newton steps, and a polished answer
    /// leaves a coarser basis for the next query.
    pub newton_warm: bool,
}

impl Default for RayShootingSettings {
    fn default() -> Self {
        let engine = EngineSettings::default();
        RayShootingSettings {
            tolerance: engine.tolerance,
            max_iterations: engine.max_iterations,
            refactor_every: engine.refactor_every,
            big_m: engine.big_m,
            warm_start: false,
            trace: false,
            dual_smoothing: engine.dual_smoothing,
            newton_gap: engine.newton_gap,
            newton_steps: engine.newton_steps,
            newton_warm: engine.newton_warm,
        }
    }
}

impl RayShootingSettings {
    /// What the engine reads of these settings.
    pub fn engine(&self) -> EngineSettings {
        EngineSettings {
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            refactor_every: self.refactor_every,
            big_m: self.big_m,
            dual_smoothing: self.dual_smoothing,
            newton_gap: self.newton_gap,
            newton_steps: self.newton_steps,
            newton_warm: self.newton_warm,
        }
    }

    /// Checks the ranges (the engine's, named as ray shooting's).
    pub fn validate(&self) -> Result<(), SolverError> {
        self.engine().validate().map_err(|e| match e {
            SolverError::InvalidSettings(m) => {
                SolverError::InvalidSettings(format!("ray-shooting {m}"))
            }
            e => e,
        })
    }
}

/// Ray shooting as the seed paper's time had it (`ray-shooting-paper` in the registry): the
/// baseline its speed claim was made against, as settings of the same engine rather than a copy.
impl RayShootingSettings {
    /// The defaults with the engine's later additions off: no dual smoothing (`dual_smoothing`
    /// 0: each pivot prices once, at the basis normal, so one support point per iteration) and
    /// no Newton polish (`newton_gap` 0: the basis' own forces are the answer). Numerics — the
    /// eta updates, refactorization, Harris' ratio test, the restart on a stall — stay, since they
    /// change no iteration count on a well-conditioned solve, only whether it survives rounding.
    pub fn paper() -> RayShootingSettings {
        RayShootingSettings {
            dual_smoothing: 0.0,
            newton_gap: 0.0,
            ..Default::default()
        }
    }

    /// Whether these settings are a ray shooting of the paper's time ([`Self::paper`] with any
    /// tolerance, limits and numerics).
    pub fn is_paper(&self) -> bool {
        self.dual_smoothing == 0.0 && self.newton_gap == 0.0
    }
}

/// The iterative ray-shooting solver.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RayShooting {
    /// Its settings.
    pub settings: RayShootingSettings,
}

impl RayShooting {
    /// A ray-shooting solver with the given settings.
    pub fn new(settings: RayShootingSettings) -> RayShooting {
        RayShooting { settings }
    }
}

impl ForceDistributor for RayShooting {
    type Prepared = RayShootingPrepared;

    /// No geometric preparation: only the oracle and the workspace are set up.
    fn prepare(
        &self,
        grasp: &Grasp,
        magnitude: Magnitude,
    ) -> Result<RayShootingPrepared, SolverError> {
        self.settings.validate()?;
        let set = WrenchSet::new(grasp, magnitude);
        Ok(RayShootingPrepared::new(set, self.settings))
    }
}

/// Certified gap of the ±axis answers computed at prepare (only their σ upper bounds matter).
const AXIS_TOLERANCE: f64 = 1e-6;

/// A grasp prepared for ray shooting: the oracle, a reusable engine workspace, and the trace.
pub struct RayShootingPrepared {
    set: WrenchSet,
    settings: RayShootingSettings,
    workspace: Workspace,
    trace: Vec<TraceRow>,
}

impl RayShootingPrepared {
    fn new(set: WrenchSet, settings: RayShootingSettings) -> RayShootingPrepared {
        let m = set.contacts().len();
        let mut workspace = Workspace::new(m);
        // The twelve ±axis answers, once per grasp, for the Newton polish's stop (it cancels its
        // leftover residual with them, docs/method.md §6): only where the polish runs, and only
        // for a force-closure grasp (otherwise there are none, and the polish stops as before).
        let engine = settings.engine();
        if engine.newton_gap > 0.0
            && engine.tolerance < 0.01 * engine.newton_gap
            && let Ok(crate::closure::AxisShots::Closure { sigma, forces }) =
                crate::closure::axis_shots(&set, AXIS_TOLERANCE)
        {
            workspace.set_axes(set.fingerprint(), sigma, &forces);
        }
        RayShootingPrepared {
            workspace,
            set,
            settings,
            trace: Vec::new(),
        }
    }

    /// The basis the last solve that found forces ended on (a copy): a warm start for
    /// [`RayShootingPrepared::solve_warm`], here or in another solver prepared for the same grasp
    /// and magnitude.
    pub fn last_basis(&self) -> Option<Basis> {
        self.workspace.previous_basis()
    }

    /// The settings in use.
    pub fn settings(&self) -> &RayShootingSettings {
        &self.settings
    }

    /// Changes the settings (for example the tolerance between queries).
    pub fn set_settings(&mut self, settings: RayShootingSettings) -> Result<(), SolverError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// Solves from the artificial basis, using nothing from earlier queries.
    pub fn solve_cold(&mut self, wrench: &Wrench) -> Result<Solution, SolverError> {
        self.solve_with(wrench, Start::Cold)
    }

    /// Solves starting from `basis` (six points of this grasp's `W`, e.g. a previous answer's
    /// basis or a hierarchy facet), which is checked first: a basis of another grasp or
    /// magnitude, or one whose forces do not produce its points, is an
    /// [`SolverError::InvalidWarmStart`]. Falls back to a cold start if the basis is singular.
    pub fn solve_warm(&mut self, wrench: &Wrench, basis: &Basis) -> Result<Solution, SolverError> {
        self.solve_with(wrench, Start::Basis(basis))
    }

    /// Warm-starts from the last answer's basis when there is one, else starts cold.
    pub fn solve_from_last(&mut self, wrench: &Wrench) -> Result<Solution, SolverError> {
        self.solve_with(wrench, Start::Previous)
    }

    fn solve_with(&mut self, wrench: &Wrench, start: Start) -> Result<Solution, SolverError> {
        let mut out = Solution::with_status(Status::NumericalFailure);
        self.solve_in_place(wrench, start, &mut out)?;
        Ok(out)
    }

    /// The in-place tier: runs the engine from `start` and writes the answer into `out`.
    pub(crate) fn solve_in_place(
        &mut self,
        wrench: &Wrench,
        start: Start,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        let normalized = Normalized::new(&self.set, wrench)?;
        let clock = Instant::now();
        let d = self.set.scale_wrench(&normalized.wrench);
        let engine_settings = self.settings.engine();
        let report = if self.settings.trace {
            let mut recorder = TraceRecorder::new(&mut self.trace);
            engine::shoot(
                &self.set,
                &d,
                start,
                &engine_settings,
                &mut self.workspace,
                &mut recorder,
            )?
        } else {
            self.trace.clear();
            engine::shoot(
                &self.set,
                &d,
                start,
                &engine_settings,
                &mut self.workspace,
                &mut (),
            )?
        };
        // Dual-smoothed pricing can break down on near-degenerate sets (a contact listed twice,
        // issue 16) where plain pricing does not: one cold retry with it off, counted in full.
        let report = if matches!(report.termination, Termination::NumericalFailure)
            && self.settings.dual_smoothing > 0.0
        {
            let plain = RayShootingSettings {
                dual_smoothing: 0.0,
                ..self.settings
            }
            .engine();
            let mut retry = engine::shoot(
                &self.set,
                &d,
                Start::Cold,
                &plain,
                &mut self.workspace,
                &mut (),
            )?;
            retry.iterations += report.iterations;
            retry.oracle_calls += report.oracle_calls;
            retry.lower_bound = retry.lower_bound.max(report.lower_bound);
            retry
        } else {
            report
        };
        self.write(&report, out);
        normalized.restore(&self.set, self.settings.tolerance, out);
        for row in &mut self.trace {
            row.lower_bound = normalized.restore_value(row.lower_bound);
            row.upper_bound = row.upper_bound.map(|x| normalized.restore_value(x));
        }
        out.set_time(clock.elapsed());
        Ok(())
    }

    /// The engine's report and forces as a [`Solution`] in grasp units.
    fn write(&self, report: &Report, out: &mut Solution) {
        out.reset(Status::NumericalFailure);
        report.write_into(&self.set, self.workspace.forces(), out);
    }
}

impl PreparedGrasp for RayShootingPrepared {
    fn wrench_set(&self) -> &WrenchSet {
        &self.set
    }

    fn solve_into(&mut self, wrench: &Wrench, out: &mut Solution) -> Result<(), SolverError> {
        let start = if self.settings.warm_start {
            Start::Previous
        } else {
            Start::Cold
        };
        self.solve_in_place(wrench, start, out)
    }

    fn trace(&self) -> &[TraceRow] {
        &self.trace
    }
}
