//! The hierarchy's structure (see the [module docs](super)): vertices with their forces, every
//! facet ever created and the insertion that deleted it (the DAG the descent walks), and the
//! leaves — the final polytope's facets — with what a query reads (normals, neighbours, vertex
//! inverses, certified gaps, the seed facets). Built by [`build()`](super::build()), saved and
//! loaded by [`super::store`], located and certified by the query code.

use nalgebra::Matrix6;

use crate::engine::newton;
use crate::hull::{Hull, NONE, dot};
use crate::model::{ScaledWrench, Wrench};
use crate::oracle::{SupportOracle, WrenchSet};
use crate::pages::PagedVec;
use crate::sampling::unit_wrench;
use crate::solution::SolverError;

use super::{BuildReport, DualModel, HierarchySettings, Shape};

/// Length of a cone leaf's stored normal `CONE_SCALE · a_F/‖a_F‖` ([`Shape::Cone`]): the walk and
/// the scans compare `uᵀd` over leaves, and a facet through the origin has `b_F = 0`, so its
/// "`a_F/b_F`" is infinite, positive along `d` exactly when `a_Fᵀd > 0` (docs/method.md §7.8).
/// This length stands for that infinity: far above every other leaf's `u_Fᵀd` (their `b_F` is at
/// least [`CONE_OFFSET`]) and far below `f32`'s range.
pub const CONE_SCALE: f64 = 1e20;

/// A facet with `b_F = 1 + a_Fᵀc` at most this (gauge units from the centre `c`) counts as a
/// facet through the origin.
pub const CONE_OFFSET: f64 = 1e-9;

/// The tables a hierarchy is made of, as the build produces them or a saved file holds them:
/// [`Hierarchy::from_tables`] checks their consistency and derives the rest.
pub(crate) struct Tables {
    /// The set they were built for.
    pub(crate) set: WrenchSet,
    /// The settings of the build.
    pub(crate) settings: HierarchySettings,
    /// Vertices (scaled wrenches) and their forces, `m` per vertex.
    pub(crate) points: Vec<[f64; 6]>,
    pub(crate) forces: Vec<[f64; 4]>,
    /// Every facet's normal and the insertion that deleted it.
    pub(crate) facet_normals: Vec<[f64; 6]>,
    pub(crate) deleted_by: Vec<u32>,
    /// Per insertion, the first facet it created and how many.
    pub(crate) children: Vec<(u32, u32)>,
    /// Facets `0..roots` are the initial polytope's.
    pub(crate) roots: u32,
    /// The leaves as stored.
    pub(crate) leaves: Vec<StoredLeaf>,
    /// The build's report.
    pub(crate) report: BuildReport,
}

/// A leaf as it is stored: its facet id, neighbours (leaf indices), vertices, normal and gap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StoredLeaf {
    pub(crate) facet: u32,
    pub(crate) neighbours: [u32; 6],
    pub(crate) vertices: [u32; 6],
    pub(crate) normal: [f64; 6],
    pub(crate) gap: f64,
    /// A facet through the origin ([`Shape::Cone`]): its normal bounds the polytope's cone.
    pub(crate) cone: bool,
}

/// Lanes of a [`SeedBlock`]: the seed scan evaluates eight seeds' `uᵀd` at once.
pub(crate) const SEED_LANES: usize = 8;

/// Eight seeds' normals in `f32`, component-major (`0[c][l]` is component `c` of lane `l`'s
/// normal): the seed scan is one vectorized product per block, and its 64 seeds' normals fill 24
/// consecutive cache lines.
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub(crate) struct SeedBlock(pub(crate) [[f32; SEED_LANES]; 6]);

/// A leaf as the walk reads it: its normal rounded to `f32` (the walk only compares `uᵀd`; the
/// plateau-aware finish and the certificate use the exact normal and inverse of the
/// [`LeafRecord`]) and its neighbours, in one 64-byte cache line. A climb step reads the six
/// neighbours' nodes at once: one round of memory latency a step, whatever the layout.
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub(crate) struct WalkNode {
    pub(crate) normal: [f32; 6],
    pub(crate) neighbours: [u32; 6],
    /// Zero: the line's rest, explicit so that the node is plain data ([`PagedVec`]).
    pub(crate) pad: [u32; 4],
}

/// What the plateau-aware finish and the certificate read of a leaf, in six consecutive cache
/// lines: the inverse of its vertex matrix (row-major; zero for a cone leaf), its exact normal and
/// its vertices.
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub(crate) struct LeafRecord {
    pub(crate) inverse: [f64; 36],
    pub(crate) normal: [f64; 6],
    pub(crate) vertices: [u32; 6],
    /// Zero: the sixth line's rest, explicit so that the record is plain data ([`PagedVec`]).
    pub(crate) pad: [u32; 6],
}

/// The prepared hierarchy of one grasp and magnitude: vertices with their forces, every facet
/// ever created (the DAG the descent walks), and the leaves (the final polytope's facets) with
/// what the query needs.
///
/// The tables a query reads (vertices and forces, the descent's normals, the walk nodes and the
/// leaf records) are `PagedVec`s: on huge pages when large (see the private module `pages`). The leaves'
/// contiguous normals are not: the scans read them in order, and a query reads one (the same
/// normal as its record's, whose line it has loaded already).
#[derive(Debug, Clone)]
pub struct Hierarchy {
    pub(super) set: WrenchSet,
    pub(super) settings: HierarchySettings,
    /// Vertices (scaled wrenches) and their forces, `m` per vertex.
    pub(super) points: PagedVec<[f64; 6]>,
    pub(super) forces: PagedVec<[f64; 4]>,
    /// Every facet's normal rounded to `f32` (only the descent reads them, to compare `uᵀd`
    /// among siblings; the plateau-aware finish and the certificate use the leaves' exact normals
    /// and inverses) and the insertion that deleted it.
    pub(super) facet_normals: PagedVec<[f32; 6]>,
    pub(super) deleted_by: Vec<u32>,
    /// Per insertion, the first facet it created and how many.
    pub(super) children: Vec<(u32, u32)>,
    /// Facets `0..roots` are the initial polytope's.
    pub(super) roots: u32,
    /// Facet → leaf index ([`NONE`] for deleted facets).
    pub(super) leaf_of: Vec<u32>,
    /// Leaves: normals (contiguous, for the scans), what the walk reads ([`WalkNode`]), what the
    /// finish and the certificate read ([`LeafRecord`]: `V⁻¹`, normal, vertices), certified gaps.
    pub(super) leaf_normals: Vec<[f64; 6]>,
    pub(super) leaf_walk: PagedVec<WalkNode>,
    pub(super) leaf_records: PagedVec<LeafRecord>,
    pub(super) leaf_gap: Vec<f64>,
    /// Per leaf: a facet through the origin ([`Shape::Cone`]), whose stored normal is
    /// `CONE_SCALE · a_F/‖a_F‖` and whose inverse is not stored (its vertex matrix is singular).
    pub(super) leaf_cone: Vec<bool>,
    /// Whether any leaf is a cone leaf (false for force closure: the query never reads
    /// `leaf_cone` then).
    pub(super) has_cone: bool,
    /// Leaf facets crossed by the seed directions (distinct), padded with copies of the first
    /// to a whole number of [`SeedBlock`]s, and their `f32` normals in those blocks.
    pub(super) seeds: Vec<u32>,
    pub(super) seed_count: u32,
    pub(super) seed_blocks: Vec<SeedBlock>,

    /// σ of the twelve axis points' answers (points `0..12`: `+e_k/σ` at `2k`, `−e_k/σ` at
    /// `2k + 1`), which cancel a refinement's residual; `None` unless [`Shape::ForceClosure`].
    pub(super) axis_sigma: Option<[f64; 12]>,
    pub(super) report: BuildReport,
    /// The per-leaf model of the optimal dual (computed when made, not saved; empty when the
    /// settings never use it).
    pub(super) dual_model: DualModel,
}

impl Hierarchy {
    /// The finished structure from a built hull (every live facet's vertex matrix is inverted
    /// here, once).
    ///
    /// `normals` and `cone` are per facet ever created, in the query's form (docs/method.md
    /// §7.8): `u_F` for a facet the origin's rays cross, `CONE_SCALE · a_F/‖a_F‖` for one through
    /// the origin; `points` are the vertices in scaled coordinates (the hull's own, translated by
    /// the centre, for [`Shape::Cone`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn assemble(
        set: WrenchSet,
        settings: HierarchySettings,
        hull: Hull,
        points: Vec<[f64; 6]>,
        normals: Vec<[f64; 6]>,
        cone: Vec<bool>,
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
                    normal: normals[id],
                    gap: gap[id],
                    cone: cone[id],
                }
            })
            .collect();
        let deleted_by = facets.iter().map(|f| f.deleted_by).collect();
        let children = hull
            .insertions()
            .iter()
            .map(|i| (i.first, i.created))
            .collect();
        // The hull (every facet's vertices, neighbours and exact normal) is not kept: freed
        // before the tables are derived, which lowers the build's peak.
        drop((hull, live, leaf_of, gap, cone));
        Hierarchy::from_tables(Tables {
            set,
            settings,
            points,
            forces,
            facet_normals: normals,
            deleted_by,
            children,
            roots,
            leaves,
            report,
        })
        .map_err(|m| SolverError::Backend(format!("hierarchy: {m}")))
    }

    /// The structure from its stored tables; checks their consistency (a saved file is read
    /// through here) and computes the leaf inverses and seeds.
    pub(super) fn from_tables(tables: Tables) -> Result<Hierarchy, String> {
        let Tables {
            set,
            settings,
            points,
            forces,
            facet_normals,
            deleted_by,
            children,
            roots,
            leaves,
            report,
        } = tables;
        let bad = |m: String| Err(m);
        let m = set.contact_count();
        let n_facets = facet_normals.len();
        let shape = report.shape;
        if shape == Shape::Engine {
            // Nothing to locate: every query goes to the engine.
            if !(points.is_empty() && n_facets == 0 && leaves.is_empty() && children.is_empty()) {
                return bad("a hierarchy answered by the engine holds no tables".into());
            }
            return Ok(Hierarchy {
                set,
                settings,
                points: PagedVec::default(),
                forces: PagedVec::default(),
                facet_normals: PagedVec::default(),
                deleted_by,
                children,
                roots: 0,
                leaf_of: Vec::new(),
                leaf_normals: Vec::new(),
                leaf_walk: PagedVec::default(),
                leaf_records: PagedVec::default(),
                leaf_gap: Vec::new(),
                leaf_cone: Vec::new(),
                has_cone: false,
                seeds: Vec::new(),
                seed_count: 0,
                seed_blocks: Vec::new(),
                axis_sigma: None,
                report,
                dual_model: DualModel::default(),
            });
        }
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
        // Force closure: the first twelve points are the cross-polytope's, on the axes
        // (docs/method.md §7.6).
        let mut axis_sigma = [0.0; 12];
        for (j, sigma) in axis_sigma
            .iter_mut()
            .enumerate()
            .take(if shape == Shape::ForceClosure { 12 } else { 0 })
        {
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
        let mut leaf_gap = Vec::with_capacity(leaves.len());
        let mut leaf_cone = Vec::with_capacity(leaves.len());
        // The records are computed straight into their (huge-page) table, in leaf order.
        let leaf_records = PagedVec::try_from_fn(leaves.len(), |i| {
            let StoredLeaf {
                facet: id,
                neighbours,
                vertices,
                normal,
                gap,
                cone,
            } = leaves[i];
            if neighbours.iter().any(|&n| n as usize >= leaves.len())
                || vertices.iter().any(|&v| v as usize >= points.len())
                || normal != facet_normals[id as usize]
            {
                return Err(format!(
                    "leaf {i} names neighbours or vertices that do not exist"
                ));
            }
            let mut inverse = [0.0; 36];
            if cone {
                // A facet through the origin: no weights (its vertex matrix holds the origin), a
                // normal that must give a direction.
                if shape != Shape::Cone
                    || !normal.iter().all(|x| x.is_finite())
                    || dot(&normal, &normal) == 0.0
                {
                    return Err(format!("leaf {i} is a cone facet without a direction"));
                }
            } else {
                let Some(inv) = vertex_inverse(&points, &vertices) else {
                    return Err(format!("leaf {i} has a singular vertex matrix"));
                };
                for r in 0..6 {
                    for c in 0..6 {
                        inverse[6 * r + c] = inv[(r, c)];
                    }
                }
            }
            leaf_gap.push(gap);
            leaf_cone.push(cone);
            Ok(LeafRecord {
                inverse,
                normal,
                vertices,
                pad: [0; 6],
            })
        })?;
        let leaf_normals = leaves.iter().map(|leaf| leaf.normal).collect();
        let leaf_walk = PagedVec::from_fn(leaves.len(), |i| WalkNode {
            normal: leaves[i].normal.map(|x| x as f32),
            neighbours: leaves[i].neighbours,
            pad: [0; 4],
        });
        let has_cone = leaf_cone.iter().any(|&c| c);
        // The descent's normals in `f32` (the leaves keep theirs exact in `leaf_normals`).
        let facet_normals =
            PagedVec::from_fn(facet_normals.len(), |i| facet_normals[i].map(|x| x as f32));
        let mut hierarchy = Hierarchy {
            set,
            settings,
            points: PagedVec::from(points),
            forces: PagedVec::from(forces),
            facet_normals,
            deleted_by,
            children,
            roots,
            leaf_of,
            leaf_normals,
            leaf_walk,
            leaf_records,
            leaf_gap,
            leaf_cone,
            has_cone,
            seeds: Vec::new(),
            seed_count: 0,
            seed_blocks: Vec::new(),
            axis_sigma: (shape == Shape::ForceClosure).then_some(axis_sigma),
            report,
            dual_model: DualModel::default(),
        };
        let mut seeds = hierarchy.seed_facets(settings.seeds);
        let Some(&first) = seeds.first() else {
            return bad("no seed facets".into());
        };
        hierarchy.seed_count = seeds.len() as u32;
        seeds.resize(seeds.len().div_ceil(SEED_LANES) * SEED_LANES, first);
        hierarchy.seed_blocks = seeds
            .chunks(SEED_LANES)
            .map(|lanes| {
                let mut block = SeedBlock([[0.0; SEED_LANES]; 6]);
                for (l, &s) in lanes.iter().enumerate() {
                    for (c, x) in hierarchy.normal32(s).into_iter().enumerate() {
                        block.0[c][l] = x;
                    }
                }
                block
            })
            .collect();
        hierarchy.seeds = seeds;
        if super::Refine::uses_model(hierarchy.set.magnitude(), &settings) {
            hierarchy.dual_model = DualModel::compute(&hierarchy);
        }
        Ok(hierarchy)
    }

    /// A leaf's normal rounded to `f32`, as the walk and the seed scan compare it.
    #[inline]
    pub(super) fn normal32(&self, leaf: u32) -> [f32; 6] {
        self.leaf_normals[leaf as usize].map(|x| x as f32)
    }

    /// The leaves crossed by `count` fixed directions: the twelve ±axes, then seeded random ones.
    pub(super) fn seed_facets(&self, count: usize) -> Vec<u32> {
        if self.leaf_normals.is_empty() {
            return Vec::new();
        }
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
                scan(&self.leaf_normals, &d)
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

    /// Bytes held by the structure's tables and its dual model (the model is computed after the
    /// build, so the build's memory budget does not bound it).
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.points.memory_bytes()
            + self.forces.memory_bytes()
            + self.facet_normals.memory_bytes()
            + self.deleted_by.capacity() * 4
            + self.children.capacity() * 8
            + self.leaf_of.capacity() * 4
            + self.leaf_normals.capacity() * size_of::<[f64; 6]>()
            + self.leaf_walk.memory_bytes()
            + self.leaf_records.memory_bytes()
            + self.leaf_gap.capacity() * 8
            + self.leaf_cone.capacity()
            + self.seeds.capacity() * 4
            + self.seed_blocks.capacity() * size_of::<SeedBlock>()
            + self.dual_model.memory_bytes()
    }

    /// The answers for the twelve ±axis wrenches (the initial polytope's vertices), which cancel
    /// the residual of refined forces; `None` unless [`Shape::ForceClosure`].
    pub fn axis_forces(&self) -> Option<newton::AxisForces<'_>> {
        Some(newton::AxisForces {
            sigma: self.axis_sigma?,
            forces: &self.forces[..12 * self.set.contact_count()],
        })
    }

    /// The per-leaf model of the optimal dual (empty unless the settings use it).
    pub fn dual_model(&self) -> &DualModel {
        &self.dual_model
    }

    /// What the polytope is built around.
    pub fn shape(&self) -> Shape {
        self.report.shape
    }

    /// Whether leaf `leaf` is a facet through the origin (it bounds the polytope's cone).
    #[inline]
    pub fn is_cone_leaf(&self, leaf: u32) -> bool {
        self.has_cone && self.leaf_cone[leaf as usize]
    }

    /// A leaf's vertices as the columns of `cols`, their forces (`m` per column) in `forces` and
    /// the stored inverse of `cols` in `inverse`: a [`Start::Factored`](crate::engine::Start::Factored) for the engine.
    pub fn leaf_factored(
        &self,
        leaf: u32,
        cols: &mut nalgebra::Matrix6<f64>,
        forces: &mut [[f64; 4]],
        inverse: &mut nalgebra::Matrix6<f64>,
    ) {
        let m = self.set.contact_count();
        let record = &self.leaf_records[leaf as usize];
        for (j, &v) in record.vertices.iter().enumerate() {
            let v = v as usize;
            cols.set_column(j, &Wrench::from(self.points[v]));
            forces[j * m..(j + 1) * m].copy_from_slice(&self.forces[v * m..(v + 1) * m]);
        }
        *inverse = nalgebra::Matrix6::from_row_slice(&record.inverse);
    }
}

/// The inverse of a facet's vertex matrix (the query's barycentric weights are `V⁻¹d`).
pub(super) fn vertex_inverse(points: &[[f64; 6]], vertices: &[u32; 6]) -> Option<Matrix6<f64>> {
    Matrix6::from_fn(|r, c| points[vertices[c] as usize][r]).try_inverse()
}

/// Crossed facet of `d` by a scan of live normals (the seed facets, and the scan locator).
pub(super) fn scan(normals: &[[f64; 6]], d: &ScaledWrench) -> u32 {
    let mut best = (0u32, f64::NEG_INFINITY);
    for (i, u) in normals.iter().enumerate() {
        let g = dot(u, d);
        if g > best.1 {
            best = (i as u32, g);
        }
    }
    best.0
}
