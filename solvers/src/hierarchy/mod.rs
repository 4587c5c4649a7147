//! The polytope hierarchy (the seed paper's method, docs/method.md §7): a polytope inside the
//! grasp wrench set `W` built offline from support points, queried online by locating the facet
//! the wrench's ray crosses, certified at query time, and refined to any tolerance.
//!
//! * [`build()`](build::build) (Algorithm 1) grows the polytope with the incremental hull of
//!   [`crate::hull`] until its worst certified facet gap `e_F = h_W(u_F) − 1` is below ε, or a
//!   budget (facets, memory, time) runs out; the record of which facets replaced which is the
//!   hierarchy.
//! * [`Hierarchy::locate`] finds the facet maximizing `u_Fᵀd` — the one the ray crosses — by the
//!   paper's descent from the roots ([`Locator::Descent`]), by a greedy walk over facet adjacency
//!   from the best of a few precomputed seed facets ([`Locator::Walk`]), or by a flat scan of the
//!   leaves ([`Locator::Scan`]). Co-planar facets make `u_Fᵀd` plateau; every locator ends with a
//!   plateau-aware step: while the facet's barycentric weights `λ = V_F⁻¹d` have a negative entry,
//!   it moves across the ridge opposite that vertex.
//! * [`Hierarchy::certify`] turns the located facet into an answer that does not trust the
//!   precomputed structure: non-negative weights prove `d ∈ cone(F)`, the forces `Σ λ_j f^(j)` are
//!   assembled from the stored vertex forces and checked (equilibrium residual, friction cones),
//!   σ of those forces is the upper bound, and one oracle call at the facet normal gives the lower
//!   bound `u_Fᵀd / h_W(u_F)`. A failed check falls back to ray shooting.
//! * [`HierarchyPrepared`] is the [`PreparedGrasp`](crate::PreparedGrasp): when the requested tolerance is tighter than
//!   the located gap it refines through the ray-shooting engine started from the facet's
//!   vertices and stored inverse ([`Start::Factored`](crate::engine::Start::Factored), with the Newton polish below
//!   `newton_below`) or by Newton first, from the facet or from the per-leaf [`DualModel`] of
//!   the optimal dual, as [`Refine`] chooses; otherwise it returns the hierarchy's own answer
//!   (the paper's setting).
//!
//! Saved hierarchies are in [`store`]. Measurements (facet counts by ε, locators compared, query
//! times) are in `results/2026-12-13-hierarchy/`.

mod build;
mod dual_model;
mod prepared;
mod query;
pub mod store;
mod structure;

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

pub use build::{build, build_observed};
pub use dual_model::DualModel;
pub use prepared::{
    HierarchyMethod, HierarchyPrepared, QueryCounters, Refine, SUM_FIRST_REVISIONS,
    SUM_FIRST_STEPS, first_newton_budget, solve_batch,
};
pub use query::{Certified, Location, QueryWorkspace};
pub use store::{BuiltFor, HierarchyInfo, Mismatch, StoreError};
pub use structure::Hierarchy;
pub(crate) use structure::{StoredLeaf, Tables};

use crate::hull::NONE;
use crate::model::Magnitude;
use crate::solution::SolverError;

/// How a query finds the facet its ray crosses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Locator {
    /// The paper's Algorithm 2: from the roots, the child with the largest `uᵀd` at every level.
    Descent,
    /// The best of the seed facets, then a greedy walk to the neighbour with larger `uᵀd`.
    Walk,
    /// `argmax uᵀd` over every leaf.
    Scan,
}

impl Locator {
    /// Every locator.
    pub const ALL: [Locator; 3] = [Locator::Descent, Locator::Walk, Locator::Scan];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Locator::Descent => "descent",
            Locator::Walk => "walk",
            Locator::Scan => "scan",
        }
    }
}

impl fmt::Display for Locator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Locator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Locator::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| format!("unknown locator '{s}' (expected descent, walk or scan)"))
    }
}

/// Settings of the hierarchy: the build (ε and budgets) and the query (tolerance, locator).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HierarchySettings {
    /// Target worst certified facet gap of the build; `None` takes the magnitude's default
    /// ([`HierarchySettings::epsilon_for`]).
    pub epsilon: Option<f64>,
    /// Budget: live facets.
    pub max_facets: usize,
    /// Budget: bytes the prepared structure retains ([`Hierarchy::memory_bytes`]). The build's
    /// transient heap peak is higher: measured at 1.4–2.8× this budget, median 1.5× (4-contact
    /// sphere grasps, budgets of 4–64 MiB, `examples/build_memory.rs`; 2.1–3.0× before the hull
    /// was freed ahead of the leaf tables, `results/2026-12-17-build/`).
    ///
    /// The facet budget stops the build before an insertion that could cross it (judged by the
    /// largest net growth of an insertion so far), so a build ends at most about 1% above it.
    pub max_memory_bytes: usize,
    /// Budget: build time, seconds.
    pub max_build_seconds: f64,
    /// Seed directions of the walk (the twelve ±axes first, then seeded random ones).
    pub seeds: usize,
    /// The locator queries use.
    pub locator: Locator,
    /// Requested certified relative gap of an answer; a located facet with a larger gap is refined.
    pub tolerance: f64,
    /// Pivot limit of the refinement (ray shooting from the located facet).
    pub max_iterations: usize,
    /// The engine's refinement hands over to its Newton polish only at tolerances below this
    /// (above it, a few pivots reach the tolerance in fewer operations), and [`Refine::Auto`]
    /// switches paths at it ([`Refine::choose`]).
    pub newton_below: f64,
    /// How a located facet is refined ([`Refine`]; the default chooses per magnitude and
    /// tolerance from measurement, [`Refine::choose`]). Also decides whether the per-leaf dual
    /// model is computed when the hierarchy is made ([`Refine::uses_model`], with this
    /// tolerance).
    pub refine: Refine,
    /// Start each query's walk from the previous answer's facet (a control loop's trajectory;
    /// read in files as `from_last` too).
    #[serde(alias = "from_last")]
    pub warm_start: bool,
    /// Record the build trace (per insertion: vertices, facets, probe gaps, time, memory; read in
    /// sweep files as `trace` too).
    #[serde(alias = "trace")]
    pub trace_build: bool,
    /// Record a per-query trace of every [`PreparedGrasp::solve_into`](crate::PreparedGrasp::solve_into): step 0 the located
    /// facet's certificate, then the refinement's engine steps (read back with
    /// [`PreparedGrasp::trace`](crate::PreparedGrasp::trace)).
    pub trace_queries: bool,
    /// Probe directions of the trace.
    pub probes: usize,
}

impl Default for HierarchySettings {
    fn default() -> Self {
        HierarchySettings {
            epsilon: None,
            max_facets: 1_000_000,
            max_memory_bytes: 64 << 20,
            max_build_seconds: 10.0,
            seeds: 64,
            locator: Locator::Walk,
            tolerance: 1e-6,
            max_iterations: 1000,
            newton_below: 1e-4,
            refine: Refine::Auto,
            warm_start: false,
            trace_build: false,
            trace_queries: false,
            probes: 256,
        }
    }
}

impl HierarchySettings {
    /// Default ε of the sum magnitudes.
    ///
    /// Chosen by measurement (issue 17, `results/2026-12-17-build/`, 20 4-contact grasps): a finer
    /// ε saves refinement pivots, which pays in-process with hot caches (at 1e-2 ray shooting over
    /// the hierarchy 1.8× at 0.1, 2.2× at 0.03, 2.5× at 0.02) but not in `graspbench bench`, where
    /// the reference solved between queries evicts the tables and the larger tables cost more
    /// misses than the pivots saved (1.15–1.26× at 1e-2 for every ε from 0.1 to 0.02, at 1e-6
    /// 1.32–1.39× at 0.1 against 1.17–1.25× at 0.03–0.02), for 10–30× the build time and memory.
    pub const SUM_EPSILON: f64 = 0.1;
    /// Default ε of the max magnitudes, whose Minkowski-sum sets need about ten times the facets
    /// of the sum magnitudes' for the same ε (the budgets of a 4-contact grasp are met at 0.25).
    /// A finer ε is no faster here even in-process (0.15: 68k leaves, 8–9 pivots instead of 10,
    /// and slower in `graspbench bench`: `results/2026-12-17-build/`).
    pub const MAX_EPSILON: f64 = 0.25;

    /// The target gap of a build under `magnitude`: `epsilon`, or the magnitude's default.
    pub fn epsilon_for(&self, magnitude: Magnitude) -> f64 {
        self.epsilon.unwrap_or(if magnitude.is_sum() {
            Self::SUM_EPSILON
        } else {
            Self::MAX_EPSILON
        })
    }

    /// Checks the ranges.
    ///
    /// Every field has a stated range, upper ends included: a saved hierarchy's settings pass
    /// through here too ([`Hierarchy::from_bytes`]), and a file can hold any number (issue 16:
    /// `seeds = 2⁶⁴−1` was a capacity overflow, `1e9` a hang). The limits are far above any
    /// useful value: [`HierarchySettings::MAX_SEEDS`], [`HierarchySettings::MAX_PROBES`],
    /// [`HierarchySettings::MAX_ITERATIONS`], facets within the `u32` facet ids, a build of at most
    /// [`HierarchySettings::MAX_BUILD_SECONDS`], ε and the tolerance (relative gaps) at most
    /// [`HierarchySettings::MAX_GAP`].
    pub fn validate(&self) -> Result<(), SolverError> {
        let bad = |m: String| Err(SolverError::InvalidSettings(m));
        if let Some(e) = self.epsilon
            && !(e > 0.0 && e <= Self::MAX_GAP)
        {
            return bad(format!(
                "hierarchy epsilon must be in (0, {:e}], got {e}",
                Self::MAX_GAP
            ));
        }
        if !(self.tolerance > 0.0 && self.tolerance <= Self::MAX_GAP) {
            return bad(format!(
                "hierarchy tolerance must be in (0, {:e}], got {}",
                Self::MAX_GAP,
                self.tolerance
            ));
        }
        if !(64..=Self::MAX_FACETS).contains(&self.max_facets) {
            return bad(format!(
                "hierarchy max_facets must be at least 64 (the initial polytope) and at most {}, got {}",
                Self::MAX_FACETS,
                self.max_facets
            ));
        }
        if !(self.max_build_seconds > 0.0 && self.max_build_seconds <= Self::MAX_BUILD_SECONDS) {
            return bad(format!(
                "hierarchy max_build_seconds must be in (0, {}], got {}",
                Self::MAX_BUILD_SECONDS,
                self.max_build_seconds
            ));
        }
        if !(1..=Self::MAX_ITERATIONS).contains(&self.max_iterations) {
            return bad(format!(
                "hierarchy max_iterations must be in 1 ..= {}, got {}",
                Self::MAX_ITERATIONS,
                self.max_iterations
            ));
        }
        if !(1..=Self::MAX_SEEDS).contains(&self.seeds) {
            return bad(format!(
                "hierarchy seeds must be in 1 ..= {}, got {}",
                Self::MAX_SEEDS,
                self.seeds
            ));
        }
        if !(self.newton_below >= 0.0 && self.newton_below <= 1.0) {
            return bad(format!(
                "hierarchy newton_below must be in [0, 1], got {}",
                self.newton_below
            ));
        }
        if self.probes > Self::MAX_PROBES || (self.trace_build && self.probes == 0) {
            return bad(format!(
                "hierarchy probes must be at most {} (and positive when tracing), got {}",
                Self::MAX_PROBES,
                self.probes
            ));
        }
        Ok(())
    }

    /// Largest accepted ε and tolerance (relative gaps; a large tolerance means "answer from the
    /// located facet, never refine").
    pub const MAX_GAP: f64 = 1e6;
    /// Largest accepted `seeds` (each seed is one scan of the leaves when a hierarchy is made).
    pub const MAX_SEEDS: usize = 4096;
    /// Largest accepted `probes` of a build trace.
    pub const MAX_PROBES: usize = 1 << 20;
    /// Largest accepted refinement pivot limit.
    pub const MAX_ITERATIONS: usize = 10_000_000;
    /// Largest accepted facet budget: facet ids are `u32`, one value reserved.
    pub const MAX_FACETS: usize = u32::MAX as usize - 1;
    /// Largest accepted time budget of a build, seconds (a week).
    pub const MAX_BUILD_SECONDS: f64 = 7.0 * 86400.0;
}

/// Why the build stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BuildStop {
    /// Every live facet's certified gap is at most ε (refused facets aside).
    Target,
    /// The facet budget.
    Facets,
    /// The memory budget.
    Memory,
    /// The time budget.
    Time,
}

/// What the hierarchy of a grasp is built around (docs/method.md §7.8).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Shape {
    /// Force closure: the polytope holds the origin strictly inside (its first twelve vertices
    /// are the axis points), and every ray from the origin crosses one of its facets.
    #[default]
    ForceClosure,
    /// Not force closure: the polytope is built around an interior point `c` of `W` and has the
    /// origin as a vertex; the facets through the origin bound its cone. A wrench outside that
    /// cone is proven infeasible by such a facet's normal or answered by the engine.
    Cone,
    /// `W` has no interior in R⁶ (coplanar frictionless contacts, hard fingers on one line, …):
    /// there is no polytope, and every query is answered by cold ray shooting (the engine).
    Engine,
}

impl Shape {
    /// The name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Shape::ForceClosure => "force-closure",
            Shape::Cone => "cone",
            Shape::Engine => "engine",
        }
    }
}

/// One row of the build trace, after one insertion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BuildTraceRow {
    /// Insertions so far.
    pub insertions: usize,
    /// Points (vertices and points left inside).
    pub vertices: usize,
    /// Live facets.
    pub facets: usize,
    /// Worst certified gap over the probe directions.
    pub worst_gap: f64,
    /// Median certified gap over the probe directions.
    pub median_gap: f64,
    /// Time since the start of the build, ms.
    pub time_ms: f64,
    /// Estimated bytes of the structure.
    pub memory_bytes: usize,
}

/// What the build did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildReport {
    /// What the polytope is built around: force closure, a cone, or nothing (the engine answers).
    #[serde(default)]
    pub shape: Shape,
    /// Why it stopped.
    pub stop: BuildStop,
    /// Accepted insertions.
    pub insertions: usize,
    /// Points.
    pub vertices: usize,
    /// Live facets (leaves).
    pub facets: usize,
    /// Facets ever created (the DAG).
    pub facets_created: usize,
    /// Worst certified gap over the live facets (for [`Shape::Cone`], over those the origin's
    /// rays cross; the facets through the origin keep their cone gap `h_W(a_F)` in the leaf
    /// gaps and are not refined).
    pub worst_gap: f64,
    /// Insertions the hull refused (their facets keep their gaps).
    pub refused: usize,
    /// Support points not beyond their facet by more than the hull's tolerance.
    pub skipped: usize,
    /// Oracle calls of the build.
    pub oracle_calls: usize,
    /// Wall time of the build, ms.
    pub build_ms: f64,
    /// Bytes of the finished structure.
    pub memory_bytes: usize,
    /// The trace (empty unless the settings asked for it).
    pub trace: Vec<BuildTraceRow>,
}
