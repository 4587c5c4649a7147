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
//! A grasp that is not force closure is refused with the certificate of [`crate::closure`].
//!
//! `e_F` is a certified bound for every ray through F: for `d ∈ cone(F)` the facet's weights give
//! `σ_up = u_Fᵀd` with feasible forces, and `u_F / h_W(u_F)` certifies `σ_lo = u_Fᵀd / h_W(u_F)`, so
//! `σ_up/σ_lo − 1 = e_F`. The loop refines the facet with the largest `e_F` first (a max-heap with
//! lazy deletion), so ε is the worst gap of the result when the build reaches its target.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

use super::{BuildReport, BuildStop, BuildTraceRow, Hierarchy, HierarchySettings};
use crate::closure::{AxisShots, axis_shots};
use crate::hull::{FacetId, Hull, HullTolerances, Inserted, NONE};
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

/// Certified gap of the twelve axis points.
const AXIS_TOLERANCE: f64 = 1e-9;

/// The twelve points where the axis rays `±e_k` (scaled coordinates) leave `W` (axis k's positive
/// point first) and their forces of σ = 1, `m` per point, from [`axis_shots`], which decides force
/// closure on the way: a grasp that is not is refused with its certificate (grasp units).
fn axis_points(set: &WrenchSet) -> Result<(AxisPoints, Vec<[f64; 4]>), SolverError> {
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
            Ok((points, table))
        }
        AxisShots::NotClosure { certificate } => Err(SolverError::NotForceClosure {
            certificate: certificate
                .map(|u| set.grasp().frame().direction_to_grasp_units(&u).into()),
        }),
    }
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
    let (axes, mut forces) = axis_points(&set)?;
    let tolerances = HullTolerances::default();
    let mut hull = Hull::cross_polytope(
        std::array::from_fn(|k| axes[2 * k]),
        std::array::from_fn(|k| axes[2 * k + 1]),
        tolerances,
    )
    .map_err(|v| SolverError::Backend(format!("hierarchy: initial polytope: {v}")))?;
    observe(&hull);

    let mut support = SupportPoint::new(m);
    let mut gap: Vec<f64> = Vec::new();
    let mut queue = BinaryHeap::new();
    let mut oracle_calls = 0usize;
    let facet_gap = |set: &WrenchSet, u: &[f64; 6]| set.support_value(&Wrench::from(*u)) - 1.0;
    for (id, f) in hull.facets().iter().enumerate() {
        let e = facet_gap(&set, &f.normal);
        oracle_calls += 1;
        gap.push(e);
        queue.push(Queued {
            gap: e,
            facet: id as FacetId,
        });
    }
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
        let p: [f64; 6] = support.wrench.into();
        let live_before = hull.live_count();
        match hull.insert(p, Some(worst.facet)) {
            Inserted::Added(k) => {
                growth = growth.max(hull.live_count().saturating_sub(live_before));
                observe(&hull);
                forces.extend_from_slice(&support.forces);
                let ins = hull.insertions()[k as usize];
                for id in ins.first..ins.first + ins.created {
                    let e = facet_gap(&set, &hull.facets()[id as usize].normal);
                    oracle_calls += 1;
                    gap.push(e);
                    queue.push(Queued { gap: e, facet: id });
                }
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
    let worst_gap = hull
        .facets()
        .iter()
        .zip(&gap)
        .filter(|(f, _)| f.is_live())
        .map(|(_, g)| *g)
        .fold(0.0, f64::max);
    let report = BuildReport {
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
    let mut hierarchy = Hierarchy::assemble(set, *settings, hull, forces, gap, report)?;
    hierarchy.report.build_ms = start.elapsed().as_secs_f64() * 1e3;
    hierarchy.report.memory_bytes = hierarchy.memory_bytes();
    Ok(hierarchy)
}

/// What the finished structure will hold per live facet and per facet ever created, for the memory
/// budget: the DAG (normal, deletion, leaf index) for every facet, the leaf tables for live ones.
fn estimated_memory(hull: &Hull, m: usize) -> usize {
    let all = hull.facets().len() * (48 + 4 + 4 + 8);
    let leaves = hull.live_count() * (48 + 24 + 24 + 288 + 8);
    let points = hull.points().len() * (48 + 32 * m);
    all + leaves + points
}
