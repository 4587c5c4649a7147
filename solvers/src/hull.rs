//! A robust incremental convex hull in R⁶ around the origin: the polytope the hierarchy grows
//! inside the grasp wrench set (`docs/method.md §7`).
//!
//! Beneath–beyond: the hull starts from a simplicial polytope holding the origin strictly inside
//! (a simplex, or the cross-polytope of six axis points and their opposites) and takes one point at
//! a time. Every facet is a simplex of six vertices stored as the half-space
//!
//! ```text
//!     uᵀx ≤ 1,    u = V⁻ᵀ 1    (V = [v_1 … v_6], so uᵀv_j = 1 on the vertices)
//! ```
//!
//! which is possible exactly because the origin is strictly inside (no facet plane passes through
//! it), and which fixes the orientation for free: the origin side is the inner side. `uᵀx` is then
//! the gauge of the facet's cone at `x`, so `uᵀp − 1` is how far a point lies beyond a facet
//! *relative to the facet's distance from the origin* — the tolerances below are in those units,
//! which are relative to the wrench scale and do not change when the set is scaled.
//!
//! Inserting a point `p` beyond a facet deletes every facet `p` sees (`uᵀp > 1 − coplanar`,
//! grown by breadth-first search from that facet; facets `p` is coplanar with are deleted too, so
//! that flat regions are re-fanned from `p` instead of getting slivers) and joins each horizon
//! ridge to `p`. The new facets replace the deleted ones; an [`Insertion`] records which (this
//! record is the hierarchy's parent → children relation: the new facets of an insertion cover the
//! cones of the facets it deleted).
//!
//! Robustness, because degenerate and co-planar input is the normal case (symmetric grasps, the
//! 4-dimensional pieces of a `normal-sum` wrench set):
//!
//! * points within [`HullTolerances::visible`] of the hull are skipped (duplicates included);
//! * an insertion is staged and checked before anything changes: every new facet must be well
//!   conditioned (its vertex matrix' 1-norm condition number below
//!   [`HullTolerances::max_condition`]), its plane must keep a distance from the origin, it must
//!   hold the opposite vertex of each of its neighbours on its inner side (local convexity at
//!   every new ridge), each new ridge must be shared by exactly two new facets, and the new facets
//!   must form one connected fan. A failed check retries with a coarser coplanarity tolerance and
//!   is otherwise refused ([`Inserted::Refused`]), leaving the hull as it was. The per-facet checks
//!   (plane, conditioning, distance, convexity) of a large insertion run in parallel (rayon); the
//!   first failure in facet order is the refusal, so the outcome is the same on any thread count;
//! * [`Hull::check`] verifies the invariants from scratch (every ridge shared by exactly two live
//!   facets, every point on the inner side of every live facet, vertices on their facets' planes,
//!   the origin strictly inside) and is run after every insertion in the tests.
//!
//! A closed, connected, locally convex simplicial surface around the origin bounds a convex
//! polytope, so the local checks keep the hull convex; the hierarchy still certifies every answer
//! at query time, so a defect that slipped through costs speed, never a wrong number.

use std::collections::{HashMap, VecDeque};

use nalgebra::{Matrix6, Vector6};
use rayon::prelude::*;

/// Index of a facet in [`Hull::facets`] (facets are never removed, only marked deleted).
pub type FacetId = u32;

/// "No facet" / "not deleted".
pub const NONE: u32 = u32::MAX;

/// The numerical tolerances of the hull, in gauge units (`uᵀp − 1`, relative to a facet's distance
/// from the origin) unless stated otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullTolerances {
    /// A point is beyond a facet when `uᵀp > 1 + visible`; within `visible` it is coplanar.
    pub visible: f64,
    /// Local convexity: a new facet must hold each neighbour's opposite vertex within
    /// `uᵀx ≤ 1 + convex`. Looser than `visible`, because two new facets in one flat region meet
    /// at a ridge whose fold is pure rounding, amplified by the facets' conditioning.
    pub convex: f64,
    /// Largest 1-norm condition number of a new facet's vertex matrix.
    pub max_condition: f64,
    /// Smallest distance of a facet plane from the origin, relative to the largest point norm.
    pub min_plane_distance: f64,
}

impl Default for HullTolerances {
    fn default() -> Self {
        HullTolerances {
            visible: 1e-9,
            convex: 1e-8,
            max_condition: 1e12,
            min_plane_distance: 1e-9,
        }
    }
}

/// One simplicial facet `uᵀx ≤ 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Facet {
    /// Its six vertices (indices into [`Hull::points`]).
    pub vertices: [u32; 6],
    /// `neighbours[k]` shares the ridge opposite `vertices[k]`.
    pub neighbours: [FacetId; 6],
    /// `u` with `uᵀv = 1` on the vertices.
    pub normal: [f64; 6],
    /// The insertion that deleted it ([`NONE`] while it is a facet of the hull).
    pub deleted_by: u32,
}

impl Facet {
    /// Whether it is a facet of the current hull.
    pub fn is_live(&self) -> bool {
        self.deleted_by == NONE
    }

    /// `uᵀx`.
    #[inline]
    pub fn gauge(&self, x: &[f64; 6]) -> f64 {
        dot(&self.normal, x)
    }
}

/// One accepted insertion: the point, the facets it deleted and the (contiguous) facets it created.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Insertion {
    /// The inserted point.
    pub point: u32,
    /// How many facets it deleted.
    pub deleted: u32,
    /// First facet it created; it created `created` facets, `first..first + created`.
    pub first: FacetId,
    /// How many facets it created.
    pub created: u32,
}

/// Why an insertion was refused (the hull is unchanged).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// A new facet's vertex matrix is numerically singular (the point is nearly on a ridge's span).
    IllConditioned,
    /// A new facet's plane passes (nearly) through the origin.
    ThroughOrigin,
    /// A new facet does not hold a neighbour's opposite vertex on its inner side.
    NotConvex,
    /// The horizon is not a closed connected 4-manifold (the visible region is not a ball).
    BadHorizon,
}

/// The outcome of [`Hull::insert`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Inserted {
    /// The point is now a vertex; the index of the insertion in [`Hull::insertions`].
    Added(u32),
    /// The point is not strictly beyond the hull (or beyond the given facet): nothing changed.
    Inside,
    /// The insertion failed its checks even with the coarser tolerance: nothing changed.
    Refused(Refusal),
}

/// A violated invariant found by [`Hull::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct Violation(pub String);

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The hull: points, every facet ever created (live and deleted), and the insertions.
#[derive(Debug, Clone)]
pub struct Hull {
    points: Vec<[f64; 6]>,
    facets: Vec<Facet>,
    insertions: Vec<Insertion>,
    live: usize,
    /// Largest point norm (the wrench scale of the plane-distance test).
    scale: f64,
    tolerances: HullTolerances,
    /// Scratch of the insertion search: per facet, the insertion attempt that last classified it.
    stamp: Vec<u32>,
    beyond: Vec<bool>,
    attempt: u32,
}

/// A new facet before it is committed.
struct Staged {
    vertices: [u32; 6],
    neighbours: [FacetId; 6],
    normal: [f64; 6],
}

/// The fewest staged facets a rayon task checks; an insertion with fewer than twice this many
/// (or a pool of one thread) checks them on the calling thread, where rayon's hand-off would cost
/// more than it saves.
const PARALLEL_STAGED: usize = 32;

/// The hash of the ridge table: four vertex indices mixed by multiply–xorshift (the keys are
/// small integers chosen by the build, not by an adversary, so the standard library's SipHash,
/// which cost a fifth of the build, buys nothing here). Deterministic: the table is only
/// looked up, never iterated.
#[derive(Clone, Copy, Default)]
struct RidgeHash;

impl std::hash::BuildHasher for RidgeHash {
    type Hasher = RidgeHasher;
    fn build_hasher(&self) -> RidgeHasher {
        RidgeHasher(0)
    }
}

/// The state of [`RidgeHash`].
struct RidgeHasher(u64);

impl std::hash::Hasher for RidgeHasher {
    fn finish(&self) -> u64 {
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^ (h >> 33)
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }
    fn write_u32(&mut self, x: u32) {
        self.write_u64(u64::from(x));
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(23) ^ x).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
}

#[inline]
pub(crate) fn dot(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]) + (a[4] * b[4] + a[5] * b[5])
}

fn norm(a: &[f64; 6]) -> f64 {
    dot(a, a).sqrt()
}

/// `u = V⁻ᵀ1` for the vertex matrix `V` of `points[vertices]`, with its 1-norm condition number;
/// `None` when `V` is singular.
fn plane(points: &[[f64; 6]], vertices: &[u32; 6]) -> Option<([f64; 6], f64)> {
    let v = Matrix6::from_fn(|r, c| points[vertices[c] as usize][r]);
    let inv = v.try_inverse()?;
    // u = V⁻ᵀ1: the column sums of V⁻¹.
    let u: [f64; 6] = std::array::from_fn(|j| inv.column(j).sum());
    let norm_1 = |m: &Matrix6<f64>| {
        (0..6)
            .map(|k| m.column(k).iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let condition = norm_1(&v) * norm_1(&inv);
    if !(condition.is_finite() && u.iter().all(|x| x.is_finite())) {
        return None;
    }
    Some((u, condition))
}

impl Hull {
    /// The cross-polytope `conv{±a_k e_k}` of twelve points, `axes[k] = a_k e_k` and
    /// `opposite[k] = −b_k e_k` (`a_k, b_k > 0` along axis k only): 64 facets, one per sign
    /// pattern, well conditioned, the origin strictly inside. The points are numbered axis by axis:
    /// `a_k e_k` is point `2k`, `−b_k e_k` point `2k + 1`.
    pub fn cross_polytope(
        axes: [[f64; 6]; 6],
        opposite: [[f64; 6]; 6],
        tolerances: HullTolerances,
    ) -> Result<Hull, Violation> {
        let mut points = Vec::with_capacity(12);
        for k in 0..6 {
            for p in [axes[k], opposite[k]] {
                for (j, x) in p.iter().enumerate() {
                    if (j == k) != (*x != 0.0) || !x.is_finite() {
                        return Err(Violation(format!(
                            "cross-polytope point on axis {k} has component {j} = {x}"
                        )));
                    }
                }
            }
            if !(axes[k][k] > 0.0 && opposite[k][k] < 0.0) {
                return Err(Violation(format!(
                    "cross-polytope axis {k}: need a positive and a negative point"
                )));
            }
            points.push(axes[k]);
            points.push(opposite[k]);
        }
        let mut facets = Vec::with_capacity(64);
        for signs in 0u32..64 {
            let vertices: [u32; 6] = std::array::from_fn(|k| (2 * k as u32) + ((signs >> k) & 1));
            let neighbours: [FacetId; 6] = std::array::from_fn(|k| signs ^ (1 << k));
            let normal: [f64; 6] = std::array::from_fn(|k| 1.0 / points[vertices[k] as usize][k]);
            facets.push(Facet {
                vertices,
                neighbours,
                normal,
                deleted_by: NONE,
            });
        }
        Ok(Hull::from_parts(points, facets, tolerances))
    }

    /// The simplex of seven points whose interior holds the origin (barycentric weights of the
    /// origin all above `1e-9` relative), or a violation saying why not.
    pub fn simplex(points: [[f64; 6]; 7], tolerances: HullTolerances) -> Result<Hull, Violation> {
        // Barycentric weights of the origin: [V; 1ᵀ] w = [0; 1].
        let a =
            nalgebra::SMatrix::<f64, 7, 7>::from_fn(|r, c| if r < 6 { points[c][r] } else { 1.0 });
        let mut rhs = nalgebra::SVector::<f64, 7>::zeros();
        rhs[6] = 1.0;
        let w = a
            .lu()
            .solve(&rhs)
            .ok_or_else(|| Violation("the seven points span less than R⁶".into()))?;
        if !(w.min() > 1e-9) {
            return Err(Violation(format!(
                "the origin is not strictly inside the simplex (smallest barycentric weight {:e})",
                w.min()
            )));
        }
        let mut facets = Vec::with_capacity(7);
        for skip in 0..7u32 {
            let vertices: [u32; 6] = std::array::from_fn(|k| {
                if (k as u32) < skip {
                    k as u32
                } else {
                    k as u32 + 1
                }
            });
            // The neighbour across the ridge opposite vertex v skips v instead of `skip`.
            let neighbours: [FacetId; 6] = std::array::from_fn(|k| vertices[k]);
            let (normal, _) = plane(&points, &vertices)
                .ok_or_else(|| Violation("a simplex facet is singular".into()))?;
            facets.push(Facet {
                vertices,
                neighbours,
                normal,
                deleted_by: NONE,
            });
        }
        Ok(Hull::from_parts(points.to_vec(), facets, tolerances))
    }

    fn from_parts(points: Vec<[f64; 6]>, facets: Vec<Facet>, tolerances: HullTolerances) -> Hull {
        let scale = points.iter().map(norm).fold(0.0, f64::max);
        let live = facets.len();
        Hull {
            stamp: vec![0; facets.len()],
            beyond: vec![false; facets.len()],
            points,
            facets,
            insertions: Vec::new(),
            live,
            scale,
            tolerances,
            attempt: 0,
        }
    }

    /// Rebuilds a hull from stored parts (a saved hierarchy); [`Hull::check`] it before trusting it.
    pub fn from_stored(
        points: Vec<[f64; 6]>,
        facets: Vec<Facet>,
        insertions: Vec<Insertion>,
        tolerances: HullTolerances,
    ) -> Hull {
        let mut hull = Hull::from_parts(points, facets, tolerances);
        hull.live = hull.facets.iter().filter(|f| f.is_live()).count();
        hull.insertions = insertions;
        hull
    }

    /// Every point given (vertices, and points later left inside).
    pub fn points(&self) -> &[[f64; 6]] {
        &self.points
    }

    /// Every facet ever created; the live ones are the hull's.
    pub fn facets(&self) -> &[Facet] {
        &self.facets
    }

    /// The accepted insertions, in order.
    pub fn insertions(&self) -> &[Insertion] {
        &self.insertions
    }

    /// The number of live facets.
    pub fn live_count(&self) -> usize {
        self.live
    }

    /// The tolerances in use.
    pub fn tolerances(&self) -> &HullTolerances {
        &self.tolerances
    }

    /// The live facet with the largest `uᵀx` (a linear scan).
    pub fn farthest_facet(&self, x: &[f64; 6]) -> (FacetId, f64) {
        let mut best = (NONE, f64::NEG_INFINITY);
        for (id, f) in self.facets.iter().enumerate() {
            if f.is_live() {
                let g = f.gauge(x);
                if g > best.1 {
                    best = (id as FacetId, g);
                }
            }
        }
        best
    }

    /// Inserts `p`. With `beyond = Some(F)`, `F` must be a live facet `p` lies beyond (the build
    /// passes the facet whose support point `p` is); otherwise the facet with the largest `uᵀp`
    /// is found by a scan. A refused insertion is retried once with a coplanarity tolerance a
    /// thousand times coarser.
    pub fn insert(&mut self, p: [f64; 6], beyond: Option<FacetId>) -> Inserted {
        let start = match beyond {
            Some(f) => f,
            None => self.farthest_facet(&p).0,
        };
        let Some(facet) = self.facets.get(start as usize) else {
            return Inserted::Inside;
        };
        if !facet.is_live()
            || !(facet.gauge(&p) > 1.0 + self.tolerances.visible)
            || p.iter().any(|x| !x.is_finite())
        {
            return Inserted::Inside;
        }
        let mut refusal = Refusal::BadHorizon;
        for coplanar in [self.tolerances.visible, 1e3 * self.tolerances.visible] {
            match self.stage(&p, start, coplanar) {
                Ok((deleted, staged)) => return Inserted::Added(self.commit(p, &deleted, staged)),
                Err(r) => refusal = r,
            }
        }
        Inserted::Refused(refusal)
    }

    /// Finds the facets `p` deletes and stages the new ones, checking them; changes nothing.
    fn stage(
        &mut self,
        p: &[f64; 6],
        start: FacetId,
        coplanar: f64,
    ) -> Result<(Vec<FacetId>, Vec<Staged>), Refusal> {
        self.attempt = self.attempt.wrapping_add(1);
        if self.attempt == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.attempt = 1;
        }
        let attempt = self.attempt;
        let mut deleted = vec![start];
        self.stamp[start as usize] = attempt;
        self.beyond[start as usize] = true;
        let mut queue = VecDeque::from([start]);
        while let Some(f) = queue.pop_front() {
            for n in self.facets[f as usize].neighbours {
                let n_us = n as usize;
                if self.stamp[n_us] == attempt {
                    continue;
                }
                self.stamp[n_us] = attempt;
                let sees = self.facets[n_us].gauge(p) > 1.0 - coplanar;
                self.beyond[n_us] = sees;
                if sees {
                    deleted.push(n);
                    queue.push_back(n);
                }
            }
        }
        // Horizon ridges: (deleted facet, slot) whose neighbour is kept. The new facet replaces
        // the vertex in that slot by p (index u32::MAX until committed).
        let new_point = self.points.len() as u32;
        let mut staged = Vec::new();
        for &f in &deleted {
            let facet = self.facets[f as usize];
            for k in 0..6 {
                let n = facet.neighbours[k];
                if self.beyond[n as usize] {
                    continue;
                }
                let mut vertices = facet.vertices;
                vertices[k] = new_point;
                let mut neighbours = [NONE; 6];
                neighbours[k] = n;
                staged.push(Staged {
                    vertices,
                    neighbours,
                    normal: [0.0; 6],
                });
            }
        }
        if staged.is_empty() {
            return Err(Refusal::BadHorizon);
        }
        // New–new adjacency: the ridge opposite vertex j (≠ p) of a new facet is named by its
        // four horizon vertices; each must be shared by exactly two new facets.
        let mut ridges: HashMap<[u32; 4], (usize, usize), RidgeHash> =
            HashMap::with_capacity_and_hasher(staged.len() * 3, RidgeHash);
        for s in 0..staged.len() {
            // The five horizon vertices (all but p) with their slots, sorted once: the ridge
            // opposite each of them is the other four, already in order.
            let mut horizon = [(0u32, 0usize); 5];
            let mut q = 0;
            for (i, &v) in staged[s].vertices.iter().enumerate() {
                if v != new_point {
                    *horizon.get_mut(q).ok_or(Refusal::BadHorizon)? = (v, i);
                    q += 1;
                }
            }
            horizon.sort_unstable();
            for r in 0..5 {
                let j = horizon[r].1;
                let mut key = [0u32; 4];
                for (k, slot) in (0..5).filter(|&k| k != r).zip(key.iter_mut()) {
                    *slot = horizon[k].0;
                }
                match ridges.remove(&key) {
                    Some((t, i)) => {
                        if staged[t].neighbours[i] != NONE || staged[s].neighbours[j] != NONE {
                            return Err(Refusal::BadHorizon);
                        }
                        staged[t].neighbours[i] = s as FacetId;
                        staged[s].neighbours[j] = t as FacetId;
                    }
                    None => {
                        ridges.insert(key, (s, j));
                    }
                }
            }
        }
        if !ridges.is_empty() || staged.iter().any(|s| s.neighbours.contains(&NONE)) {
            return Err(Refusal::BadHorizon);
        }
        // One connected fan (a visible region with a hole would close a second sphere).
        let mut seen = vec![false; staged.len()];
        let mut stack = vec![0usize];
        seen[0] = true;
        let mut count = 1;
        while let Some(s) = stack.pop() {
            for (j, &t) in staged[s].neighbours.iter().enumerate() {
                if staged[s].vertices[j] == new_point {
                    continue;
                }
                if !seen[t as usize] {
                    seen[t as usize] = true;
                    count += 1;
                    stack.push(t as usize);
                }
            }
        }
        if count != staged.len() {
            return Err(Refusal::BadHorizon);
        }
        // Planes, conditioning and distance from the origin, then local convexity: each new
        // facet's checks read only the points, the kept facets and the staged vertices, so they
        // run in parallel (rayon, [`PARALLEL_STAGED`] facets a task at least); the first failure
        // in facet order — of the plane checks, then of the convexity checks — is the refusal,
        // as in one sequential pass, so the outcome does not depend on the thread count.
        let mut points_with_p = std::mem::take(&mut self.points);
        points_with_p.push(*p);
        let checked: Vec<Result<[f64; 6], (u8, Refusal)>> = {
            let max_norm = self.scale.max(norm(p));
            let (points, facets, staged_ref) = (&points_with_p, &self.facets, &staged);
            let tolerances = self.tolerances;
            let check = |s: &Staged| -> Result<[f64; 6], (u8, Refusal)> {
                let plane_error = |r| (0u8, r);
                let (u, condition) =
                    plane(points, &s.vertices).ok_or(plane_error(Refusal::IllConditioned))?;
                if condition > tolerances.max_condition {
                    return Err(plane_error(Refusal::IllConditioned));
                }
                // Distance of uᵀx = 1 from the origin is 1/‖u‖.
                if !(norm(&u) * max_norm * tolerances.min_plane_distance < 1.0) {
                    return Err(plane_error(Refusal::ThroughOrigin));
                }
                // Local convexity: the vertex opposite each ridge in the neighbour lies on the
                // inner side of the new facet.
                for j in 0..6 {
                    let n = s.neighbours[j];
                    let opposite = if s.vertices[j] == new_point {
                        let facet = &facets[n as usize];
                        let slot = facet
                            .vertices
                            .iter()
                            .position(|v| !s.vertices.contains(v))
                            .ok_or((1, Refusal::BadHorizon))?;
                        facet.vertices[slot]
                    } else {
                        let other = &staged_ref[n as usize];
                        *other
                            .vertices
                            .iter()
                            .find(|v| !s.vertices.contains(v))
                            .ok_or((1, Refusal::BadHorizon))?
                    };
                    let x = &points[opposite as usize];
                    if !(dot(&u, x) <= 1.0 + tolerances.convex) {
                        return Err((1, Refusal::NotConvex));
                    }
                }
                Ok(u)
            };
            // rayon hands work from outside its pool to a worker and waits (tens of µs under
            // load): only insertions large enough to split go there.
            if staged.len() >= 2 * PARALLEL_STAGED && rayon::current_num_threads() > 1 {
                staged
                    .par_iter()
                    .with_min_len(PARALLEL_STAGED)
                    .map(check)
                    .collect()
            } else {
                staged.iter().map(check).collect()
            }
        };
        points_with_p.pop();
        self.points = points_with_p;
        let first_error = checked
            .iter()
            .filter_map(|r| r.err())
            .min_by_key(|&(phase, _)| phase);
        if let Some((_, refusal)) = first_error {
            return Err(refusal);
        }
        for (s, u) in staged.iter_mut().zip(checked) {
            s.normal = u.expect("no check failed");
        }
        Ok((deleted, staged))
    }

    fn commit(&mut self, p: [f64; 6], deleted: &[FacetId], staged: Vec<Staged>) -> u32 {
        let insertion = self.insertions.len() as u32;
        let first = self.facets.len() as FacetId;
        let point = self.points.len() as u32;
        self.points.push(p);
        self.scale = self.scale.max(norm(&p));
        for &f in deleted {
            self.facets[f as usize].deleted_by = insertion;
        }
        let created = staged.len() as u32;
        for s in staged {
            let mut neighbours = s.neighbours;
            for (j, n) in neighbours.iter_mut().enumerate() {
                if s.vertices[j] == point {
                    // Across the horizon ridge: a kept facet, which now points here instead of at
                    // the deleted facet it shared the ridge with.
                    let id = self.facets.len() as FacetId;
                    let kept = &mut self.facets[*n as usize];
                    // The one vertex of the kept facet off the ridge names the slot.
                    let slot = (0..6)
                        .find(|&q| !s.vertices.contains(&kept.vertices[q]))
                        .expect("a horizon ridge is a ridge of its kept facet");
                    kept.neighbours[slot] = id;
                } else {
                    *n += first;
                }
            }
            self.facets.push(Facet {
                vertices: s.vertices,
                neighbours,
                normal: s.normal,
                deleted_by: NONE,
            });
        }
        self.live = self.live + created as usize - deleted.len();
        self.stamp.resize(self.facets.len(), 0);
        self.beyond.resize(self.facets.len(), false);
        self.insertions.push(Insertion {
            point,
            deleted: deleted.len() as u32,
            first,
            created,
        });
        insertion
    }

    /// Checks every invariant from scratch, with `tolerance` (gauge units) for "on the inner
    /// side" and "on the plane": each live facet's neighbours are live, mutual, and share exactly
    /// the ridge opposite the slot; every point is on the inner side of every live facet; each
    /// facet's vertices are on its plane; every plane keeps the origin strictly inside. O(points ×
    /// facets): for tests.
    pub fn check(&self, tolerance: f64) -> Result<(), Violation> {
        let bad = |m: String| Err(Violation(m));
        let mut live = 0;
        for (id, f) in self.facets.iter().enumerate() {
            if !f.is_live() {
                continue;
            }
            live += 1;
            if !f.normal.iter().all(|x| x.is_finite()) {
                return bad(format!("facet {id} has a non-finite normal"));
            }
            if !(norm(&f.normal) * self.scale * self.tolerances.min_plane_distance < 1.0) {
                return bad(format!("facet {id}'s plane passes through the origin"));
            }
            for (k, &v) in f.vertices.iter().enumerate() {
                let g = f.gauge(&self.points[v as usize]);
                if !((g - 1.0).abs() <= tolerance) {
                    return bad(format!(
                        "facet {id}: vertex {k} off its plane by {:e}",
                        g - 1.0
                    ));
                }
                let n = f.neighbours[k];
                let Some(other) = self.facets.get(n as usize) else {
                    return bad(format!("facet {id}: neighbour {k} missing"));
                };
                if !other.is_live() {
                    return bad(format!("facet {id}: neighbour {k} (facet {n}) is deleted"));
                }
                let shared = f
                    .vertices
                    .iter()
                    .enumerate()
                    .filter(|&(q, w)| q != k && other.vertices.contains(w))
                    .count();
                if shared != 5 || other.vertices.contains(&v) {
                    return bad(format!(
                        "facet {id}: neighbour {n} does not share exactly the ridge opposite slot {k}"
                    ));
                }
                if other
                    .neighbours
                    .iter()
                    .filter(|&&m| m == id as FacetId)
                    .count()
                    != 1
                {
                    return bad(format!(
                        "facet {id}: neighbour {n} does not point back once"
                    ));
                }
            }
            for (i, x) in self.points.iter().enumerate() {
                let g = f.gauge(x);
                if !(g <= 1.0 + tolerance) {
                    return bad(format!(
                        "point {i} is beyond live facet {id} by {:e}",
                        g - 1.0
                    ));
                }
            }
        }
        if live != self.live {
            return bad(format!(
                "{live} live facets counted, {} recorded",
                self.live
            ));
        }
        Ok(())
    }

    /// Bytes held by the hull's arrays.
    pub fn memory_bytes(&self) -> usize {
        self.points.capacity() * std::mem::size_of::<[f64; 6]>()
            + self.facets.capacity() * std::mem::size_of::<Facet>()
            + self.insertions.capacity() * std::mem::size_of::<Insertion>()
            + self.stamp.capacity() * 4
            + self.beyond.capacity()
    }

    /// The barycentric weights of `x` in the cone of facet `f`: `λ = V⁻¹x` (by LU; for tests and
    /// offline use — the query keeps its own factorizations).
    pub fn cone_weights(&self, f: FacetId, x: &[f64; 6]) -> Option<[f64; 6]> {
        let facet = &self.facets[f as usize];
        let v = Matrix6::from_fn(|r, c| self.points[facet.vertices[c] as usize][r]);
        let w = v.lu().solve(&Vector6::from(*x))?;
        Some(std::array::from_fn(|k| w[k]))
    }
}
