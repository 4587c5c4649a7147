//! A per-leaf model of the optimal dual (docs/method.md §7.6, "The dual model"): for every leaf
//! of a force-closure hierarchy, the optimum of the exact problem at the leaf's centre direction
//! and its first derivatives there, so that the refinement's Newton polish can start next to the
//! optimum of the query instead of at the facet's normal.
//!
//! For a leaf `F` with vertices `v_1..v_6` (scaled coordinates) the centre is their mean `d_c`
//! (on the facet: `u_Fᵀd_c = 1`). Its optimum is found by the Newton polish to rounding straight
//! from the facet (the roles its forces name), or when that fails by the engine from the facet at a
//! tight gap, then the polish; it is accepted only when σ of its forces meets its certified lower
//! bound. The model keeps
//!
//! * `u*`, the optimal dual point (`h_W(u*) = 1`), and the active structure: each contact's group
//!   (idle, or the multiplier it belongs to: its own for a sum magnitude; the shared σ or its own
//!   below the maximum for a max magnitude), and the multipliers `μ*`;
//! * their derivatives from the implicit function theorem on the KKT system at the optimum
//!   ([`newton::sensitivity`]): `J = ∂u*/∂d`, `M = ∂μ*/∂d`, stored along the vertices,
//!   `K_j = J v_j` and `M v_j`.
//!
//! A query `d` in the leaf's cone has weights `λ = V⁻¹d ≥ 0`; with `t = Σλ = u_Fᵀd` its ray meets
//! the facet at `d/t = d_c + Σ_j β_j v_j`, `β_j = λ_j/t − 1/6`. The optimal dual is homogeneous
//! of degree 0 in `d` and the multipliers of degree 1, so the start is
//!
//! ```text
//!     u₀ = u* + Σ_j β_j K_j,        μ₀ = t (μ* + Σ_j β_j M v_j)     (clipped at 0)
//! ```
//!
//! with the centre's roles. The model is only a start: everything is stored in `f32`, and the
//! polish's answer is certified as any other (its forces checked through the oracle, its lower
//! bound `uᵀd/h_W(u)` from the oracle). A wrong model — a leaf whose centre is at a kink or
//! changes structure inside the cone, a forged table — costs Newton steps, never a wrong answer.
//!
//! It is computed when the hierarchy is made (built or loaded), over the leaves in parallel
//! (rayon; each leaf's numbers depend on that leaf only, so the result does not depend on the
//! thread count), and not saved. Leaves whose centre optimum is degenerate (a kink, a singular
//! KKT system) or which bound the polytope's cone have no model; the refinement then starts
//! from the facet.

use std::time::Instant;

use nalgebra::Matrix6;

use crate::engine::newton::{self, ContactRole};
use crate::engine::{self, EngineSettings, Start, Termination, Workspace};
use crate::model::Wrench;
use crate::oracle::{SupportOracle, WrenchSet};
use crate::pages::PagedVec;

use super::{Hierarchy, Shape};

/// Group code of an idle contact.
const IDLE: u8 = u8::MAX;

/// Gap of the centre solves.
const CENTRE_GAP: f64 = 1e-7;

/// The per-leaf dual model of a hierarchy (see the module docs); empty when not computed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DualModel {
    /// Contacts.
    m: usize,
    /// Multiplier slots per leaf (`min(m, 6)`).
    slots: usize,
    /// `f32`s per leaf: `u*` (6), `K` (6 × 6, vertex-major), `μ*` (`slots`), `M v_j` (6 ×
    /// `slots`, vertex-major). On huge pages when large ([`crate::pages`]).
    stride: usize,
    data: PagedVec<f32>,
    /// Per leaf and contact, its group ([`IDLE`] when idle; every contact idle: no model).
    groups: PagedVec<u8>,
    /// Leaves with a model.
    modelled: usize,
    /// Time to compute it, ms.
    compute_ms: f64,
}

/// One leaf's model, before it is packed.
struct LeafModel {
    u: [f64; 6],
    k: [[f64; 6]; 6],
    mu: [f64; 6],
    mv: [[f64; 6]; 6],
    groups: [u8; 64],
}

impl DualModel {
    /// The model of every leaf of `h` (empty unless force closure), computed in parallel.
    pub(super) fn compute(h: &Hierarchy) -> DualModel {
        use rayon::prelude::*;
        let start = Instant::now();
        let set = &h.set;
        let m = set.contact_count();
        if h.report.shape != Shape::ForceClosure || m == 0 || m > 64 || h.leaf_normals.is_empty() {
            return DualModel::default();
        }
        let slots = m.min(6);
        let stride = 42 + 7 * slots;
        let leaves = h.leaf_normals.len();
        let models: Vec<Option<LeafModel>> = (0..leaves as u32)
            .into_par_iter()
            .map(|leaf| centre_model(h, leaf))
            .collect();
        let mut data = PagedVec::<f32>::zeroed(leaves * stride);
        let mut groups = PagedVec::from_fn(leaves * m, |_| IDLE);
        let mut modelled = 0;
        for (leaf, model) in models.iter().enumerate() {
            let Some(model) = model else { continue };
            modelled += 1;
            let row = &mut data[leaf * stride..(leaf + 1) * stride];
            for r in 0..6 {
                row[r] = model.u[r] as f32;
            }
            for j in 0..6 {
                for r in 0..6 {
                    row[6 + 6 * j + r] = model.k[j][r] as f32;
                }
            }
            for k in 0..slots {
                row[42 + k] = model.mu[k] as f32;
            }
            for j in 0..6 {
                for k in 0..slots {
                    row[42 + slots + slots * j + k] = model.mv[j][k] as f32;
                }
            }
            groups[leaf * m..(leaf + 1) * m].copy_from_slice(&model.groups[..m]);
        }
        DualModel {
            m,
            slots,
            stride,
            data,
            groups,
            modelled,
            compute_ms: start.elapsed().as_secs_f64() * 1e3,
        }
    }

    /// Leaves with a model.
    pub fn modelled(&self) -> usize {
        self.modelled
    }

    /// Time it took to compute, ms.
    pub fn compute_ms(&self) -> f64 {
        self.compute_ms
    }

    /// Bytes it retains.
    pub fn memory_bytes(&self) -> usize {
        self.data.memory_bytes() + self.groups.memory_bytes()
    }

    /// Whether `leaf` has a model.
    #[inline]
    pub fn has(&self, leaf: u32) -> bool {
        let m = self.m;
        let at = leaf as usize * m;
        self.groups
            .get(at..at + m)
            .is_some_and(|g| g.iter().any(|&g| g != IDLE))
    }

    /// The Newton start of the module docs for a query with the weights `weights` (`V⁻¹d` of the
    /// located leaf): the dual point into `u0`, the roles with their multipliers into `roles`;
    /// returns σ of the start (the shared multiplier of a max magnitude; the multipliers' sum of
    /// a sum magnitude), or `None` when the leaf has no model.
    #[inline]
    pub fn start(
        &self,
        sum: bool,
        leaf: u32,
        weights: &[f64; 6],
        u0: &mut Wrench,
        roles: &mut [ContactRole],
    ) -> Option<f64> {
        if !self.has(leaf) || roles.len() != self.m {
            return None;
        }
        let t: f64 = weights.iter().sum();
        if !(t > 0.0) {
            return None;
        }
        let beta: [f64; 6] = std::array::from_fn(|j| weights[j] / t - 1.0 / 6.0);
        let row = &self.data[leaf as usize * self.stride..(leaf as usize + 1) * self.stride];
        let mut u: [f64; 6] = std::array::from_fn(|r| row[r] as f64);
        for (j, b) in beta.iter().enumerate() {
            let k = &row[6 + 6 * j..12 + 6 * j];
            for r in 0..6 {
                u[r] += b * k[r] as f64;
            }
        }
        let slots = self.slots;
        let mut mu = [0.0; 6];
        for (k, x) in mu.iter_mut().enumerate().take(slots) {
            *x = row[42 + k] as f64;
        }
        for (j, b) in beta.iter().enumerate() {
            let mv = &row[42 + slots + slots * j..42 + 2 * slots + slots * j];
            for k in 0..slots {
                mu[k] += b * mv[k] as f64;
            }
        }
        for x in &mut mu {
            *x = (*x * t).max(0.0);
        }
        *u0 = Wrench::from(u);
        let groups = &self.groups[leaf as usize * self.m..(leaf as usize + 1) * self.m];
        let mut sigma = if sum { 0.0 } else { mu[0] };
        for (role, &g) in roles.iter_mut().zip(groups) {
            let g = g as usize;
            *role = if g == IDLE as usize || g >= slots {
                ContactRole::Idle
            } else if sum {
                sigma += mu[g];
                ContactRole::Active { multiplier: mu[g] }
            } else if g == 0 {
                ContactRole::AtMaximum
            } else {
                ContactRole::BelowMaximum {
                    multiplier: mu[g].min(mu[0]),
                }
            };
        }
        Some(sigma)
    }

    /// Overwrites every leaf's model with numbers derived from `seed` (wrong duals, derivatives,
    /// multipliers and roles), for the tests that a wrong model costs speed only.
    #[cfg(test)]
    pub(super) fn corrupt(&mut self, seed: u64) {
        let mut state = seed | 1;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for x in &mut self.data {
            *x = ((next() % 2001) as f32 - 1000.0) / 100.0;
        }
        for g in &mut self.groups {
            *g = match next() % 4 {
                0 => IDLE,
                k => (k as u8 - 1).min(self.slots as u8 - 1),
            };
        }
    }
}

/// The model of one leaf: the optimum at its centre ([`optimum`]) and its derivatives; `None`
/// when any step fails or the optimum is degenerate.
fn centre_model(h: &Hierarchy, leaf: u32) -> Option<LeafModel> {
    if h.is_cone_leaf(leaf) {
        return None;
    }
    let set: &WrenchSet = &h.set;
    let m = set.contact_count();
    let vertices = h.leaf_records[leaf as usize].vertices;
    let mut centre = [0.0; 6];
    for &v in &vertices {
        for (c, x) in centre.iter_mut().zip(&h.points[v as usize]) {
            *c += x / 6.0;
        }
    }
    let d = Wrench::from(centre);
    let (u, s, groups) = optimum(h, leaf, &d)?;
    if s.groups > m.min(6) {
        return None;
    }
    let mut k = [[0.0; 6]; 6];
    let mut mv = [[0.0; 6]; 6];
    for (j, &v) in vertices.iter().enumerate() {
        let p = &h.points[v as usize];
        for (r, pr) in p.iter().enumerate() {
            for q in 0..6 {
                k[j][q] += s.du[r][q] * pr;
                mv[j][q] += s.dmu[r][q] * pr;
            }
        }
    }
    let fine = |x: &f64| x.is_finite() && x.abs() < 1e30;
    if !(u.iter().all(fine)
        && k.iter().flatten().all(fine)
        && mv.iter().flatten().all(fine)
        && s.mu.iter().all(fine))
    {
        return None;
    }
    Some(LeafModel {
        u: u.into(),
        k,
        mu: s.mu,
        mv,
        groups,
    })
}

/// The optimum at `d` (in `leaf`'s cone), polished to rounding by Newton straight from the facet,
/// or when that fails from the engine's answer at [`CENTRE_GAP`] started from the facet: its dual
/// point, its [`newton::Sensitivity`] and each contact's group.
fn optimum(
    h: &Hierarchy,
    leaf: u32,
    d: &Wrench,
) -> Option<(Wrench, newton::Sensitivity, [u8; 64])> {
    let set: &WrenchSet = &h.set;
    let m = set.contact_count();
    let normal = set.magnitude().is_normal();
    let (mut cols, mut inverse) = (Matrix6::zeros(), Matrix6::zeros());
    let mut column_forces = vec![[0.0; 4]; 6 * m];
    h.leaf_factored(leaf, &mut cols, &mut column_forces, &mut inverse);
    let normal_u = Wrench::from(h.leaf_normals[leaf as usize]);
    let support = set.support_value(&normal_u);
    if !(support > 0.0) {
        return None;
    }
    let mut carried = vec![0.0; m];
    let mut roles = vec![ContactRole::Idle; m];
    let structure = |forces: &[[f64; 4]], carried: &mut [f64], roles: &mut [ContactRole]| {
        for (w, (c, f)) in carried.iter_mut().zip(set.contacts().iter().zip(forces)) {
            *w = c.magnitude(f, normal);
        }
        let sigma = set.sigma(forces);
        // A sum magnitude's contact carrying a rounding error of force is idle, not active.
        for w in carried.iter_mut() {
            if *w <= 1e-9 * sigma {
                *w = 0.0;
            }
        }
        ContactRole::guess(set.magnitude(), carried, sigma, 2.5e-7, roles);
        sigma
    };
    // To rounding; accepted only at the optimum (σ of the forces meets the certified bound).
    let mut nws = newton::Workspace::new(m);
    let stop = newton::Stop {
        gap: 0.0,
        residual: 0.0,
        lower: 0.0,
        axes: None,
        revisions: 0,
    };
    let optimal = |p: &newton::Polished| p.sigma.is_some_and(|s| s <= p.lower * (1.0 + 1e-9));
    // Newton straight from the facet first, with the roles its forces at `d` name (cheap when
    // they are right); the engine from the facet at a tight gap, then Newton, when not.
    let weights = inverse * d;
    let mut facet_forces = vec![[0.0; 4]; m];
    for (j, w) in weights.iter().enumerate() {
        for (f, c) in facet_forces
            .iter_mut()
            .zip(&column_forces[j * m..(j + 1) * m])
        {
            for q in 0..4 {
                f[q] += w * c[q];
            }
        }
    }
    let facet_sigma = set.sigma(&facet_forces);
    for (w, (c, f)) in carried
        .iter_mut()
        .zip(set.contacts().iter().zip(&facet_forces))
    {
        *w = c.magnitude(f, normal);
    }
    ContactRole::guess(
        set.magnitude(),
        &carried,
        facet_sigma,
        h.leaf_gap[leaf as usize],
        &mut roles,
    );
    let from_facet = newton::polish(
        set,
        d,
        &(normal_u / support),
        &roles,
        facet_sigma,
        20,
        &stop,
        &mut nws,
    )
    .filter(optimal);
    let polished = match from_facet {
        Some(p) => p,
        None => {
            let settings = EngineSettings {
                tolerance: CENTRE_GAP,
                newton_warm: true,
                ..EngineSettings::default()
            };
            let mut ws = Workspace::new(m);
            let report = engine::shoot(
                set,
                d,
                Start::Factored(engine::Factored {
                    points: &cols,
                    forces: &column_forces,
                    inverse: &inverse,
                    dual: normal_u / support,
                }),
                &settings,
                &mut ws,
                &mut (),
            )
            .ok()?;
            if !matches!(report.termination, Termination::GapReached) {
                return None;
            }
            let sigma = report.upper_bound?;
            structure(ws.forces(), &mut carried, &mut roles);
            newton::polish(set, d, ws.best_dual(), &roles, sigma, 20, &stop, &mut nws)
                .filter(optimal)?
        }
    };
    let forces = nws.forces().to_vec();
    let sigma = structure(&forces, &mut carried, &mut roles);
    let u = polished.dual;
    let s = newton::sensitivity(set, d, &u, &roles, sigma, &mut nws)?;
    let mut groups = [IDLE; 64];
    for (g, &k) in groups.iter_mut().zip(nws.groups()) {
        *g = if k == usize::MAX { IDLE } else { k as u8 };
    }
    Some((u, s, groups))
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::hierarchy::{HierarchyPrepared, HierarchySettings, Refine, build};
    use crate::model::Magnitude;
    use crate::random::{GraspSampler, wrench_directions};
    use crate::{ForceDistributor, PreparedGrasp, Socp, SocpSettings, verify};

    fn settings(refine: Refine) -> HierarchySettings {
        HierarchySettings {
            epsilon: Some(0.4),
            tolerance: 1e-6,
            refine,
            ..Default::default()
        }
    }

    /// At a leaf's centre the model's start is the optimum: its certificate `u₀ᵀd/h_W(u₀)` is
    /// σ* (the SOCP's, at 1e-10) up to the `f32` storage; and a small step off the centre, the
    /// first-order start `u* + J δ` is closer to the optimal dual there (solved afresh) than the
    /// centre's `u*` alone, by at least a factor of 5 (first order against second).
    #[test]
    fn the_model_is_the_optimum_at_the_centre_and_its_derivative_helps_nearby() {
        for magnitude in Magnitude::ALL {
            let grasp = GraspSampler::default()
                .sample_many(5, 1)
                .unwrap()
                .remove(0)
                .grasp;
            let h = build(&grasp, magnitude, &settings(Refine::NewtonModel)).unwrap();
            let model = h.dual_model();
            let leaves = h.leaf_count() as u32;
            assert!(model.modelled() * 2 >= leaves as usize, "{magnitude}");
            let mut reference = Socp::new(SocpSettings::reference())
                .prepare(&grasp, magnitude)
                .unwrap();
            let set = h.wrench_set();
            let sum = magnitude.is_sum();
            let m = grasp.len();
            let mut roles = vec![ContactRole::Idle; m];
            let (mut closer, mut off_centre) = (0, 0);
            // The step off the centre, in barycentric weight.
            const OFF: f64 = 0.003;
            for leaf in (0..leaves).step_by((leaves as usize / 25).max(1)) {
                if !model.has(leaf) {
                    continue;
                }
                let vertices = h.leaf_records[leaf as usize].vertices;
                let at = |weights: &[f64; 6]| {
                    let mut d = Wrench::zeros();
                    for (w, &v) in weights.iter().zip(&vertices) {
                        d += Wrench::from(h.points[v as usize]) * *w;
                    }
                    d
                };
                let phi = |u: &Wrench, d: &Wrench| u.dot(d) / set.support_value(u);
                // σ* of a scaled wrench is σ* of the same wrench in grasp units (the forces are
                // the same).
                let mut star = |d: &Wrench| {
                    let w = set.grasp().frame().to_grasp_units(d);
                    reference.solve(&w).unwrap().sigma.unwrap()
                };
                // The centre: weights 1/6 each (t = 1).
                let centre = [1.0 / 6.0; 6];
                let d = at(&centre);
                let mut u0 = Wrench::zeros();
                model
                    .start(sum, leaf, &centre, &mut u0, &mut roles)
                    .unwrap();
                let s = star(&d);
                assert!(
                    (phi(&u0, &d) / s - 1.0).abs() <= 1e-5,
                    "{magnitude} leaf {leaf}: centre certificate {} vs σ* {s}",
                    phi(&u0, &d)
                );
                // Off the centre, toward vertex 0 and away from vertex 5.
                let near = [
                    1.0 / 6.0 + OFF,
                    1.0 / 6.0,
                    1.0 / 6.0,
                    1.0 / 6.0,
                    1.0 / 6.0,
                    1.0 / 6.0 - OFF,
                ];
                let d = at(&near);
                let Some((u_true, _, _)) = optimum(&h, leaf, &d) else {
                    continue;
                };
                let mut u_model = Wrench::zeros();
                model
                    .start(sum, leaf, &near, &mut u_model, &mut roles)
                    .unwrap();
                let linear = (u_model - u_true).norm();
                let constant = (u0 - u_true).norm();
                off_centre += 1;
                if 5.0 * linear <= constant {
                    closer += 1;
                }
            }
            assert!(off_centre >= 5, "{magnitude}: {off_centre} leaves");
            assert!(
                closer * 4 >= off_centre * 3,
                "{magnitude}: the derivative helped at {closer} of {off_centre} leaves"
            );
        }
    }

    /// A model overwritten with garbage (wrong duals, derivatives, multipliers, roles) changes
    /// no answer's certificate: every answer is solved within the tolerance, passes `verify`, and
    /// its bounds contain the SOCP's σ*; the garbage reached the refinement (more failed Newton
    /// starts than with the true model).
    #[test]
    fn a_corrupted_model_costs_speed_only() {
        for magnitude in Magnitude::ALL {
            for (g, sampled) in GraspSampler::default()
                .sample_many(7, 2)
                .unwrap()
                .into_iter()
                .enumerate()
            {
                let grasp = sampled.grasp;
                let s = settings(Refine::NewtonModel);
                let h = build(&grasp, magnitude, &s).unwrap();
                let mut forged = h.clone();
                forged.dual_model.corrupt(11 + g as u64);
                let mut intact = HierarchyPrepared::new(Arc::new(h), s).unwrap();
                let mut corrupted = HierarchyPrepared::new(Arc::new(forged), s).unwrap();
                let mut reference = Socp::new(SocpSettings::reference())
                    .prepare(&grasp, magnitude)
                    .unwrap();
                let mut rng = ChaCha8Rng::seed_from_u64(3 + g as u64);
                for w in wrench_directions(&grasp, 40, &mut rng) {
                    let what = format!("{magnitude} grasp {g} {:?}", w.as_slice());
                    let star = reference.solve(&w).unwrap().sigma.unwrap();
                    for p in [&mut intact, &mut corrupted] {
                        let a = p.solve(&w).unwrap();
                        assert!(a.status.is_solved(), "{what}: {}", a.status);
                        let v = verify(p.wrench_set(), &w, &a.contacts);
                        assert!(v.passes(1e-9), "{what}: {v:?}");
                        let (lo, up) = (a.lower_bound.unwrap(), a.upper_bound.unwrap());
                        assert!(lo <= star * (1.0 + 1e-8), "{what}: lower {lo} > σ* {star}");
                        assert!(up >= star * (1.0 - 1e-8), "{what}: upper {up} < σ* {star}");
                        assert!(a.relative_gap().unwrap() <= 1e-6, "{what}");
                        assert!((v.sigma - a.sigma.unwrap()).abs() <= 1e-9 * up, "{what}");
                    }
                }
                let (i, c) = (intact.counters(), corrupted.counters());
                assert!(
                    c.newton_failed > i.newton_failed,
                    "{magnitude} grasp {g}: failed Newton starts {} (corrupted) vs {} (intact)",
                    c.newton_failed,
                    i.newton_failed
                );
            }
        }
    }
}
