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
//! * [`HierarchyPrepared`] is the [`PreparedGrasp`]: when the requested tolerance is tighter than
//!   the located gap it refines through the ray-shooting engine started from the facet's
//!   vertices and stored inverse ([`Start::Factored`], with the Newton polish below
//!   `newton_below`); otherwise it returns the hierarchy's own answer (the paper's setting).
//!
//! Saved hierarchies are in [`store`]. Measurements (facet counts by ε, locators compared, query
//! times) are in `results/2026-12-13-hierarchy/`.

mod build;
mod query;
pub mod store;

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

pub use build::{build, build_observed};
pub use query::{Certified, Location, QueryWorkspace};
pub use store::StoreError;

use crate::engine::{self, EngineSettings, Start, Workspace, newton};
use crate::hull::{Hull, NONE};
use crate::model::{Grasp, Magnitude, Wrench};
use crate::oracle::SupportPoint;
use crate::oracle::{SupportOracle, WrenchSet};
use crate::sampling::unit_wrench;
use crate::solution::{Solution, SolverError, Status, check_wrench};
use crate::solver::{ForceDistributor, PreparedGrasp};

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
    /// Budget: bytes of the prepared structure.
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
    /// Refine by the Newton polish first when the tolerance is below this; above it, simplex
    /// pivots from the facet's basis reach the tolerance in fewer operations.
    pub newton_below: f64,
    /// Start each query's walk from the previous answer's facet (a control loop's trajectory).
    pub from_last: bool,
    /// Record the build trace (per insertion: vertices, facets, probe gaps, time, memory).
    pub trace: bool,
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
            from_last: false,
            trace: false,
            probes: 256,
        }
    }
}

impl HierarchySettings {
    /// Default ε of the sum magnitudes.
    pub const SUM_EPSILON: f64 = 0.1;
    /// Default ε of the max magnitudes, whose Minkowski-sum sets need about ten times the facets
    /// of the sum magnitudes' for the same ε (the budgets of a 4-contact grasp are met at 0.25).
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
    pub fn validate(&self) -> Result<(), SolverError> {
        let bad = |m: String| Err(SolverError::InvalidSettings(m));
        if let Some(e) = self.epsilon
            && !(e > 0.0 && e.is_finite())
        {
            return bad(format!("hierarchy epsilon must be positive, got {e}"));
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return bad(format!(
                "hierarchy tolerance must be positive, got {}",
                self.tolerance
            ));
        }
        if self.max_facets < 64 {
            return bad(format!(
                "hierarchy max_facets must be at least 64 (the initial polytope), got {}",
                self.max_facets
            ));
        }
        if !(self.max_build_seconds > 0.0) {
            return bad(format!(
                "hierarchy max_build_seconds must be positive, got {}",
                self.max_build_seconds
            ));
        }
        if self.max_iterations == 0 {
            return bad("hierarchy max_iterations must be positive".into());
        }
        if self.seeds == 0 {
            return bad("hierarchy seeds must be positive".into());
        }
        if self.trace && self.probes == 0 {
            return bad("hierarchy probes must be positive when tracing".into());
        }
        Ok(())
    }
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

/// One row of the build trace, after one insertion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraceRow {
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
    /// Worst certified gap over the live facets.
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
    pub trace: Vec<TraceRow>,
}

/// A leaf as it is stored: its facet id, neighbours (leaf indices), vertices, normal and gap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StoredLeaf {
    pub(crate) facet: u32,
    pub(crate) neighbours: [u32; 6],
    pub(crate) vertices: [u32; 6],
    pub(crate) normal: [f64; 6],
    pub(crate) gap: f64,
}

/// A leaf as the walk reads it: its normal rounded to `f32` (the walk only compares `uᵀd`; the
/// plateau-aware finish and the certificate use the exact normal and inverse) and its neighbours,
/// in one 64-byte cache line, since a walk's time is mostly waiting for its leaves' memory.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct WalkNode {
    pub(crate) normal: [f32; 6],
    pub(crate) neighbours: [u32; 6],
}

/// The prepared hierarchy of one grasp and magnitude: vertices with their forces, every facet
/// ever created (the DAG the descent walks), and the leaves (the final polytope's facets) with
/// what the query needs.
#[derive(Debug, Clone)]
pub struct Hierarchy {
    set: WrenchSet,
    settings: HierarchySettings,
    /// Vertices (scaled wrenches) and their forces, `m` per vertex.
    points: Vec<[f64; 6]>,
    forces: Vec<[f64; 4]>,
    /// Every facet's normal and the insertion that deleted it.
    facet_normals: Vec<[f64; 6]>,
    deleted_by: Vec<u32>,
    /// Per insertion, the first facet it created and how many.
    children: Vec<(u32, u32)>,
    /// Facets `0..roots` are the initial polytope's.
    roots: u32,
    /// Facet → leaf index ([`NONE`] for deleted facets).
    leaf_of: Vec<u32>,
    /// Leaves: normal, neighbours (leaf indices), vertices, `V⁻¹` (row-major), certified gap.
    leaf_normals: Vec<[f64; 6]>,
    /// What the walk reads, one cache line per leaf: the normal in `f32` and the neighbours.
    leaf_walk: Vec<WalkNode>,
    leaf_vertices: Vec<[u32; 6]>,
    leaf_inverse: Vec<[f64; 36]>,
    leaf_gap: Vec<f64>,
    /// Leaf facets crossed by the seed directions, and their normals (`f32`) in one small
    /// contiguous table that stays in cache across queries.
    seeds: Vec<u32>,
    seed_normals: Vec<[f32; 6]>,
    /// σ of the twelve axis points' answers (points `0..12`: `+e_k/σ` at `2k`, `−e_k/σ` at
    /// `2k + 1`), which cancel a refinement's residual.
    axis_sigma: [f64; 12],
    report: BuildReport,
}

impl Hierarchy {
    /// The finished structure from a built hull (every live facet's vertex matrix is inverted
    /// here, once).
    fn assemble(
        set: WrenchSet,
        settings: HierarchySettings,
        hull: Hull,
        forces: Vec<[f64; 4]>,
        gap: Vec<f64>,
        report: BuildReport,
    ) -> Result<Hierarchy, SolverError> {
        let facets = hull.facets();
        let mut leaf_of = vec![NONE; facets.len()];
        let mut live = Vec::with_capacity(hull.live_count());
        for (id, f) in facets.iter().enumerate() {
            if f.is_live() {
                leaf_of[id] = live.len() as u32;
                live.push(id);
            }
        }
        let roots = hull
            .insertions()
            .first()
            .map_or(facets.len() as u32, |i| i.first);
        let leaves: Vec<StoredLeaf> = live
            .iter()
            .map(|&id| {
                let f = &facets[id];
                StoredLeaf {
                    facet: id as u32,
                    neighbours: f.neighbours.map(|n| leaf_of[n as usize]),
                    vertices: f.vertices,
                    normal: f.normal,
                    gap: gap[id],
                }
            })
            .collect();
        Hierarchy::from_tables(
            set,
            settings,
            hull.points().to_vec(),
            forces,
            facets.iter().map(|f| f.normal).collect(),
            facets.iter().map(|f| f.deleted_by).collect(),
            hull.insertions()
                .iter()
                .map(|i| (i.first, i.created))
                .collect(),
            roots,
            leaves,
            report,
        )
        .map_err(|m| SolverError::Backend(format!("hierarchy: {m}")))
    }

    /// The structure from its stored tables; checks their consistency (a saved file is read
    /// through here) and computes the leaf inverses and seeds.
    #[allow(clippy::too_many_arguments)]
    fn from_tables(
        set: WrenchSet,
        settings: HierarchySettings,
        points: Vec<[f64; 6]>,
        forces: Vec<[f64; 4]>,
        facet_normals: Vec<[f64; 6]>,
        deleted_by: Vec<u32>,
        children: Vec<(u32, u32)>,
        roots: u32,
        leaves: Vec<StoredLeaf>,
        report: BuildReport,
    ) -> Result<Hierarchy, String> {
        let bad = |m: String| Err(m);
        let m = set.contact_count();
        let n_facets = facet_normals.len();
        if forces.len() != points.len() * m || deleted_by.len() != n_facets {
            return bad("inconsistent table sizes".into());
        }
        if roots as usize > n_facets || leaves.is_empty() {
            return bad("no facets".into());
        }
        for &(first, count) in &children {
            if first as usize + count as usize > n_facets || count == 0 {
                return bad("an insertion names facets that do not exist".into());
            }
        }
        let mut leaf_of = vec![NONE; n_facets];
        for (i, leaf) in leaves.iter().enumerate() {
            let id = leaf.facet as usize;
            if id >= n_facets || leaf_of[id] != NONE || deleted_by[id] != NONE {
                return bad(format!(
                    "leaf {i} names facet {id}, which is not a live facet"
                ));
            }
            leaf_of[id] = i as u32;
        }
        for (id, &k) in deleted_by.iter().enumerate() {
            if (k == NONE) != (leaf_of[id] != NONE) || (k != NONE && k as usize >= children.len()) {
                return bad(format!(
                    "facet {id} is neither a leaf nor deleted by an insertion"
                ));
            }
        }
        // The first twelve points are the cross-polytope's, on the axes (docs/method.md §7.6).
        let mut axis_sigma = [0.0; 12];
        for (j, sigma) in axis_sigma.iter_mut().enumerate() {
            let (k, sign) = (j / 2, if j % 2 == 0 { 1.0 } else { -1.0 });
            let on_axis = points.get(j).is_some_and(|p| {
                p.iter()
                    .enumerate()
                    .all(|(i, x)| (i == k) == (*x != 0.0) && x.is_finite())
                    && p[k] * sign > 0.0
            });
            if !on_axis {
                return bad(format!("point {j} is not the axis point it should be"));
            }
            *sigma = sign / points[j][k];
        }
        let mut leaf_normals = Vec::with_capacity(leaves.len());
        let mut leaf_walk = Vec::with_capacity(leaves.len());
        let mut leaf_vertices = Vec::with_capacity(leaves.len());
        let mut leaf_inverse = Vec::with_capacity(leaves.len());
        let mut leaf_gap = Vec::with_capacity(leaves.len());
        for (i, leaf) in leaves.iter().enumerate() {
            let StoredLeaf {
                facet: id,
                neighbours,
                vertices,
                normal,
                gap,
            } = *leaf;
            if neighbours.iter().any(|&n| n as usize >= leaves.len())
                || vertices.iter().any(|&v| v as usize >= points.len())
                || normal != facet_normals[id as usize]
            {
                return bad(format!(
                    "leaf {i} names neighbours or vertices that do not exist"
                ));
            }
            let Some(inv) = build::vertex_inverse(&points, &vertices) else {
                return bad(format!("leaf {i} has a singular vertex matrix"));
            };
            let mut rows = [0.0; 36];
            for r in 0..6 {
                for c in 0..6 {
                    rows[6 * r + c] = inv[(r, c)];
                }
            }
            leaf_normals.push(normal);
            leaf_walk.push(WalkNode {
                normal: normal.map(|x| x as f32),
                neighbours,
            });
            leaf_vertices.push(vertices);
            leaf_inverse.push(rows);
            leaf_gap.push(gap);
        }
        let mut hierarchy = Hierarchy {
            set,
            settings,
            points,
            forces,
            facet_normals,
            deleted_by,
            children,
            roots,
            leaf_of,
            leaf_normals,
            leaf_walk,
            leaf_vertices,
            leaf_inverse,
            leaf_gap,
            seeds: Vec::new(),
            seed_normals: Vec::new(),
            axis_sigma,
            report,
        };
        hierarchy.seeds = hierarchy.seed_facets(settings.seeds);
        hierarchy.seed_normals = hierarchy
            .seeds
            .iter()
            .map(|&s| hierarchy.leaf_walk[s as usize].normal)
            .collect();
        Ok(hierarchy)
    }

    /// The leaves crossed by `count` fixed directions: the twelve ±axes, then seeded random ones.
    fn seed_facets(&self, count: usize) -> Vec<u32> {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed_f00d);
        let mut seeds: Vec<u32> = (0..count)
            .map(|k| {
                let d: [f64; 6] = if k < 12 {
                    let mut e = [0.0; 6];
                    e[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
                    e
                } else {
                    unit_wrench(&mut rng).into()
                };
                build::scan(&self.leaf_normals, &d)
            })
            .collect();
        seeds.sort_unstable();
        seeds.dedup();
        seeds
    }

    /// The grasp and magnitude.
    pub fn wrench_set(&self) -> &WrenchSet {
        &self.set
    }

    /// The settings it was built (and is queried) with.
    pub fn settings(&self) -> &HierarchySettings {
        &self.settings
    }

    /// What the build did.
    pub fn report(&self) -> &BuildReport {
        &self.report
    }

    /// Number of leaves (facets of the final polytope).
    pub fn leaf_count(&self) -> usize {
        self.leaf_normals.len()
    }

    /// Number of facets ever created.
    pub fn facet_count(&self) -> usize {
        self.facet_normals.len()
    }

    /// The certified gap `h_W(u_F) − 1` recorded for each leaf at build time.
    pub fn leaf_gaps(&self) -> &[f64] {
        &self.leaf_gap
    }

    /// Leaf normals `u_F` (scaled coordinates), for brute-force checks.
    pub fn leaf_normals(&self) -> &[[f64; 6]] {
        &self.leaf_normals
    }

    /// Bytes held by the structure's tables.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.points.capacity() * size_of::<[f64; 6]>()
            + self.forces.capacity() * size_of::<[f64; 4]>()
            + self.facet_normals.capacity() * size_of::<[f64; 6]>()
            + self.deleted_by.capacity() * 4
            + self.children.capacity() * 8
            + self.leaf_of.capacity() * 4
            + self.leaf_normals.capacity() * size_of::<[f64; 6]>()
            + self.leaf_walk.capacity() * size_of::<WalkNode>()
            + self.leaf_vertices.capacity() * size_of::<[u32; 6]>()
            + self.leaf_inverse.capacity() * size_of::<[f64; 36]>()
            + self.leaf_gap.capacity() * 8
            + self.seeds.capacity() * 4
            + self.seed_normals.capacity() * size_of::<[f32; 6]>()
    }

    /// The answers for the twelve ±axis wrenches (the initial polytope's vertices), which cancel
    /// the residual of refined forces.
    pub fn axis_forces(&self) -> newton::AxisForces<'_> {
        newton::AxisForces {
            sigma: self.axis_sigma,
            forces: &self.forces[..12 * self.set.contact_count()],
        }
    }

    /// A leaf's vertices as the columns of `cols`, their forces (`m` per column) in `forces` and
    /// the stored inverse of `cols` in `inverse`: a [`Start::Factored`] for the engine.
    pub fn leaf_factored(
        &self,
        leaf: u32,
        cols: &mut nalgebra::Matrix6<f64>,
        forces: &mut [[f64; 4]],
        inverse: &mut nalgebra::Matrix6<f64>,
    ) {
        let m = self.set.contact_count();
        for (j, &v) in self.leaf_vertices[leaf as usize].iter().enumerate() {
            let v = v as usize;
            cols.set_column(j, &Wrench::from(self.points[v]));
            forces[j * m..(j + 1) * m].copy_from_slice(&self.forces[v * m..(v + 1) * m]);
        }
        *inverse = nalgebra::Matrix6::from_row_slice(&self.leaf_inverse[leaf as usize]);
    }

    /// The six vertices of a leaf as support points with their forces (scaled), the state ray
    /// shooting resumes from, written into `points` (six points of this grasp's contact count).
    pub fn leaf_points(&self, leaf: u32, points: &mut [SupportPoint]) {
        let m = self.set.contact_count();
        for (p, &v) in points.iter_mut().zip(&self.leaf_vertices[leaf as usize]) {
            let v = v as usize;
            p.wrench = Wrench::from(self.points[v]);
            p.value = 1.0;
            p.forces.copy_from_slice(&self.forces[v * m..(v + 1) * m]);
        }
    }
}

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

/// Answers many wrenches for one hierarchy at once, spread over rayon's threads (each thread
/// with its own [`HierarchyPrepared`]); with [`Locator::Scan`] each chunk is located by one
/// blocked product of the leaf normals with its wrenches ([`Hierarchy::scan_leaves_batch`]).
/// `out[j]` answers `wrenches[j]`; `settings.from_last` is ignored (the order of a batch is not a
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
        from_last: false,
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
                        p.answer(w, Some((leaf, visited)), a)?;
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
    /// Locations that needed the plateau step.
    pub plateau: usize,
    /// Locations that fell back to a scan of the leaves.
    pub scans: usize,
    /// Answers that failed certification at the located facet and were ray-shot cold instead.
    pub fallbacks: usize,
}

/// Scratch of the refinement, sized for one grasp.
struct Refinement {
    settings: EngineSettings,
    engine: Workspace,
    /// A leaf's vertices, their forces and its inverse, for [`Start::Factored`].
    cols: nalgebra::Matrix6<f64>,
    column_forces: Vec<[f64; 4]>,
    inverse: nalgebra::Matrix6<f64>,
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
        Ok(HierarchyPrepared {
            workspace: QueryWorkspace::new(m),
            refinement: Refinement {
                settings: refine,
                engine: Workspace::new(m),
                cols: nalgebra::Matrix6::zeros(),
                column_forces: vec![[0.0; 4]; 6 * m],
                inverse: nalgebra::Matrix6::zeros(),
            },
            hierarchy,
            settings,
            last_leaf: None,
            counters: QueryCounters::default(),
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
        self.answer(wrench, None, out)
    }
}

impl HierarchyPrepared {
    /// Answers `wrench`, located by the settings' locator, or from `guess` (a leaf and the facets
    /// visited to find it, e.g. from a batch scan) when given.
    fn answer(
        &mut self,
        wrench: &Wrench,
        guess: Option<(u32, u32)>,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        check_wrench(wrench)?;
        let start = Instant::now();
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
            out.set_time(start.elapsed());
            return Ok(());
        }
        let from = if self.settings.from_last {
            self.last_leaf
        } else {
            None
        };
        let located = match guess {
            Some((leaf, visited)) => h.finish_location(&d6, leaf, visited, true),
            None => h.locate(&d6, self.settings.locator, from),
        };
        let certified = located
            .as_ref()
            .and_then(|loc| h.certify(&d6, loc, &mut self.workspace));
        let (Some(loc), Some(cert)) = (located, certified) else {
            // A defect of the structure (or a wrench it cannot certify): cold ray shooting,
            // which needs nothing from it.
            self.counters.fallbacks += 1;
            self.last_leaf = None;
            let report = engine::shoot(
                set,
                &d,
                Start::Cold,
                &self.refinement.settings,
                &mut self.refinement.engine,
                &mut (),
            )?;
            report.write_into(set, self.refinement.engine.forces(), out);
            out.set_time(start.elapsed());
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
        let tolerance = self.settings.tolerance;
        if cert.gap <= tolerance {
            // The hierarchy's own answer, certified.
            out.sigma = Some(cert.upper);
            out.upper_bound = Some(cert.upper);
            out.lower_bound = Some(cert.lower.min(cert.upper));
            set.write_contact_forces(&self.workspace.forces, &mut out.contacts);
            out.set_time(start.elapsed());
            return Ok(());
        }
        // Refine: the engine from the located facet, its basis and stored inverse, with the
        // facet's certificate as the first lower bound (docs/method.md §7.6).
        let r = &mut self.refinement;
        h.leaf_factored(loc.leaf, &mut r.cols, &mut r.column_forces, &mut r.inverse);
        let lower = cert.lower;
        let report = engine::shoot(
            set,
            &d,
            Start::Factored(engine::Factored {
                points: &r.cols,
                forces: &r.column_forces,
                inverse: &r.inverse,
                dual: Wrench::from(h.leaf_normals[loc.leaf as usize]) / cert.support,
            }),
            &r.settings,
            &mut r.engine,
            &mut (),
        )?;
        if report.polished {
            self.counters.newton += 1;
        } else {
            self.counters.pivots += 1;
        }
        report.write_into(set, self.refinement.engine.forces(), out);
        if let (Some(lo), Some(up)) = (out.lower_bound, out.upper_bound)
            && lower > lo
        {
            // An earlier certificate may be the better one.
            out.lower_bound = Some(lower.min(up));
        }
        out.set_time(start.elapsed());
        Ok(())
    }
}
