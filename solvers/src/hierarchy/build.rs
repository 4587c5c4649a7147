//! The offline build (the seed paper's Algorithm 1): grow a polytope inside `W` from support points
//! until its worst certified facet gap is below ε or a budget runs out.
//!
//! ```text
//!     P_0 = conv{±e_k / σ*(±e_k)}                  the cross-polytope of the twelve axis points
//!     while the worst live facet F has e_F = h_W(u_F) − 1 > ε and no budget is spent:
//!         p = s_W(u_F)                              the support point beyond F (with its forces)
//!         delete the facets p sees, join the horizon to p    (crate::hull)
//!         e_G = h_W(u_G) − 1 for each new facet G   (one oracle call each)
//! ```
//!
//! The initial polytope is the cross-polytope of the points where the twelve axis rays leave `W`
//! (twelve engine shots, [`crate::closure::axis_shots`], that decide force closure on the way;
//! forces of σ = 1 come with them) rather than a single simplex:
//! it holds the origin strictly inside exactly when the grasp is force closure (docs/method.md §2),
//! its 64 facets are diagonal and well conditioned, and it respects the symmetry of symmetric grasps.
//! A grasp that is not force closure is built around an interior point `c` of `W` instead
//! (docs/method.md §7.8, [`Shape::Cone`]): a simplex of seven support points around their mean `c`,
//! the origin inserted as a vertex, the hull grown in `x − c`, and each facet's normal turned into
//! the query's form (`u_F = a_F/b_F`, or the direction of a facet through the origin). A set
//! without interior has no polytope ([`Shape::Engine`]): every query goes to the engine.
//!
//! `e_F` is a certified bound for every ray through F: for `d ∈ cone(F)` the facet's weights give
//! `σ_up = u_Fᵀd` with feasible forces, and `u_F / h_W(u_F)` certifies `σ_lo = u_Fᵀd / h_W(u_F)`, so
//! `σ_up/σ_lo − 1 = e_F`. The loop refines the facet with the largest `e_F` first (a max-heap with
//! lazy deletion), so ε is the worst gap of the result when the build reaches its target.
//!
//! The gaps of an insertion's new facets (one oracle call each) are computed in parallel with
//! rayon when there are enough of them, and recorded in facet order: the hierarchy is the same
//! whatever the thread count (`tests/build_threads.rs`). The finished structure keeps per leaf
//! what the query reads and per facet ever created only the descent's `f32` normal, deletion and
//! leaf index (docs/method.md §7.6).

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

use super::structure::{CONE_OFFSET, CONE_SCALE};
use super::{BuildReport, BuildStop, BuildTraceRow, Hierarchy, HierarchySettings, Shape, Tables};
use crate::closure::{AxisShots, axis_shots};
use rayon::prelude::*;

use crate::hull::{Facet, FacetId, Hull, HullTolerances, Inserted, NONE, dot};
use crate::model::{Grasp, Magnitude, Wrench};
use crate::oracle::{SupportOracle, SupportPoint, WrenchSet};
use crate::sampling::unit_wrench;
use crate::solution::SolverError;

/// A facet in the build's queue, ordered by its certified gap.
#[derive(Clone, Copy, PartialEq)]
struct Queued {
    gap: f64,
    facet: FacetId,
}

impl Eq for Queued {}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Queued {
    fn cmp(&self, other: &Self) -> Ordering {
        self.gap
            .total_cmp(&other.gap)
            .then(other.facet.cmp(&self.facet))
    }
}

/// The build's probe directions for the trace: each keeps the facet its ray crosses, moved to the
/// children of that facet when an insertion deletes it (one descent step).
struct Probes {
    directions: Vec<[f64; 6]>,
    facets: Vec<FacetId>,
    gaps: Vec<f64>,
}

impl Probes {
    fn new(count: usize, hull: &Hull, seed: u64) -> Probes {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let directions: Vec<[f64; 6]> = (0..count).map(|_| unit_wrench(&mut rng).into()).collect();
        let facets = directions
            .iter()
            .map(|d| hull.farthest_facet(d).0)
            .collect();
        Probes {
            directions,
            facets,
            gaps: vec![0.0; count],
        }
    }

    /// Follows the insertions since the last call, then reads each probe's gap.
    fn update(&mut self, hull: &Hull, gap: &[f64]) -> (f64, f64) {
        let facets = hull.facets();
        for (d, f) in self.directions.iter().zip(self.facets.iter_mut()) {
            while facets[*f as usize].deleted_by != NONE {
                let ins = hull.insertions()[facets[*f as usize].deleted_by as usize];
                let mut best = (NONE, f64::NEG_INFINITY);
                for id in ins.first..ins.first + ins.created {
                    let g = facets[id as usize].gauge(d);
                    if g > best.1 {
                        best = (id, g);
                    }
                }
                *f = best.0;
            }
            // Ties between coplanar children: climb to the best neighbour.
            loop {
                let here = facets[*f as usize].gauge(d);
                let next = facets[*f as usize]
                    .neighbours
                    .iter()
                    .copied()
                    .max_by(|a, b| {
                        facets[*a as usize]
                            .gauge(d)
                            .total_cmp(&facets[*b as usize].gauge(d))
                    })
                    .unwrap_or(*f);
                if facets[next as usize].gauge(d) > here * (1.0 + 1e-14) {
                    *f = next;
                } else {
                    break;
                }
            }
        }
        for (g, f) in self.gaps.iter_mut().zip(&self.facets) {
            *g = gap[*f as usize];
        }
        self.gaps.sort_unstable_by(f64::total_cmp);
        let worst = self.gaps.last().copied().unwrap_or(0.0);
        let median = self.gaps.get(self.gaps.len() / 2).copied().unwrap_or(0.0);
        (worst, median)
    }
}

/// The time of assembling the structure after the insertions, as a share of the insertion
/// loop's (measured with `examples/build_memory.rs --time` on 4-contact sphere grasps, all four
/// magnitudes, budgets of 0.2–1 s).
const ASSEMBLY_SHARE: f64 = 0.18;

/// The twelve axis points `±e_k / σ*(±e_k)` (scaled coordinates), axis k's positive one first.
type AxisPoints = [[f64; 6]; 12];

/// The axis points and their forces (`m` per point): the start of a force-closure build.
type AxisStart = (AxisPoints, Vec<[f64; 4]>);

/// The simplex around an interior point (hull in `x − c`), its points' forces, the centre `c` and
/// the simplex's vertices: the start of a cone build.
type InteriorStart = (Hull, Vec<[f64; 4]>, [f64; 6], Vec<[f64; 6]>);

/// Certified gap of the twelve axis points.
const AXIS_TOLERANCE: f64 = 1e-9;

/// The twelve points where the axis rays `±e_k` (scaled coordinates) leave `W` (axis k's positive
/// point first) and their forces of σ = 1, `m` per point, from [`axis_shots`], which decides force
/// closure on the way; `None` when the grasp is not force closure (or an axis was undecided).
fn axis_points(set: &WrenchSet) -> Result<Option<AxisStart>, SolverError> {
    match axis_shots(set, AXIS_TOLERANCE)? {
        AxisShots::Closure { sigma, forces } => {
            let points = std::array::from_fn(|j| {
                let mut point = [0.0; 6];
                let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                point[j / 2] = sign / sigma[j];
                point
            });
            // The build appends every support point's forces to this table; starting it at a
            // power of two keeps its growth (and the structure's reported memory) what it was
            // when the table was collected from an iterator.
            let mut table = Vec::with_capacity(forces.len().next_power_of_two());
            table.extend_from_slice(&forces);
            Ok(Some((points, table)))
        }
        AxisShots::NotClosure { .. } => Ok(None),
    }
}

/// Directions whose support points [`interior`] chooses from: the twelve ±axes and seeded random
/// ones.
const INTERIOR_DIRECTIONS: usize = 64;

/// Below this relative distance from the affine hull of the points chosen so far, a support
/// point adds no dimension: `W` is taken to have no interior (see [`interior`]).
const FLAT: f64 = 1e-8;

/// Facets with `b_F = 1 + a_Fᵀc` below this (the origin within 10% of the facet's plane, in the
/// gauge from `c`) are not refined by the build (see [`build_observed`]).
const NEAR_ORIGIN: f64 = 0.1;

/// A grasp that is not force closure, built around an interior point (docs/method.md §7.8).
struct Centred {
    /// The centre `c` (scaled coordinates): the hull works in `x − c`.
    centre: [f64; 6],
    /// The origin's point index, once it is a vertex.
    origin: Option<u32>,
    /// The points in scaled coordinates (the hull holds them translated by `−c`).
    points: Vec<[f64; 6]>,
}

impl Centred {
    /// A facet's normal in the query's form and whether it passes through the origin: with the
    /// hull's `a_F` (`a_Fᵀ(x − c) ≤ 1`), `b_F = 1 + a_Fᵀc`; `u_F = a_F / b_F` when `b_F` exceeds
    /// [`CONE_OFFSET`], else `CONE_SCALE · a_F/‖a_F‖`.
    fn query_normal(&self, a: &[f64; 6], vertices: &[u32; 6]) -> ([f64; 6], bool, f64) {
        let b = 1.0 + dot(a, &self.centre);
        let through = self.origin.is_some_and(|o| vertices.contains(&o));
        if through || !(b > CONE_OFFSET) {
            let n = dot(a, a).sqrt();
            (a.map(|x| CONE_SCALE * x / n), true, b)
        } else {
            (a.map(|x| x / b), false, b)
        }
    }
}

/// An interior point of `W` and a simplex around it: the support points of
/// [`INTERIOR_DIRECTIONS`] directions, seven of them chosen greedily to be far from the affine hull
/// of those chosen before (the first the farthest from their mean), and `c` the mean of the seven,
/// which the simplex holds strictly inside (its barycentric weights are all 1/7, checked by
/// [`Hull::simplex`]). `None` when the support points span less than R⁶ (to [`FLAT`] of their
/// spread): `W` then has no interior. Returns the hull (in `x − c`), the seven points' forces and
/// the centre.
fn interior(set: &WrenchSet, tolerances: HullTolerances) -> Option<InteriorStart> {
    use rand::SeedableRng;
    let m = set.contact_count();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0xce47_e5ed);
    let mut support = SupportPoint::new(m);
    let mut points = Vec::with_capacity(INTERIOR_DIRECTIONS);
    let mut forces = Vec::with_capacity(INTERIOR_DIRECTIONS * m);
    for k in 0..INTERIOR_DIRECTIONS {
        let u = if k < 12 {
            let mut e = Wrench::zeros();
            e[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
            e
        } else {
            unit_wrench(&mut rng)
        };
        set.support(&u, &mut support);
        let p: [f64; 6] = support.wrench.into();
        if p.iter().any(|x| !x.is_finite()) {
            return None;
        }
        points.push(p);
        forces.extend_from_slice(&support.forces);
    }
    let sub = |a: &[f64; 6], b: &[f64; 6]| -> [f64; 6] { std::array::from_fn(|i| a[i] - b[i]) };
    let n = points.len() as f64;
    let mean: [f64; 6] = std::array::from_fn(|i| points.iter().map(|p| p[i]).sum::<f64>() / n);
    let first = (0..points.len()).max_by(|&i, &j| {
        let (a, b) = (sub(&points[i], &mean), sub(&points[j], &mean));
        dot(&a, &a).total_cmp(&dot(&b, &b))
    })?;
    let spread = points
        .iter()
        .map(|p| dot(&sub(p, &points[first]), &sub(p, &points[first])).sqrt())
        .fold(0.0, f64::max);
    if !(spread > 0.0) {
        return None;
    }
    let mut chosen = vec![first];
    let mut basis: Vec<[f64; 6]> = Vec::with_capacity(6);
    for _ in 0..6 {
        let residual = |p: &[f64; 6]| {
            let mut r = sub(p, &points[first]);
            for q in &basis {
                let t = dot(&r, q);
                r = std::array::from_fn(|i| r[i] - t * q[i]);
            }
            r
        };
        // The origin (the support point of every direction `W` does not reach) is inserted as a
        // vertex afterwards, never chosen here.
        let (best, r) = points
            .iter()
            .enumerate()
            .filter(|(_, p)| dot(p, p) > (FLAT * spread) * (FLAT * spread))
            .map(|(i, p)| (i, residual(p)))
            .max_by(|a, b| dot(&a.1, &a.1).total_cmp(&dot(&b.1, &b.1)))?;
        let norm = dot(&r, &r).sqrt();
        if !(norm > FLAT * spread) {
            return None;
        }
        chosen.push(best);
        basis.push(r.map(|x| x / norm));
    }
    let centre: [f64; 6] =
        std::array::from_fn(|i| chosen.iter().map(|&j| points[j][i]).sum::<f64>() / 7.0);
    let simplex: [[f64; 6]; 7] = std::array::from_fn(|k| sub(&points[chosen[k]], &centre));
    let hull = Hull::simplex(simplex, tolerances).ok()?;
    let mut table = Vec::with_capacity((8 * m).next_power_of_two());
    let mut vertices = Vec::with_capacity(8);
    for &j in &chosen {
        table.extend_from_slice(&forces[j * m..(j + 1) * m]);
        vertices.push(points[j]);
    }
    Some((hull, table, centre, vertices))
}

/// The hierarchy of a set without interior: no tables, every query answered by the engine.
fn engine_only(
    set: WrenchSet,
    settings: &HierarchySettings,
    start: Instant,
) -> Result<Hierarchy, SolverError> {
    let report = BuildReport {
        shape: Shape::Engine,
        stop: BuildStop::Target,
        insertions: 0,
        vertices: 0,
        facets: 0,
        facets_created: 0,
        worst_gap: 0.0,
        refused: 0,
        skipped: 0,
        oracle_calls: INTERIOR_DIRECTIONS,
        build_ms: start.elapsed().as_secs_f64() * 1e3,
        memory_bytes: 0,
        trace: Vec::new(),
    };
    Hierarchy::from_tables(Tables {
        set,
        settings: *settings,
        points: Vec::new(),
        forces: Vec::new(),
        facet_normals: Vec::new(),
        deleted_by: Vec::new(),
        children: Vec::new(),
        roots: 0,
        leaves: Vec::new(),
        report,
    })
    .map_err(|m| SolverError::Backend(format!("hierarchy: {m}")))
}

/// Builds the hierarchy of `grasp` under `magnitude` (see the module docs).
pub fn build(
    grasp: &Grasp,
    magnitude: Magnitude,
    settings: &HierarchySettings,
) -> Result<Hierarchy, SolverError> {
    build_observed(grasp, magnitude, settings, &mut |_| {})
}

/// As [`build()`], calling `observe` with the hull after every accepted insertion (and once with
/// the initial polytope): how the tests check the hull's invariants throughout a build.
pub fn build_observed(
    grasp: &Grasp,
    magnitude: Magnitude,
    settings: &HierarchySettings,
    observe: &mut dyn FnMut(&Hull),
) -> Result<Hierarchy, SolverError> {
    settings.validate()?;
    let epsilon = settings.epsilon_for(magnitude);
    let start = Instant::now();
    let set = WrenchSet::new(grasp, magnitude);
    let m = set.contact_count();
    let tolerances = HullTolerances::default();
    let (mut hull, mut forces, mut centred) = match axis_points(&set)? {
        Some((axes, forces)) => {
            let hull = Hull::cross_polytope(
                std::array::from_fn(|k| axes[2 * k]),
                std::array::from_fn(|k| axes[2 * k + 1]),
                tolerances,
            )
            .map_err(|v| SolverError::Backend(format!("hierarchy: initial polytope: {v}")))?;
            (hull, forces, None)
        }
        // Not force closure: around an interior point, with the origin as a vertex
        // (docs/method.md §7.8); without an interior, the engine answers.
        None => match interior(&set, tolerances) {
            Some((hull, forces, centre, points)) => (
                hull,
                forces,
                Some(Centred {
                    centre,
                    origin: None,
                    points,
                }),
            ),
            None => return engine_only(set, settings, start),
        },
    };
    if let Some(c) = centred.as_mut() {
        let origin = c.centre.map(|x| -x);
        if let Inserted::Added(_) = hull.insert(origin, None) {
            c.origin = Some(c.points.len() as u32);
            c.points.push([0.0; 6]);
            forces.extend(std::iter::repeat_n([0.0; 4], m));
        }
    }
    observe(&hull);

    let mut support = SupportPoint::new(m);
    let mut gap: Vec<f64> = Vec::new();
    let mut queue = BinaryHeap::new();
    let mut oracle_calls = 0usize;
    let facet_gap = |set: &WrenchSet, u: &[f64; 6]| set.support_value(&Wrench::from(*u)) - 1.0;
    // Not force closure: the facets' normals in the query's form, whether each passes through
    // the origin, and its gap: `h_W(u_F) − 1 = (h_W(a_F) − b_F)/b_F`, or the cone gap
    // `h_W(a_F) − b_F` of a facet through the origin.
    let mut normals: Vec<[f64; 6]> = Vec::new();
    let mut cone: Vec<bool> = Vec::new();
    let mut unqueued: Vec<bool> = Vec::new();
    // The facets through the origin are not refined: the polytope's cone is a polyhedral cone
    // whose facet count grows with the square of its rays (a 4-contact grasp reached 10⁵ facets
    // at 300 insertions), so a wrench outside it is certified or answered by the engine instead.
    // Nor are the facets near the origin (`b_F` below `NEAR_ORIGIN`): rays between the cones of
    // `P` and `W` have no finite gap, so no build reaches ε near the cone's boundary; those
    // facets keep their certified gaps and a query through them is refined by the engine.
    let centred_gap = |set: &WrenchSet, c: &Centred, a: &[f64; 6], vertices: &[u32; 6]| {
        let (u, through, b) = c.query_normal(a, vertices);
        let e = set.support_value(&Wrench::from(*a)) - b;
        let queued = !through && b >= NEAR_ORIGIN;
        (u, queued, through, if through { e } else { e / b })
    };
    // Each new facet's gap (one oracle call) and, for a cone build, its query normal: computed
    // in parallel over an insertion's new facets (rayon), collected in facet order, so that the
    // hierarchy is the same whatever the thread count.
    let probe = |set: &WrenchSet, c: Option<&Centred>, f: &Facet| match c {
        None => NewFacet {
            normal: None,
            gap: facet_gap(set, &f.normal),
            queued: true,
            through: false,
        },
        Some(c) => {
            let (u, queued, through, e) = centred_gap(set, c, &f.normal, &f.vertices);
            NewFacet {
                normal: Some(u),
                gap: e,
                queued,
                through,
            }
        }
    };
    let mut new_facets: Vec<NewFacet> = Vec::new();
    let mut record = |hull: &Hull,
                      centred: Option<&Centred>,
                      first: FacetId,
                      count: u32,
                      normals: &mut Vec<[f64; 6]>,
                      cone: &mut Vec<bool>,
                      unqueued: &mut Vec<bool>,
                      gap: &mut Vec<f64>,
                      queue: &mut BinaryHeap<Queued>| {
        let facets = &hull.facets()[first as usize..(first + count) as usize];
        // As in the hull: only insertions large enough to split are handed to rayon's pool.
        if facets.len() >= 2 * PARALLEL_FACETS && rayon::current_num_threads() > 1 {
            facets
                .par_iter()
                .with_min_len(PARALLEL_FACETS)
                .map(|f| probe(&set, centred, f))
                .collect_into_vec(&mut new_facets);
        } else {
            new_facets.clear();
            new_facets.extend(facets.iter().map(|f| probe(&set, centred, f)));
        }
        for (id, n) in (first..).zip(&new_facets) {
            if let Some(u) = n.normal {
                normals.push(u);
                cone.push(n.through);
                unqueued.push(!n.queued);
            }
            gap.push(n.gap);
            if n.queued {
                queue.push(Queued {
                    gap: n.gap,
                    facet: id,
                });
            }
        }
        count as usize
    };
    oracle_calls += record(
        &hull,
        centred.as_ref(),
        0,
        hull.facets().len() as u32,
        &mut normals,
        &mut cone,
        &mut unqueued,
        &mut gap,
        &mut queue,
    );
    let mut probes = settings
        .trace_build
        .then(|| Probes::new(settings.probes, &hull, 0x5eed));
    let mut trace = Vec::new();
    let mut refused = 0usize;
    let mut skipped = 0usize;
    let mut growth = 0usize;
    let stop = loop {
        let Some(worst) = queue.peek().copied() else {
            break BuildStop::Target;
        };
        let facet = hull.facets()[worst.facet as usize];
        if !facet.is_live() {
            queue.pop();
            continue;
        }
        if worst.gap <= epsilon {
            break BuildStop::Target;
        }
        // One insertion adds many facets at once: stop before one that could cross the budget,
        // judged by the largest net growth of an insertion so far (issue 16: up to 9% over).
        if hull.live_count() + growth > settings.max_facets {
            break BuildStop::Facets;
        }
        let memory = estimated_memory(&hull, m) + forces.capacity() * 32 + gap.capacity() * 8;
        if memory >= settings.max_memory_bytes {
            break BuildStop::Memory;
        }
        // Assembling the finished structure (leaf inverses, neighbours, seeds) costs time in
        // proportion to the facets, measured at 12–22% of the insertion loop's (issue 16: builds
        // ran 11–22% over their time budget): the loop leaves it that share of the budget.
        if start.elapsed().as_secs_f64() * (1.0 + ASSEMBLY_SHARE) >= settings.max_build_seconds {
            break BuildStop::Time;
        }
        queue.pop();
        set.support(&Wrench::from(facet.normal), &mut support);
        oracle_calls += 1;
        let mut p: [f64; 6] = support.wrench.into();
        if let Some(c) = centred.as_ref() {
            p = std::array::from_fn(|i| p[i] - c.centre[i]);
        }
        let live_before = hull.live_count();
        match hull.insert(p, Some(worst.facet)) {
            Inserted::Added(k) => {
                growth = growth.max(hull.live_count().saturating_sub(live_before));
                observe(&hull);
                forces.extend_from_slice(&support.forces);
                if let Some(c) = centred.as_mut() {
                    c.points.push(support.wrench.into());
                }
                let ins = hull.insertions()[k as usize];
                oracle_calls += record(
                    &hull,
                    centred.as_ref(),
                    ins.first,
                    ins.created,
                    &mut normals,
                    &mut cone,
                    &mut unqueued,
                    &mut gap,
                    &mut queue,
                );
            }
            // Not beyond by more than the hull's tolerance: the gap is rounding; the facet
            // stays, out of the queue.
            Inserted::Inside => skipped += 1,
            // The facet keeps its (certified) gap; it is not tried again.
            Inserted::Refused(_) => refused += 1,
        }
        if let Some(probes) = probes.as_mut() {
            let (probe_worst, probe_median) = probes.update(&hull, &gap);
            trace.push(BuildTraceRow {
                insertions: hull.insertions().len(),
                vertices: hull.points().len(),
                facets: hull.live_count(),
                worst_gap: probe_worst,
                median_gap: probe_median,
                time_ms: start.elapsed().as_secs_f64() * 1e3,
                memory_bytes: estimated_memory(&hull, m) + forces.len() * 32,
            });
        }
    };
    // The queue (with its lazily deleted entries) is not part of the structure: freed before
    // the structure is assembled, which lowers the build's peak.
    drop(queue);
    drop(new_facets);
    // Over the facets the build refines (for a cone: not those through or near the origin).
    let worst_gap = hull
        .facets()
        .iter()
        .zip(&gap)
        .enumerate()
        .filter(|(id, (f, _))| f.is_live() && !unqueued.get(*id).copied().unwrap_or(false))
        .map(|(_, (_, g))| *g)
        .fold(0.0, f64::max);
    let (shape, points, normals, cone) = match centred {
        None => (
            Shape::ForceClosure,
            hull.points().to_vec(),
            hull.facets().iter().map(|f| f.normal).collect(),
            vec![false; hull.facets().len()],
        ),
        Some(c) => {
            // A leaf whose vertex matrix is singular in the original coordinates (its plane
            // within rounding of the origin) holds no weights: it is treated as a facet through
            // the origin, whose location is answered by its certificate or the engine.
            let mut cone = cone;
            let mut normals = normals;
            for (id, f) in hull.facets().iter().enumerate() {
                if f.is_live()
                    && !cone[id]
                    && super::structure::vertex_inverse(&c.points, &f.vertices).is_none()
                {
                    cone[id] = true;
                    let n = dot(&normals[id], &normals[id]).sqrt();
                    normals[id] = normals[id].map(|x| CONE_SCALE * x / n);
                }
            }
            (Shape::Cone, c.points, normals, cone)
        }
    };
    let report = BuildReport {
        shape,
        stop,
        insertions: hull.insertions().len(),
        vertices: hull.points().len(),
        facets: hull.live_count(),
        facets_created: hull.facets().len(),
        worst_gap,
        refused,
        skipped,
        oracle_calls,
        build_ms: 0.0,
        memory_bytes: 0,
        trace,
    };
    let mut hierarchy = Hierarchy::assemble(
        set, *settings, hull, points, normals, cone, forces, gap, report,
    )?;
    hierarchy.report.build_ms = start.elapsed().as_secs_f64() * 1e3;
    hierarchy.report.memory_bytes = hierarchy.memory_bytes();
    Ok(hierarchy)
}

/// What the finished structure will hold per live facet and per facet ever created, for the memory
/// budget ([`Hierarchy::memory_bytes`]): the DAG (`f32` normal, deletion, leaf index: 32 bytes) for
/// every facet, the leaf tables (exact normal 48, walk node 64, vertices 24, inverse 288, gap 8,
/// cone flag 1: 433 bytes) for live ones, and the points with their forces.
fn estimated_memory(hull: &Hull, m: usize) -> usize {
    let all = hull.facets().len() * (24 + 4 + 4);
    let leaves = hull.live_count() * (48 + 64 + 24 + 288 + 8 + 1);
    let points = hull.points().len() * (48 + 32 * m);
    all + leaves + points
}

/// What [`build_observed`] records of a new facet: its gap, whether it is queued, and for a cone
/// build its query normal and whether it passes through the origin.
struct NewFacet {
    normal: Option<[f64; 6]>,
    gap: f64,
    queued: bool,
    through: bool,
}

/// The fewest new facets a rayon task probes; an insertion with fewer than twice this many (or
/// a pool of one thread) probes them on the calling thread, where rayon's hand-off would cost
/// more than it saves.
const PARALLEL_FACETS: usize = 32;
