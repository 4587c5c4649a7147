//! The hierarchy as a method: [`HierarchyMethod`] (the registry's entry, which builds per grasp),
//! [`HierarchyPrepared`] (the [`PreparedGrasp`]: locate, certify, refine — by Newton first from
//! the per-leaf dual model or from the facet, or through the engine from the located facet, as
//! [`Refine`] chooses per magnitude and tolerance — observed step by step when asked), its
//! [`QueryCounters`], and [`solve_batch`].

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::engine::newton::{self, ContactRole};
use crate::engine::{
    self, ANSWER_CONE, ANSWER_RESIDUAL, Counted, EngineSettings, Observer, Progress, Start,
    TraceRecorder, Workspace,
};
use crate::model::{Grasp, Magnitude, Wrench};
use crate::normalize::Normalized;
use crate::oracle::{DualBound, SupportOracle, WrenchSet};
use crate::solution::{Solution, SolverError, Status, TraceRow};
use crate::solver::{ForceDistributor, PreparedGrasp};
use crate::verify::verify_scaled;

use super::query::Certified;
use super::{Hierarchy, HierarchySettings, Locator, QueryWorkspace, build};

/// The hierarchy as a method of the registry: builds (or is given) a hierarchy per grasp.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HierarchyMethod {
    /// Its settings.
    pub settings: HierarchySettings,
}

impl HierarchyMethod {
    /// The method with the given settings.
    pub fn new(settings: HierarchySettings) -> HierarchyMethod {
        HierarchyMethod { settings }
    }
}

impl ForceDistributor for HierarchyMethod {
    type Prepared = HierarchyPrepared;

    /// Builds the hierarchy in memory (see [`build()`]).
    fn prepare(
        &self,
        grasp: &Grasp,
        magnitude: Magnitude,
    ) -> Result<HierarchyPrepared, SolverError> {
        let hierarchy = build(grasp, magnitude, &self.settings)?;
        HierarchyPrepared::new(Arc::new(hierarchy), self.settings)
    }
}

/// How a located facet whose gap exceeds the tolerance is refined (docs/method.md §7.6). Every
/// path ends with an answer certified the same way (forces checked through the oracle, the lower
/// bound from the oracle); they differ in speed only, and a failed Newton start falls back to the
/// engine from the facet.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Refine {
    /// Chosen per magnitude and tolerance from measurement ([`Refine::choose`]).
    #[default]
    Auto,
    /// The engine's pivots from the facet's basis and stored inverse, handing over to the Newton
    /// polish below `newton_below`.
    Pivots,
    /// The Newton polish straight from the facet: from `u_F / h_W(u_F)`, with the roles the
    /// facet's forces name.
    NewtonFacet,
    /// The Newton polish from the per-leaf dual model's start `u* + J δ`, with the roles at the
    /// leaf's centre ([`DualModel`](super::DualModel)); leaves without a model start from the facet.
    NewtonModel,
}

impl Refine {
    /// Every choice.
    pub const ALL: [Refine; 4] = [
        Refine::Auto,
        Refine::Pivots,
        Refine::NewtonFacet,
        Refine::NewtonModel,
    ];

    /// The name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Refine::Auto => "auto",
            Refine::Pivots => "pivots",
            Refine::NewtonFacet => "newton-facet",
            Refine::NewtonModel => "newton-model",
        }
    }

    /// The path taken for `magnitude` at `tolerance` (never `Auto`). `Auto` takes the dual model
    /// where it paid both hot and in the benchmark (issue 17: "if it can be made to pay cold as
    /// well as hot"), and elsewhere keeps the session start's path; measured in
    /// results/2026-12-17-dualmodel (4 contacts; ray shooting / hierarchy in-process hot, and in
    /// `graspbench bench` with the SOCP interleaved):
    ///
    /// * max magnitudes below `newton_below`: Newton from the dual model (`normal-max` 1e-6: 1.86×
    ///   hot and 1.23× in the benchmark, against the pivots' 1.31× and 1.03×);
    /// * sum magnitudes below `newton_below`: Newton from the facet (`normal-sum` 1e-6: the model
    ///   1.93× hot against 1.75×, but level in the benchmark, 1.36× against 1.35×);
    /// * at and above `newton_below`: the engine's pivots (`normal-max` 1e-2: the model 1.93× hot
    ///   against 1.63×, level in the benchmark, 1.11× both; `normal-sum` 1e-2: within noise).
    ///
    /// [`Refine::NewtonModel`] asks for the model everywhere.
    pub fn choose(self, magnitude: Magnitude, tolerance: f64, newton_below: f64) -> Refine {
        match self {
            Refine::Auto if tolerance >= newton_below => Refine::Pivots,
            Refine::Auto if magnitude.is_sum() => Refine::NewtonFacet,
            Refine::Auto => Refine::NewtonModel,
            other => other,
        }
    }

    /// Whether a hierarchy made for `magnitude` with `settings` computes the dual model: when
    /// its refinement at the settings' tolerance takes it ([`Refine::choose`]). A hierarchy
    /// queried later at another tolerance whose path is the model but which has none starts
    /// Newton from the facet instead.
    pub fn uses_model(magnitude: Magnitude, settings: &super::HierarchySettings) -> bool {
        settings
            .refine
            .choose(magnitude, settings.tolerance, settings.newton_below)
            == Refine::NewtonModel
    }
}

impl std::fmt::Display for Refine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Refine {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Refine::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown refinement '{s}' (expected auto, pivots, newton-facet or newton-model)"
                )
            })
    }
}

/// Answers many wrenches for one hierarchy at once, spread over rayon's threads (each thread
/// with its own [`HierarchyPrepared`]); with [`Locator::Scan`] each chunk is located by one
/// blocked product of the leaf normals with its wrenches ([`Hierarchy::scan_leaves_batch`]).
/// `out[j]` answers `wrenches[j]`; `settings.warm_start` is ignored (the order of a batch is not a
/// trajectory).
pub fn solve_batch(
    hierarchy: &Arc<Hierarchy>,
    settings: &HierarchySettings,
    wrenches: &[Wrench],
    out: &mut [Solution],
) -> Result<(), SolverError> {
    use rayon::prelude::*;
    if wrenches.len() != out.len() {
        return Err(SolverError::InvalidSettings(format!(
            "batch of {} wrenches with {} answers",
            wrenches.len(),
            out.len()
        )));
    }
    let settings = HierarchySettings {
        warm_start: false,
        ..*settings
    };
    settings.validate()?;
    const CHUNK: usize = 64;
    out.par_chunks_mut(CHUNK)
        .zip(wrenches.par_chunks(CHUNK))
        .try_for_each_init(
            || HierarchyPrepared::new(Arc::clone(hierarchy), settings),
            |prepared, (answers, ws)| {
                let p = prepared.as_mut().map_err(|e| e.clone())?;
                if settings.locator == Locator::Scan {
                    let set = hierarchy.wrench_set();
                    let mut ds = [[0.0; 6]; CHUNK];
                    let mut leaves = [0u32; CHUNK];
                    for (d, w) in ds.iter_mut().zip(ws) {
                        *d = set.scale_wrench(w).into();
                    }
                    hierarchy.scan_leaves_batch(&ds[..ws.len()], &mut leaves[..ws.len()]);
                    let visited = hierarchy.leaf_count() as u32;
                    for ((w, a), &leaf) in ws.iter().zip(answers.iter_mut()).zip(&leaves) {
                        p.answer_located(w, Some((leaf, visited)), &mut (), a)?;
                    }
                } else {
                    for (w, a) in ws.iter().zip(answers.iter_mut()) {
                        p.solve_into(w, a)?;
                    }
                }
                Ok(())
            },
        )
}

/// Counters of what the queries of one prepared hierarchy did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct QueryCounters {
    /// Queries answered.
    pub queries: usize,
    /// Answers refined by the Newton polish from the located facet.
    pub newton: usize,
    /// Answers refined by the engine from the located facet without reaching its Newton polish.
    pub pivots: usize,
    /// Newton-first refinements (from the facet or the dual model) that failed and went on to
    /// the engine.
    pub newton_failed: usize,
    /// Locations that needed the plateau step.
    pub plateau: usize,
    /// Locations that fell back to a scan of the leaves.
    pub scans: usize,
    /// Answers that failed certification at the located facet and were ray-shot cold instead.
    pub fallbacks: usize,
    /// Wrenches outside the polytope's cone (a grasp that is not force closure): proven
    /// infeasible by the facet's normal, or answered by cold ray shooting (docs/method.md §7.8).
    pub outside_cone: usize,
    /// Of those, the ones the facet's normal proved infeasible with one oracle call.
    pub cone_certificates: usize,
    /// Answers by cold ray shooting because the wrench set has no interior (no polytope,
    /// [`Shape::Engine`](super::Shape::Engine)).
    pub engine: usize,
}

/// What a failed Newton-first refinement leaves: its steps, and its best certified dual point
/// (`h_W = 1`) with that certificate's lower bound `uᵀd`, the engine's first lower bound and
/// smoothing centre when it beats the facet's.
#[derive(Debug, Clone, Copy)]
struct Failed {
    steps: usize,
    dual: Wrench,
    lower: f64,
}

/// Scratch of the refinement, sized for one grasp.
struct Refinement {
    settings: EngineSettings,
    engine: Workspace,
    /// A leaf's vertices, their forces and its inverse, for [`Start::Factored`].
    cols: nalgebra::Matrix6<f64>,
    column_forces: Vec<[f64; 4]>,
    inverse: nalgebra::Matrix6<f64>,
    /// The refinement's path at this tolerance ([`Refine::choose`]): Newton first (from the
    /// facet or the dual model, see [`Refinement::newton_first`]), the engine only when that
    /// fails; or the engine alone.
    path: Refine,
    newton: newton::Workspace,
    roles: Vec<ContactRole>,
    carried: Vec<f64>,
    /// Newton steps and role changes ([`newton::Stop::revisions`]) of a Newton-first start
    /// ([`first_newton_budget`]).
    first_steps: usize,
    first_revisions: usize,
}

/// Role changes a Newton-first start of a sum magnitude may make inside the polish, and its
/// Newton steps (docs/method.md §7.6, results/2026-12-17-tail).
pub const SUM_FIRST_REVISIONS: usize = newton::REVISIONS;
/// See [`SUM_FIRST_REVISIONS`].
pub const SUM_FIRST_STEPS: usize = 12;

/// The Newton steps and role changes of a Newton-first start for `magnitude`, with `steps` the
/// engine's polish limit: measured on the benchmark's draw (results/2026-12-17-tail, 4 contacts,
/// 1e-6): for the sum magnitudes (Newton from the facet), role changes and 12 steps raise the
/// starts that succeed from 91% to 96% and cut the p99.9 of the iterations from 40 to 30 (in
/// `graspbench bench`) and of the in-process hot time by about 14%, the medians level; for the
/// max magnitudes (Newton from the dual model) they raised the successes from 72% to 80–86% in
/// exploratory runs, but the starts that still fail then cost more than the rescued ones save
/// (hot mean +5%, p99.9 +20%), so those keep the engine's steps and no role changes.
pub fn first_newton_budget(magnitude: Magnitude, steps: usize) -> (usize, usize) {
    if magnitude.is_sum() {
        (SUM_FIRST_STEPS.max(steps), SUM_FIRST_REVISIONS)
    } else {
        (steps, 0)
    }
}

impl Refinement {
    /// The roles the located facet's forces name (`facet_forces`, with its σ and gap), into
    /// `self.roles`: the start of Newton from the facet.
    fn facet_roles(&mut self, set: &WrenchSet, facet_forces: &[[f64; 4]], cert: &Certified) {
        let normal = set.magnitude().is_normal();
        for (w, (c, f)) in self
            .carried
            .iter_mut()
            .zip(set.contacts().iter().zip(facet_forces))
        {
            *w = c.magnitude(f, normal);
        }
        ContactRole::guess(
            set.magnitude(),
            &self.carried,
            cert.upper,
            cert.gap,
            &mut self.roles,
        );
    }

    /// The Newton polish straight from a start near the optimum — the located facet's
    /// certificate's dual point `u_F / h_W(u_F)` with the roles its forces name
    /// ([`Refinement::facet_roles`]), or the dual model's — with the roles in `self.roles`, σ
    /// `sigma` as the initial shared multiplier and the facet's certificate as the first lower
    /// bound, stopping once the forces (their residual cancelled with the ±axis answers) certify
    /// the tolerance. `(σ, lower, steps)` when the polished forces, left in `self.newton`,
    /// certify it and pass the engine's answer checks (equilibrium and cones, recomputed through
    /// the oracle); otherwise the Newton steps spent, and the caller refines by the engine as
    /// before.
    fn newton_first(
        &mut self,
        oracle: &Counted<WrenchSet>,
        d: &Wrench,
        start: &Wrench,
        sigma: f64,
        cert: &Certified,
        axes: Option<newton::AxisForces<'_>>,
    ) -> Result<(f64, f64, usize), Failed> {
        let nothing = Failed {
            steps: 0,
            dual: *start,
            lower: 0.0,
        };
        let set = oracle.as_wrench_set().ok_or(nothing)?;
        let tolerance = self.settings.tolerance;
        let stop = newton::Stop {
            axes,
            revisions: self.first_revisions,
            ..newton::Stop::certifying(tolerance, cert.lower, 0.5 * ANSWER_RESIDUAL)
        };
        let p = newton::polish(
            oracle,
            d,
            start,
            &self.roles,
            sigma,
            self.first_steps,
            &stop,
            &mut self.newton,
        )
        .ok_or(nothing)?;
        let lower = p.lower.max(cert.lower);
        let failed = Failed {
            steps: p.steps,
            dual: p.dual,
            lower: p.lower,
        };
        let sigma = p
            .sigma
            .filter(|&s| s <= lower * (1.0 + tolerance))
            .ok_or(failed)?;
        let check = verify_scaled(set, d, self.newton.forces());
        if check.residual <= ANSWER_RESIDUAL && check.cone_violation <= ANSWER_CONE {
            Ok((sigma, lower, p.steps))
        } else {
            Err(failed)
        }
    }

    /// Cold ray shooting, which needs nothing from the structure: the answer to a query the
    /// structure cannot certify, or whose refinement from the located facet stalls.
    fn cold<V: Observer + ?Sized>(
        &mut self,
        set: &WrenchSet,
        d: &Wrench,
        observer: &mut V,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        let report = engine::shoot(
            set,
            d,
            Start::Cold,
            &self.settings,
            &mut self.engine,
            observer,
        )?;
        report.write_into(set, self.engine.forces(), out);
        Ok(())
    }
}

/// A grasp prepared with a hierarchy: the shared structure, a query workspace, the refinement's
/// scratch, and the previous answer's facet (trajectory mode). After the first query, a query
/// allocates nothing.
pub struct HierarchyPrepared {
    hierarchy: Arc<Hierarchy>,
    settings: HierarchySettings,
    workspace: QueryWorkspace,
    refinement: Refinement,
    last_leaf: Option<u32>,
    counters: QueryCounters,
    trace: Vec<TraceRow>,
}

impl HierarchyPrepared {
    /// Queries `hierarchy` with `settings`' query part (tolerance, locator, trajectory mode,
    /// refinement pivot limit).
    pub fn new(
        hierarchy: Arc<Hierarchy>,
        settings: HierarchySettings,
    ) -> Result<HierarchyPrepared, SolverError> {
        settings.validate()?;
        let m = hierarchy.wrench_set().contact_count();
        // The engine polishes (warm, from the facet) only below `newton_below`: above it, the
        // few pivots to the tolerance cost less than Newton steps.
        let defaults = EngineSettings::default();
        let refine = EngineSettings {
            tolerance: settings.tolerance,
            max_iterations: settings.max_iterations,
            newton_warm: true,
            newton_gap: if settings.tolerance < settings.newton_below {
                defaults.newton_gap
            } else {
                0.0
            },
            ..defaults
        };
        refine.validate().map_err(|e| match e {
            SolverError::InvalidSettings(m) => {
                SolverError::InvalidSettings(format!("hierarchy refinement {m}"))
            }
            e => e,
        })?;
        // The engine's polish cancels its residual with the hierarchy's ±axis answers (a force
        // closure hierarchy has them; a cone or engine hierarchy polishes without).
        let mut engine = Workspace::new(m);
        if let Some(axes) = hierarchy.axis_forces() {
            engine.set_axes(
                hierarchy.wrench_set().fingerprint(),
                axes.sigma,
                axes.forces,
            );
        }
        // The path at this tolerance, from measurement (results/2026-12-17-dualmodel).
        let path = settings.refine.choose(
            hierarchy.wrench_set().magnitude(),
            settings.tolerance,
            settings.newton_below,
        );
        let (first_steps, first_revisions) =
            first_newton_budget(hierarchy.wrench_set().magnitude(), refine.newton_steps);
        Ok(HierarchyPrepared {
            workspace: QueryWorkspace::new(m),
            refinement: Refinement {
                settings: refine,
                engine,
                cols: nalgebra::Matrix6::zeros(),
                column_forces: vec![[0.0; 4]; 6 * m],
                inverse: nalgebra::Matrix6::zeros(),
                path,
                newton: newton::Workspace::new(m),
                roles: vec![ContactRole::Idle; m],
                carried: vec![0.0; m],
                first_steps,
                first_revisions,
            },
            hierarchy,
            settings,
            last_leaf: None,
            counters: QueryCounters::default(),
            trace: Vec::new(),
        })
    }

    /// The hierarchy queried.
    pub fn hierarchy(&self) -> &Arc<Hierarchy> {
        &self.hierarchy
    }

    /// What the queries so far did.
    pub fn counters(&self) -> &QueryCounters {
        &self.counters
    }

    /// Forgets the previous answer's facet (the next trajectory query starts from the seeds).
    pub fn reset_trajectory(&mut self) {
        self.last_leaf = None;
    }
}

impl PreparedGrasp for HierarchyPrepared {
    fn wrench_set(&self) -> &WrenchSet {
        self.hierarchy.wrench_set()
    }

    fn solve_into(&mut self, wrench: &Wrench, out: &mut Solution) -> Result<(), SolverError> {
        if self.settings.trace_queries {
            let mut rows = std::mem::take(&mut self.trace);
            let result = self.answer_located(wrench, None, &mut TraceRecorder::new(&mut rows), out);
            self.trace = rows;
            result
        } else {
            self.trace.clear();
            self.answer_located(wrench, None, &mut (), out)
        }
    }

    fn trace(&self) -> &[TraceRow] {
        &self.trace
    }
}

/// Passes the engine's progress on with the certificate's oracle call counted, so that a query's
/// trace counts its calls as its [`Solution`] does.
struct AfterCertificate<'a, V: ?Sized> {
    observer: &'a mut V,
    calls: usize,
}

impl<V: Observer + ?Sized> Observer for AfterCertificate<'_, V> {
    #[inline]
    fn observe(&mut self, progress: &Progress) {
        self.observer.observe(&Progress {
            oracle_calls: progress.oracle_calls + self.calls,
            ..*progress
        });
    }
}

impl HierarchyPrepared {
    /// Answers `wrench` into `out` as [`PreparedGrasp::solve_into`] does, with `observer` seeing
    /// the query: step 0 is the query-time certificate of the located facet (its σ as the upper
    /// bound, `u_Fᵀd / h_W(u_F)` as the lower, one oracle call), then every step of the engine's
    /// refinement when the facet's gap is above the tolerance. A query the structure cannot
    /// certify is ray-shot cold, observed from its first engine step.
    pub fn answer<V: Observer + ?Sized>(
        &mut self,
        wrench: &Wrench,
        observer: &mut V,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        self.answer_located(wrench, None, observer, out)
    }

    /// [`HierarchyPrepared::answer`], located by the settings' locator, or from `guess` (a leaf
    /// and the facets visited to find it, e.g. from a batch scan) when given.
    fn answer_located<V: Observer + ?Sized>(
        &mut self,
        wrench: &Wrench,
        guess: Option<(u32, u32)>,
        observer: &mut V,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        // At unit scale (exactly, by a power of two), and the answer and what the observer sees
        // brought back to the caller's.
        let normalized = Normalized::new(self.hierarchy.wrench_set(), wrench)?;
        let mut restored = Restored {
            observer,
            normalized: &normalized,
        };
        self.answer_normalized(&normalized.wrench, guess, &mut restored, out)?;
        normalized.restore(self.hierarchy.wrench_set(), self.settings.tolerance, out);
        Ok(())
    }

    fn answer_normalized<V: Observer + ?Sized>(
        &mut self,
        wrench: &Wrench,
        guess: Option<(u32, u32)>,
        observer: &mut V,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        let start_time = Instant::now();
        let h: &Hierarchy = &self.hierarchy;
        let set = h.wrench_set();
        let d = set.scale_wrench(wrench);
        let d6: [f64; 6] = d.into();
        self.counters.queries += 1;
        out.reset(Status::Solved);
        if d6.iter().all(|x| *x == 0.0) {
            out.sigma = Some(0.0);
            out.lower_bound = Some(0.0);
            out.upper_bound = Some(0.0);
            self.workspace.forces.iter_mut().for_each(|f| *f = [0.0; 4]);
            set.write_contact_forces(&self.workspace.forces, &mut out.contacts);
            observer.observe(&Progress {
                iterations: 0,
                oracle_calls: 0,
                lower_bound: 0.0,
                upper_bound: Some(0.0),
            });
            out.set_time(start_time.elapsed());
            return Ok(());
        }
        if h.shape() == super::Shape::Engine {
            // No interior, no polytope: the engine answers (and certifies) every wrench.
            self.counters.engine += 1;
            self.refinement.cold(set, &d, observer, out)?;
            out.set_time(start_time.elapsed());
            return Ok(());
        }
        let from = if self.settings.warm_start {
            self.last_leaf
        } else {
            None
        };
        let located = match guess {
            Some((leaf, visited)) => h.finish_location(&d6, leaf, visited, true),
            None => h.locate(&d6, self.settings.locator, from),
        };
        if let Some(loc) = located.as_ref().filter(|loc| loc.outside) {
            // Outside the polytope's cone: the facet's normal `a` through the origin proves `d`
            // infeasible when `h_W(a) ≈ 0 < aᵀd` (the oracle checks it); otherwise `d` may be
            // feasible beyond the inner cone, and the engine answers from cold.
            self.counters.outside_cone += 1;
            self.last_leaf = Some(loc.leaf);
            out.facets_visited = loc.visited as usize;
            let u = Wrench::from(h.leaf_normals[loc.leaf as usize]) / super::structure::CONE_SCALE;
            let bound = DualBound::of(set, &u, &d);
            if bound.proves_infeasible() {
                self.counters.cone_certificates += 1;
                out.status = Status::Infeasible;
                out.oracle_calls = 1;
                out.set_certificate(&set.grasp().frame().direction_to_grasp_units(&u));
                observer.observe(&Progress {
                    iterations: 0,
                    oracle_calls: 1,
                    lower_bound: 0.0,
                    upper_bound: None,
                });
            } else {
                out.oracle_calls = 1;
                self.refinement
                    .cold(set, &d, &mut AfterCertificate { observer, calls: 1 }, out)?;
            }
            out.set_time(start_time.elapsed());
            return Ok(());
        }
        let certified = located
            .as_ref()
            .and_then(|loc| h.certify(&d6, loc, &mut self.workspace));
        let (Some(loc), Some(cert)) = (located, certified) else {
            // A defect of the structure (or a wrench it cannot certify): cold ray shooting,
            // which needs nothing from it.
            self.counters.fallbacks += 1;
            self.last_leaf = None;
            self.refinement.cold(set, &d, observer, out)?;
            out.set_time(start_time.elapsed());
            return Ok(());
        };
        if loc.plateau_steps > 0 {
            self.counters.plateau += 1;
        }
        if loc.scanned && self.settings.locator != Locator::Scan {
            self.counters.scans += 1;
        }
        self.last_leaf = Some(loc.leaf);
        out.facets_visited = loc.visited as usize;
        out.located_gap = Some(cert.gap);
        out.oracle_calls = 1;
        observer.observe(&Progress {
            iterations: 0,
            oracle_calls: 1,
            lower_bound: cert.lower.min(cert.upper),
            upper_bound: Some(cert.upper),
        });
        let tolerance = self.settings.tolerance;
        if cert.gap <= tolerance {
            // The hierarchy's own answer, certified.
            out.sigma = Some(cert.upper);
            out.upper_bound = Some(cert.upper);
            out.lower_bound = Some(cert.lower.min(cert.upper));
            set.write_contact_forces(&self.workspace.forces, &mut out.contacts);
            out.set_time(start_time.elapsed());
            return Ok(());
        }
        let r = &mut self.refinement;
        let dual = Wrench::from(h.leaf_normals[loc.leaf as usize]) / cert.support;
        let mut attempt_steps = 0;
        // The engine's first lower bound and smoothing centre: the facet's certificate, or a
        // failed Newton start's best certificate when that is better.
        let (mut dual, mut lower) = (dual, cert.lower);
        // Newton first (docs/method.md §7.6): from the dual model's start for the located leaf
        // when asked and it has one, else from the facet; the engine if it fails.
        // (`path` is never `Auto`: `Refine::choose` resolved it when the grasp was prepared.)
        let from_facet = |r: &mut Refinement| {
            r.facet_roles(set, &self.workspace.forces, &cert);
            (dual, cert.upper)
        };
        let start = match r.path {
            Refine::Pivots | Refine::Auto => None,
            Refine::NewtonFacet => Some(from_facet(r)),
            Refine::NewtonModel => {
                let mut u0 = Wrench::zeros();
                let model = h.dual_model().start(
                    set.magnitude().is_sum(),
                    loc.leaf,
                    &loc.weights,
                    &mut u0,
                    &mut r.roles,
                );
                Some(model.map_or_else(|| from_facet(r), |sigma| (u0, sigma)))
            }
        };
        if let Some((u0, sigma)) = start {
            let counted = Counted::new(set);
            let polished = r.newton_first(&counted, &d, &u0, sigma, &cert, h.axis_forces());
            out.oracle_calls += counted.calls();
            match polished {
                Ok((sigma, lower, steps)) => {
                    let lower = lower.min(sigma);
                    out.iterations = steps;
                    out.sigma = Some(sigma);
                    out.upper_bound = Some(sigma);
                    out.lower_bound = Some(lower);
                    set.write_contact_forces(r.newton.forces(), &mut out.contacts);
                    observer.observe(&Progress {
                        iterations: steps,
                        oracle_calls: out.oracle_calls,
                        lower_bound: lower,
                        upper_bound: Some(sigma),
                    });
                    self.counters.newton += 1;
                    out.set_time(start_time.elapsed());
                    return Ok(());
                }
                Err(failed) => {
                    attempt_steps = failed.steps;
                    self.counters.newton_failed += 1;
                    if failed.lower > lower {
                        (dual, lower) = (failed.dual, failed.lower);
                    }
                }
            }
        }
        // Refine: the engine from the located facet, its basis and stored inverse, with the
        // facet's certificate as the first lower bound (docs/method.md §7.6).
        h.leaf_factored(loc.leaf, &mut r.cols, &mut r.column_forces, &mut r.inverse);
        let calls = out.oracle_calls;
        let report = engine::shoot(
            set,
            &d,
            Start::Factored(engine::Factored {
                points: &r.cols,
                forces: &r.column_forces,
                inverse: &r.inverse,
                dual,
            }),
            &r.settings,
            &mut r.engine,
            &mut AfterCertificate { observer, calls },
        )?;
        if report.polished {
            self.counters.newton += 1;
        } else {
            self.counters.pivots += 1;
        }
        report.write_into(set, self.refinement.engine.forces(), out);
        out.iterations += attempt_steps;
        if matches!(out.status, Status::Stalled | Status::NumericalFailure) {
            // A refinement that stalls from the located facet (a facet that fits the set badly,
            // as in a forged file) falls back to a cold solve, which needs nothing from the
            // structure; what the location visited stays reported.
            self.counters.fallbacks += 1;
            self.last_leaf = None;
            let (visited, located, calls) = (out.facets_visited, out.located_gap, out.oracle_calls);
            out.reset(Status::NumericalFailure);
            out.facets_visited = visited;
            out.located_gap = located;
            out.oracle_calls = calls;
            self.refinement.cold(set, &d, observer, out)?;
        }
        if let (Some(lo), Some(up)) = (out.lower_bound, out.upper_bound)
            && lower > lo
        {
            // An earlier certificate may be the better one.
            out.lower_bound = Some(lower.min(up));
        }
        out.set_time(start_time.elapsed());
        Ok(())
    }
}

/// What an observer of a normalized query sees, in the caller's units: the bounds multiplied
/// back by the normalization's power of two.
struct Restored<'a, V: ?Sized> {
    observer: &'a mut V,
    normalized: &'a Normalized,
}

impl<V: Observer + ?Sized> Observer for Restored<'_, V> {
    fn observe(&mut self, p: &Progress) {
        self.observer.observe(&Progress {
            iterations: p.iterations,
            oracle_calls: p.oracle_calls,
            lower_bound: self.normalized.restore_value(p.lower_bound),
            upper_bound: p.upper_bound.map(|x| self.normalized.restore_value(x)),
        });
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::random::{GraspSampler, wrench_directions};
    use crate::{Socp, SocpSettings, verify};

    /// The Newton-first starts of a sum magnitude that fail without role changes (the polish
    /// given the facet's roles as they are, main's budget) and succeed with them: found on random
    /// grasps, and every one answered by the prepared hierarchy (which takes the role changes)
    /// with a certified answer whose bounds contain the SOCP's σ* at 1e-10, within the tolerance,
    /// its forces passing `verify` with σ recomputed.
    #[test]
    fn role_changes_rescue_failing_starts_with_certified_answers() {
        let tolerance = 1e-6;
        let settings = HierarchySettings {
            tolerance,
            ..Default::default()
        };
        let magnitude = Magnitude::NormalSum;
        let (steps, revisions) =
            first_newton_budget(magnitude, EngineSettings::default().newton_steps);
        assert!(revisions > 0);
        let mut rescued = 0;
        for (g, sampled) in GraspSampler::default()
            .sample_many(5, 6)
            .unwrap()
            .into_iter()
            .enumerate()
        {
            let grasp = sampled.grasp;
            let h = Arc::new(build(&grasp, magnitude, &settings).unwrap());
            let set = h.wrench_set();
            let m = set.contact_count();
            let mut prepared = HierarchyPrepared::new(h.clone(), settings).unwrap();
            let mut reference = Socp::new(SocpSettings::reference())
                .prepare(&grasp, magnitude)
                .unwrap();
            let (mut qws, mut nws) = (QueryWorkspace::new(m), newton::Workspace::new(m));
            let (mut roles, mut carried) = (vec![ContactRole::Idle; m], vec![0.0; m]);
            let mut rng = ChaCha8Rng::seed_from_u64(17 + g as u64);
            for w in wrench_directions(&grasp, 150, &mut rng) {
                // The refinement's start from the facet, as `answer_normalized` makes it (the
                // normalization by a power of two changes no role and no step's direction).
                let d = set.scale_wrench(&w);
                let d6: [f64; 6] = d.into();
                let Some(loc) = h.locate(&d6, settings.locator, None) else {
                    continue;
                };
                let Some(cert) = h.certify(&d6, &loc, &mut qws) else {
                    continue;
                };
                if cert.gap <= tolerance {
                    continue;
                }
                for (x, (c, f)) in carried
                    .iter_mut()
                    .zip(set.contacts().iter().zip(&qws.forces))
                {
                    *x = c.magnitude(f, true);
                }
                ContactRole::guess(magnitude, &carried, cert.upper, cert.gap, &mut roles);
                let u0 = Wrench::from(h.leaf_normals[loc.leaf as usize]) / cert.support;
                let certified = |p: Option<newton::Polished>| {
                    p.and_then(|p| {
                        p.sigma
                            .filter(|&s| s <= p.lower.max(cert.lower) * (1.0 + tolerance))
                    })
                    .is_some()
                };
                let polish = |revisions, steps, nws: &mut newton::Workspace| {
                    let stop = newton::Stop {
                        axes: h.axis_forces(),
                        revisions,
                        ..newton::Stop::certifying(tolerance, cert.lower, 0.5 * ANSWER_RESIDUAL)
                    };
                    newton::polish(set, &d, &u0, &roles, cert.upper, steps, &stop, nws)
                };
                let before = certified(polish(0, EngineSettings::default().newton_steps, &mut nws));
                let after = certified(polish(revisions, steps, &mut nws));
                if before || !after {
                    continue;
                }
                rescued += 1;
                let what = format!("grasp {g} {:?}", w.as_slice());
                let star = reference.solve(&w).unwrap().sigma.unwrap();
                let newton_before = prepared.counters().newton;
                let a = prepared.solve(&w).unwrap();
                assert_eq!(prepared.counters().newton, newton_before + 1, "{what}");
                assert!(a.status.is_solved(), "{what}: {}", a.status);
                let v = verify(set, &w, &a.contacts);
                assert!(v.passes(1e-9), "{what}: {v:?}");
                let (lo, up) = (a.lower_bound.unwrap(), a.upper_bound.unwrap());
                assert!(lo <= star * (1.0 + 1e-8), "{what}: lower {lo} > σ* {star}");
                assert!(up >= star * (1.0 - 1e-8), "{what}: upper {up} < σ* {star}");
                assert!(a.relative_gap().unwrap() <= tolerance, "{what}");
                assert!((v.sigma - a.sigma.unwrap()).abs() <= 1e-9 * up, "{what}");
            }
        }
        assert!(
            rescued >= 5,
            "only {rescued} starts rescued by role changes"
        );
    }
}
