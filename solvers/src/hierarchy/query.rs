//! The online query (the seed paper's Algorithm 2 and beyond): locate the facet the ray along `d`
//! crosses, then certify the answer it gives without trusting the precomputed structure.
//!
//! The crossed facet maximizes `u_Fᵀd` over the leaves (the gauge of the polytope at `d` is
//! `max_F u_Fᵀd`), so locating it is a maximum-inner-product search:
//!
//! * **descent** — from the roots, the facet with the largest `uᵀd` among the children at each
//!   level (the facets an insertion created cover the cones of those it deleted);
//! * **walk** — from the best of the seed facets, move to the neighbour with a larger `uᵀd` until
//!   none is larger. On a convex polytope a local maximum over facet adjacency is global (it is the
//!   simplex method on the polar polytope, whose vertices are the `u_F`), except on plateaus of
//!   co-planar facets, where the values tie;
//! * **scan** — every leaf.
//!
//! Each ends plateau-aware: the weights `λ = V_F⁻¹d` of a facet whose cone holds `d` are
//! non-negative; while one is negative, the query moves across the ridge opposite that vertex
//! (a visibility walk, which on a plateau of equal `uᵀd` goes straight toward `d`), for at most
//! [`PLATEAU_STEPS`] steps, then scans. Certification (see [`Hierarchy::certify`]) has the last word.
//!
//! The walk's data are laid out for cold caches (docs/method.md §7.6), since a climb step is a
//! dependent round of memory latency: the seeds' `f32` normals in component-major blocks of eight,
//! scanned eight at a time; one 64-byte walk node per leaf; one six-line record per leaf (inverse,
//! exact normal, vertices) for the finish and the certificate, loaded while the climb is still
//! under way, and the vertex forces loaded as soon as the record is there.

use crate::model::{ScaledWrench, Wrench};

use super::{Hierarchy, Locator};
use crate::hull::{NONE, dot};
use crate::oracle::SupportOracle;
use crate::verify::verify_scaled;

/// Weights down to `−WEIGHT · Σ|λ|` count as zero (they are clipped; the equilibrium check
/// bounds what the clipping costs).
const WEIGHT: f64 = 1e-12;

/// `aᵀb` in `f32`, for the walk's comparisons: the same operations in the same order as one lane
/// of [`lanes`], so that a leaf's value is the same bits wherever it is computed.
#[inline]
fn dot32(a: &[f32; 6], b: &[f32; 6]) -> f32 {
    let mut g = 0.0;
    for c in 0..6 {
        g += a[c] * b[c];
    }
    g
}

/// `uᵀd` of the `L` normals of a component-major block (`u[c][l]` is component `c` of normal
/// `l`): one vectorized product, each lane computed as [`dot32`] computes it.
#[inline]
fn lanes<const L: usize>(u: &[[f32; L]; 6], d: &[f32; 6]) -> [f32; L] {
    let mut g = [0.0; L];
    for c in 0..6 {
        for l in 0..L {
            g[l] += u[c][l] * d[c];
        }
    }
    g
}

/// Wrenches per block of [`Hierarchy::scan_leaves_batch`].
pub const SCAN_BLOCK: usize = 8;

/// Plateau steps before the query falls back to a scan.
pub const PLATEAU_STEPS: u32 = 64;

/// Relative equilibrium residual `‖Σ G_i f_i − d‖/‖d‖` an answer must pass.
pub(super) const RESIDUAL: f64 = 1e-10;

/// Cone violation (relative to σ) an answer must pass; vertex forces are maximizers on the cones'
/// boundaries, inside them up to rounding.
const CONE: f64 = 1e-10;

/// Where a query landed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Location {
    /// The leaf whose cone holds `d`.
    pub leaf: u32,
    /// Its weights `λ = V⁻¹d` (non-negative up to `WEIGHT`).
    pub weights: [f64; 6],
    /// Facets whose `uᵀd` was evaluated (seeds, children, neighbours, or every leaf).
    pub visited: u32,
    /// Plateau steps taken.
    pub plateau_steps: u32,
    /// Whether the locator fell back to a scan.
    pub scanned: bool,
    /// The leaf is a facet through the origin with `a_Fᵀd > 0` (or the plateau walk reached one):
    /// `d` is outside the polytope's cone ([`Shape::Cone`](super::Shape::Cone)), `weights` are
    /// zero.
    pub outside: bool,
}

/// A certified answer, in scaled coordinates; the forces are in the [`QueryWorkspace`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certified {
    /// σ of the assembled forces: a certified upper bound on σ*.
    pub upper: f64,
    /// `u_Fᵀd / h_W(u_F)`: a certified lower bound.
    pub lower: f64,
    /// `upper/lower − 1`.
    pub gap: f64,
    /// `h_W(u_F)` (so `u_F / h_W(u_F)` is the certificate's dual point).
    pub support: f64,
}

/// Scratch of one query, sized for one grasp: reused across queries, so a query allocates nothing.
#[derive(Debug, Clone)]
pub struct QueryWorkspace {
    /// The assembled per-contact forces (scaled spin) of the last certified answer.
    pub forces: Vec<[f64; 4]>,
}

impl QueryWorkspace {
    /// A workspace for a grasp of `contacts` contacts.
    pub fn new(contacts: usize) -> QueryWorkspace {
        QueryWorkspace {
            forces: vec![[0.0; 4]; contacts],
        }
    }
}

impl Hierarchy {
    /// `V⁻¹d` for a leaf.
    #[inline]
    fn weights(&self, leaf: u32, d: &ScaledWrench) -> [f64; 6] {
        let inv = &self.leaf_records[leaf as usize].inverse;
        std::array::from_fn(|r| {
            let row: &[f64; 6] = inv[6 * r..6 * r + 6].try_into().expect("six entries");
            dot(row, d)
        })
    }

    /// Greedy ascent of `uᵀd` over leaf adjacency from `leaf`, whose value is `here`: each step
    /// reads the six neighbours' [`WalkNode`]s and moves to the best while it is strictly better.
    /// Values only increase, so no leaf is visited twice. Each leaf it reaches has its
    /// [`LeafRecord`](super::structure::LeafRecord) fetched while the climb goes on (see
    /// [`Hierarchy::fetch_record`]): the last one is what the finish reads next.
    #[inline]
    fn climb(&self, d32: &[f32; 6], mut leaf: u32, mut here: f32, visited: &mut u32) -> u32 {
        let walk = &self.leaf_walk;
        let mut touched = 0.0;
        for _ in 0..walk.len() {
            touched += self.fetch_record(leaf);
            let mut best = (leaf, here);
            for &n in &walk[leaf as usize].neighbours {
                let g = dot32(&walk[n as usize].normal, d32);
                if g > best.1 {
                    best = (n, g);
                }
            }
            *visited += 6;
            if best.0 == leaf {
                break;
            }
            (leaf, here) = best;
        }
        std::hint::black_box(touched);
        leaf
    }

    /// Reads one value from every cache line of a leaf's record and returns their sum, which
    /// means nothing: loads issued early and not waited for, so that the lines are on their way
    /// while the walk decides where to go (a prefetch without `unsafe`).
    #[inline]
    fn fetch_record(&self, leaf: u32) -> f64 {
        let record = &self.leaf_records[leaf as usize];
        (record.inverse[0] + record.inverse[8])
            + (record.inverse[16] + record.inverse[24])
            + (record.inverse[32] + record.normal[4])
    }

    /// The same for the first and last value of each vertex's forces (what the certificate
    /// assembles), issued by the finish as soon as the leaf's record has arrived.
    #[inline]
    fn fetch_forces(&self, vertices: &[u32; 6]) -> f64 {
        let m = self.set.contact_count();
        let mut sum = 0.0;
        if let Some(last) = m.checked_sub(1) {
            for &v in vertices {
                let base = v as usize * m;
                sum += self.forces[base][0] + self.forces[base + last][3];
            }
        }
        sum
    }

    /// Plateau-aware finish: steps across the ridge opposite the most negative weight until the
    /// leaf's cone holds `d`; `None` after [`PLATEAU_STEPS`].
    fn settle(&self, d: &ScaledWrench, mut leaf: u32, steps: &mut u32) -> Option<(u32, [f64; 6])> {
        loop {
            if self.is_cone_leaf(leaf) {
                // Outside the polytope's cone (or on its boundary): no weights.
                return Some((leaf, [0.0; 6]));
            }
            std::hint::black_box(self.fetch_forces(&self.leaf_records[leaf as usize].vertices));
            let w = self.weights(leaf, d);
            let scale: f64 = w.iter().map(|x| x.abs()).sum();
            let (j, min) = w
                .iter()
                .copied()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |a, (k, x)| if x < a.1 { (k, x) } else { a },
                );
            if min >= -WEIGHT * scale {
                return Some((leaf, w));
            }
            if *steps >= PLATEAU_STEPS {
                return None;
            }
            *steps += 1;
            leaf = self.leaf_walk[leaf as usize].neighbours[j];
        }
    }

    /// `argmax uᵀd` over every leaf.
    pub fn scan_leaves(&self, d: &ScaledWrench) -> u32 {
        super::structure::scan(&self.leaf_normals, d)
    }

    /// The scan for many wrenches at once, as one product of the leaf normals (`n × 6`) with the
    /// wrenches (`6 × k`), blocked so that each normal is loaded once per block of
    /// `SCAN_BLOCK` wrenches; `out[j] = argmax_F u_Fᵀd_j`.
    pub fn scan_leaves_batch(&self, ds: &[[f64; 6]], out: &mut [u32]) {
        for (block, leaves) in ds.chunks(SCAN_BLOCK).zip(out.chunks_mut(SCAN_BLOCK)) {
            let mut best = [(0u32, f64::NEG_INFINITY); SCAN_BLOCK];
            for (i, u) in self.leaf_normals.iter().enumerate() {
                for (b, d) in best.iter_mut().zip(block) {
                    let g = dot(u, d);
                    if g > b.1 {
                        *b = (i as u32, g);
                    }
                }
            }
            for (o, b) in leaves.iter_mut().zip(&best) {
                *o = b.0;
            }
        }
    }

    /// The paper's descent: from the roots, the best child at every level, to a leaf.
    pub fn descend(&self, d: &ScaledWrench, visited: &mut u32) -> u32 {
        // The DAG's normals are `f32` (the finish after the descent re-checks with exact data).
        let d = &d.map(|x| x as f32);
        let mut best = (0u32, f32::NEG_INFINITY);
        for id in 0..self.roots {
            let g = dot32(&self.facet_normals[id as usize], d);
            if g > best.1 {
                best = (id, g);
            }
        }
        *visited += self.roots;
        let mut facet = best.0;
        loop {
            let k = self.deleted_by[facet as usize];
            if k == NONE {
                return self.leaf_of[facet as usize];
            }
            let (first, count) = self.children[k as usize];
            let mut best = (first, f32::NEG_INFINITY);
            for id in first..first + count {
                let g = dot32(&self.facet_normals[id as usize], d);
                if g > best.1 {
                    best = (id, g);
                }
            }
            *visited += count;
            facet = best.0;
        }
    }

    /// The best seed leaf for `d` (in `f32`) and its value: the seed blocks scanned eight lanes
    /// at a time, each lane keeping its best block. (Always inlined: [`Hierarchy::locate`] keeps
    /// the code it had before [`Hierarchy::seed_scan`] called it too.)
    #[inline(always)]
    fn best_seed(&self, d32: &[f32; 6], visited: &mut u32) -> (u32, f32) {
        const L: usize = super::structure::SEED_LANES;
        let mut best = [f32::NEG_INFINITY; L];
        let mut at = [0u32; L];
        for (b, block) in self.seed_blocks.iter().enumerate() {
            let g = lanes(&block.0, d32);
            for l in 0..L {
                let better = g[l] > best[l];
                best[l] = if better { g[l] } else { best[l] };
                at[l] = if better { b as u32 } else { at[l] };
            }
        }
        let mut lane = 0;
        for l in 1..L {
            if best[l] > best[lane] {
                lane = l;
            }
        }
        *visited += self.seed_count;
        (self.seeds[at[lane] as usize * L + lane], best[lane])
    }

    /// Locates the leaf whose cone holds `d` (scaled coordinates) with `locator`; a walk starts
    /// from `start` when given (the previous answer's leaf along a trajectory). `None` only when
    /// even a scan followed by plateau steps finds no such leaf — a defect of the structure.
    pub fn locate(
        &self,
        d: &ScaledWrench,
        locator: Locator,
        start: Option<u32>,
    ) -> Option<Location> {
        if self.leaf_count() == 0 {
            // No polytope ([`Shape::Engine`](super::Shape::Engine)): nothing to locate.
            return None;
        }
        let (leaf, visited) = self.first_guess(d, locator, start);
        self.finish_location(d, leaf, visited, locator == Locator::Scan)
    }

    /// The seed scan alone (`Hierarchy::best_seed`): the best seed leaf for `d` (rounded to
    /// `f32`), its value `u·d`, and the seeds compared. An observation hook: public only so that
    /// `examples/stages.rs` can time a location's stages as prefixes of the real code.
    pub fn seed_scan(&self, d: &ScaledWrench) -> (u32, f32, u32) {
        let mut visited = 0;
        let (leaf, value) = self.best_seed(&d.map(|x| x as f32), &mut visited);
        (leaf, value, visited)
    }

    /// The locator's leaf before the plateau-aware finish (seed scan and climb for the walk), and
    /// the facets it visited: [`Hierarchy::locate`] without its finish. An observation hook, as
    /// [`Hierarchy::seed_scan`].
    pub fn locate_unfinished(
        &self,
        d: &ScaledWrench,
        locator: Locator,
        start: Option<u32>,
    ) -> (u32, u32) {
        self.first_guess(d, locator, start)
    }

    /// The locator's leaf before the plateau-aware finish, and the facets it visited. (Always
    /// inlined, as [`Hierarchy::best_seed`].)
    #[inline(always)]
    fn first_guess(&self, d: &ScaledWrench, locator: Locator, start: Option<u32>) -> (u32, u32) {
        let mut visited = 0;
        let leaf = match (locator, start) {
            (Locator::Scan, _) => {
                visited += self.leaf_count() as u32;
                self.scan_leaves(d)
            }
            (Locator::Descent, _) => {
                let leaf = self.descend(d, &mut visited);
                // Ties among co-planar children can end the descent one facet off.
                let d32 = d.map(|x| x as f32);
                let here = dot32(&self.leaf_walk[leaf as usize].normal, &d32);
                self.climb(&d32, leaf, here, &mut visited)
            }
            (Locator::Walk, Some(s)) if (s as usize) < self.leaf_count() => {
                let d32 = d.map(|x| x as f32);
                let here = dot32(&self.leaf_walk[s as usize].normal, &d32);
                self.climb(&d32, s, here, &mut visited)
            }
            (Locator::Walk, _) => {
                let d32 = d.map(|x| x as f32);
                let (seed, here) = self.best_seed(&d32, &mut visited);
                self.climb(&d32, seed, here, &mut visited)
            }
        };
        (leaf, visited)
    }

    /// The plateau-aware finish from a locator's leaf (see the module docs); a scan of every
    /// leaf when the plateau steps run out.
    pub(super) fn finish_location(
        &self,
        d: &ScaledWrench,
        leaf: u32,
        mut visited: u32,
        scanned: bool,
    ) -> Option<Location> {
        if leaf as usize >= self.leaf_count() {
            return None;
        }
        let mut steps = 0;
        if let Some((leaf, weights)) = self.settle(d, leaf, &mut steps) {
            return Some(Location {
                leaf,
                weights,
                visited: visited + steps,
                plateau_steps: steps,
                scanned,
                outside: self.is_cone_leaf(leaf),
            });
        }
        let leaf = self.scan_leaves(d);
        visited += self.leaf_count() as u32;
        let mut more = 0;
        let (leaf, weights) = self.settle(d, leaf, &mut more)?;
        Some(Location {
            leaf,
            weights,
            visited: visited + steps + more,
            plateau_steps: steps + more,
            scanned: true,
            outside: self.is_cone_leaf(leaf),
        })
    }

    /// σ of `forces` when they balance `d` to [`RESIDUAL`] inside every cone (to [`CONE`]).
    pub(super) fn checked_sigma(&self, d: &ScaledWrench, forces: &[[f64; 4]]) -> Option<f64> {
        let check = verify_scaled(&self.set, &Wrench::from(*d), forces);
        (check.residual <= RESIDUAL && check.cone_violation <= CONE && check.sigma > 0.0)
            .then_some(check.sigma)
    }

    /// Certifies the answer of a located leaf for `d` (scaled): forces `Σ λ_j f^(j)` from the
    /// stored vertex forces (into `ws.forces`), checked for equilibrium and cone feasibility, σ of
    /// them as the upper bound, and `u_Fᵀd / h_W(u_F)` from one oracle call as the lower bound.
    /// `None` when a check fails.
    pub fn certify(
        &self,
        d: &ScaledWrench,
        location: &Location,
        ws: &mut QueryWorkspace,
    ) -> Option<Certified> {
        if location.outside {
            return None;
        }
        let set = &self.set;
        let m = set.contact_count();
        let record = &self.leaf_records[location.leaf as usize];
        let vertices = &record.vertices;
        let weights = location.weights.map(|x| x.max(0.0));
        for f in ws.forces.iter_mut() {
            *f = [0.0; 4];
        }
        for (j, &v) in vertices.iter().enumerate() {
            let w = weights[j];
            if w == 0.0 {
                continue;
            }
            let base = v as usize * m;
            for (f, g) in ws.forces.iter_mut().zip(&self.forces[base..base + m]) {
                for q in 0..4 {
                    f[q] += w * g[q];
                }
            }
        }
        let upper = self.checked_sigma(d, &ws.forces)?;
        let u = &record.normal;
        let h = set.support_value(&nalgebra::Vector6::from(*u));
        let ud = dot(u, d);
        if !(h > 0.0 && ud > 0.0) {
            return None;
        }
        let lower = ud / h;
        Some(Certified {
            upper,
            lower,
            gap: upper / lower - 1.0,
            support: h,
        })
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Matrix6;
    use rand::SeedableRng;

    use super::*;
    use crate::Magnitude;
    use crate::hierarchy::structure::SEED_LANES;
    use crate::hierarchy::{HierarchySettings, build};
    use crate::random::GraspSampler;
    use crate::sampling::unit_wrench;

    /// The derived leaf layout against the tables it comes from (records whose inverse inverts
    /// the vertex matrix, walk nodes with the rounded normals), and the seed scan and the climb
    /// against brute force over the same `f32` values: the blocked scan finds the best seed, and
    /// the climb stops only where no neighbour is better.
    #[test]
    fn walk_layout_seed_scan_and_climb_match_brute_force() {
        let grasps = GraspSampler::default().sample_many(7, 2).expect("grasps");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for s in &grasps {
            for magnitude in [Magnitude::NormalSum, Magnitude::NormalMax] {
                let settings = HierarchySettings {
                    epsilon: Some(0.3),
                    ..Default::default()
                };
                let h = build(&s.grasp, magnitude, &settings).expect("build");
                for (i, node) in h.leaf_walk.iter().enumerate() {
                    assert_eq!(h.leaf_records[i].normal, h.leaf_normals[i]);
                    assert_eq!(node.normal, h.normal32(i as u32));
                    let inverse = Matrix6::from_row_slice(&h.leaf_records[i].inverse);
                    let v = Matrix6::from_fn(|r, c| {
                        h.points[h.leaf_records[i].vertices[c] as usize][r]
                    });
                    assert!(
                        h.is_cone_leaf(i as u32)
                            || (inverse * v - Matrix6::identity()).amax() < 1e-3
                    );
                }
                let n_seeds = h.seed_count as usize;
                assert!(n_seeds > 0 && h.seeds.len() == h.seed_blocks.len() * SEED_LANES);
                for _ in 0..200 {
                    let d: [f64; 6] = unit_wrench(&mut rng).into();
                    let d32 = d.map(|x| x as f32);
                    let mut visited = 0;
                    let (seed, value) = h.best_seed(&d32, &mut visited);
                    let best = h.seeds[..n_seeds]
                        .iter()
                        .map(|&s| dot32(&h.normal32(s), &d32))
                        .fold(f32::NEG_INFINITY, f32::max);
                    assert_eq!(value, best);
                    assert_eq!(dot32(&h.normal32(seed), &d32), best);
                    assert_eq!(visited, n_seeds as u32);
                    // The observation hooks are the same computations: the seed scan, and the
                    // location before its finish (which `locate` then finishes).
                    assert_eq!(h.seed_scan(&d), (seed, value, n_seeds as u32));
                    let (guess, guessed) = h.locate_unfinished(&d, Locator::Walk, None);
                    assert_eq!(
                        h.locate(&d, Locator::Walk, None),
                        h.finish_location(&d, guess, guessed, false)
                    );
                    let leaf = h.climb(&d32, seed, value, &mut visited);
                    assert_eq!((leaf, visited), (guess, guessed));
                    let here = dot32(&h.normal32(leaf), &d32);
                    assert!(here >= value);
                    for &n in &h.leaf_walk[leaf as usize].neighbours {
                        assert!(dot32(&h.normal32(n), &d32) <= here);
                    }
                }
            }
        }
    }
}
