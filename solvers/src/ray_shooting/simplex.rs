//! The revised-simplex engine of ray shooting: the basis, its inverse, weights and dual, pricing
//! by the oracle, primal pivots (Big-M for artificial columns), dual pivots for warm starts.
//!
//! See the parent module for the method; this file holds the state and the pivoting rules.

use std::time::Instant;

use nalgebra::{Matrix6, Vector6};

use super::newton::{Workspace, polish};
use super::{Basis, RayShootingSettings, TraceRow};
use crate::model::Wrench;
use crate::oracle::{SupportOracle, SupportPoint, WrenchSet};

/// How the engine ended.
pub(super) enum Outcome {
    Converged,
    IterationLimit,
    Stalled,
    Infeasible(Wrench),
    Numerical,
    /// The warm basis is of no use (singular, or too far from the new ray): start cold.
    ColdRestart,
}

/// The simplex state: basis columns, their forces, `B⁻¹`, weights and costs.
pub(super) struct Simplex {
    m: usize,
    pub(super) cols: Matrix6<f64>,
    pub(super) forces: Vec<[f64; 4]>,
    artificial: [bool; 6],
    cost: Vector6<f64>,
    binv: Matrix6<f64>,
    lambda: Vector6<f64>,
    /// The dual `u = B⁻ᵀc`: the basis facet's normal when every cost is 1.
    u: Vector6<f64>,
    updates: usize,
    support: SupportPoint,
    pub(super) iterations: usize,
    pub(super) oracle_calls: usize,
    pub(super) lower: f64,
    /// The dual point `u/h_W(u)` that certified `lower`.
    best_dual: Wrench,
    infeasible: Option<Wrench>,
    /// Newton polish: scratch space, attempts made this solve, and whether its forces are the
    /// answer.
    newton: Workspace,
    newton_attempts: usize,
    pub(super) polished: bool,
    /// This solve started from a given basis.
    warm: bool,
    weights: Vec<f64>,
}

/// Relative tolerances of the engine (scaled wrench coordinates, weights relative to Σ|λ|).
const FEASIBILITY: f64 = 1e-12;
const PIVOT: f64 = 1e-11;
/// Relative equilibrium residual of updated weights that triggers a refactorization.
const RESIDUAL_REFACTOR: f64 = 1e-12;
/// 1-norm condition number beyond which `B` counts as singular: three digits are left, enough for
/// the weights but not for a certificate. Converged bases at a 1e-9 gap sit near 1e6.
const SINGULAR_CONDITION: f64 = 1e13;
/// Relative equilibrium residual of a fresh factorization beyond which `B` counts as singular.
const SINGULAR_RESIDUAL: f64 = 1e-8;
/// Pivots without any change of either bound after which a solve is declared stalled.
const STALL_PIVOTS: usize = 40;
/// Dual simplex pivots a warm start may take before it falls back to a cold start: a basis far
/// from the new ray is left faster from the artificial basis than by walking the dual boundary.
const DUAL_PIVOTS: usize = 16;

impl Simplex {
    pub(super) fn new(m: usize) -> Simplex {
        Simplex {
            m,
            cols: Matrix6::zeros(),
            forces: vec![[0.0; 4]; 6 * m],
            artificial: [true; 6],
            cost: Vector6::zeros(),
            binv: Matrix6::identity(),
            lambda: Vector6::zeros(),
            u: Vector6::zeros(),
            updates: 0,
            support: SupportPoint::new(m),
            iterations: 0,
            oracle_calls: 0,
            lower: 0.0,
            best_dual: Wrench::zeros(),
            infeasible: None,
            newton: Workspace::new(m),
            newton_attempts: 0,
            polished: false,
            warm: false,
            weights: vec![0.0; m],
        }
    }

    /// The polished forces, valid when `polished`.
    pub(super) fn polished_forces(&self) -> &[[f64; 4]] {
        &self.newton.forces
    }

    /// Tries the Newton polish from the current basis; σ of its forces when they certify the gap.
    fn try_polish(
        &mut self,
        set: &WrenchSet,
        settings: &RayShootingSettings,
        d: &Wrench,
    ) -> Option<f64> {
        self.newton_attempts += 1;
        let m = self.m;
        self.weights.iter_mut().for_each(|w| *w = 0.0);
        let upper = self.real_weight();
        if set.magnitude().is_sum() {
            // Each column of a sum magnitude is one contact's point: pool the weights by contact.
            for j in 0..6 {
                if self.artificial[j] || self.lambda[j] <= 0.0 {
                    continue;
                }
                let column = &self.forces[j * m..(j + 1) * m];
                if let Some(i) = column.iter().position(|f| f.iter().any(|x| *x != 0.0)) {
                    self.weights[i] += self.lambda[j];
                }
            }
        } else {
            // The magnitude each contact carries in the basis' forces.
            let normal = set.magnitude().is_normal();
            for (i, c) in set.contacts().iter().enumerate() {
                let mut f = [0.0; 4];
                for j in 0..6 {
                    if self.artificial[j] || self.lambda[j] <= 0.0 {
                        continue;
                    }
                    let column = &self.forces[j * m + i];
                    for q in 0..4 {
                        f[q] += self.lambda[j] * column[q];
                    }
                }
                self.weights[i] = c.magnitude(&f, normal);
            }
        }
        let start = if self.lower > 0.0 {
            self.best_dual
        } else {
            self.u
        };
        let gap = upper / self.lower.max(f64::MIN_POSITIVE) - 1.0;
        let p = polish(
            set,
            d,
            &start,
            &self.weights,
            upper,
            gap,
            settings.newton_steps,
            &mut self.newton,
        )?;
        self.iterations += p.steps;
        self.oracle_calls += p.calls;
        if p.lower > self.lower {
            self.lower = p.lower;
            self.best_dual = p.dual;
        }
        let sigma = p
            .sigma
            .filter(|&s| s <= self.lower * (1.0 + settings.tolerance))?;
        self.polished = true;
        Some(sigma)
    }

    pub(super) fn basis(&self) -> Basis {
        Basis {
            wrenches: self.cols,
            forces: self.forces.clone(),
        }
    }

    fn has_artificial_weight(&self, scale: f64) -> bool {
        (0..6).any(|j| self.artificial[j] && self.lambda[j] > FEASIBILITY * scale)
    }

    pub(super) fn holds_real_solution(&self) -> bool {
        let scale = self.lambda.abs().sum();
        !self.has_artificial_weight(scale) && self.lambda.min() >= -1e-9 * scale
    }

    /// `Σ_j λ_j⁺ f^(j)` over the real columns.
    pub(super) fn assemble_forces(&self) -> Vec<[f64; 4]> {
        let m = self.m;
        let mut total = vec![[0.0; 4]; m];
        for j in 0..6 {
            let w = self.lambda[j];
            if self.artificial[j] || w <= 0.0 {
                continue;
            }
            for (t, f) in total.iter_mut().zip(&self.forces[j * m..(j + 1) * m]) {
                for k in 0..4 {
                    t[k] += w * f[k];
                }
            }
        }
        total
    }

    /// Calls the oracle at `u`, counts it, and keeps the lower bound it certifies. Returns `h`.
    fn price(&mut self, set: &WrenchSet, u: &Wrench, d: &Wrench) -> f64 {
        set.support(u, &mut self.support);
        self.oracle_calls += 1;
        let h = self.support.value;
        let ud = u.dot(d);
        if h > 0.0 {
            if ud > 0.0 && ud / h > self.lower {
                self.lower = ud / h;
                self.best_dual = u / h;
            }
        } else if ud > 0.0 {
            // h_W(u) = 0 < uᵀd: no point of W has uᵀw > 0, yet d does.
            self.infeasible = Some(*u);
        }
        h
    }

    fn load_artificial(&mut self, d: &Wrench, big_m: f64) {
        self.cols = Matrix6::zeros();
        for k in 0..6 {
            let sign = if d[k] < 0.0 { -1.0 } else { 1.0 };
            self.cols[(k, k)] = sign;
        }
        // diag(±1) is its own inverse: no factorization needed.
        self.binv = self.cols;
        self.artificial = [true; 6];
        self.cost = Vector6::repeat(big_m);
        self.updates = 0;
        self.lambda = self.binv * d;
        self.u = self.binv.tr_mul(&self.cost);
    }

    fn load_basis(&mut self, basis: &Basis, d: &Wrench) -> bool {
        self.cols = basis.wrenches;
        self.forces.copy_from_slice(&basis.forces);
        self.artificial = [false; 6];
        self.cost = Vector6::repeat(1.0);
        self.refresh(d)
    }

    /// `B⁻¹` from `B` by LU; false when `B` is numerically singular.
    fn refactor(&mut self) -> bool {
        self.updates = 0;
        match self.cols.lu().try_inverse() {
            Some(inv) if condition_1(&self.cols, &inv) < SINGULAR_CONDITION => {
                self.binv = inv;
                true
            }
            _ => false,
        }
    }

    /// Replaces column `r` by the current support point. `B⁻¹` gets an eta (rank-one) update and
    /// the dual `u = B⁻ᵀc` an O(6) one; the weights `λ = B⁻¹d` are recomputed and their residual
    /// checked; everything is refactorized every `refactor_every` pivots or when the residual
    /// grows. False when that factorization fails.
    fn pivot(&mut self, r: usize, alpha: &Vector6<f64>, d: &Wrench, refactor_every: usize) -> bool {
        let m = self.m;
        let s = self.support.wrench;
        self.cols.set_column(r, &s);
        self.forces[r * m..(r + 1) * m].copy_from_slice(&self.support.forces);
        self.artificial[r] = false;
        self.cost[r] = 1.0;
        // u' = u + ((1 − uᵀs)/α_r) ρ_r keeps u'ᵀb_j = c_j and makes u'ᵀs = 1 (ρ_r: row r of B⁻¹).
        let rho: Vector6<f64> = self.binv.row(r).transpose();
        self.u += rho * ((1.0 - self.u.dot(&s)) / alpha[r]);
        // Eta update as one branch-free rank-one update: B'⁻¹ = B⁻¹ − (α − e_r) ρ_rᵀ/α_r, which
        // divides row r by α_r and eliminates α from the others; likewise for λ.
        let mut shift = *alpha;
        shift[r] -= 1.0;
        self.binv.ger(-1.0 / alpha[r], &shift, &rho, 1.0);
        self.updates += 1;
        self.iterations += 1;
        if self.updates >= refactor_every {
            return self.refresh(d);
        }
        // Weights from the updated inverse, and the equilibrium residual they leave: updates in
        // an ill-conditioned basis drift, and a drifted basis is refactorized at once.
        self.lambda = self.binv * d;
        let residual = (self.cols * self.lambda - d).norm();
        if !(residual <= RESIDUAL_REFACTOR * d.norm()) {
            return self.refresh(d);
        }
        true
    }

    /// Refactorizes `B` and recomputes `λ = B⁻¹d` and `u = B⁻ᵀc` from it; false when `B` is
    /// numerically singular (the equilibrium residual `‖Bλ − d‖` is checked).
    fn refresh(&mut self, d: &Wrench) -> bool {
        if !self.refactor() {
            return false;
        }
        self.lambda = self.binv * d;
        self.u = self.binv.tr_mul(&self.cost);
        // A residual far above rounding means B is numerically singular.
        let residual = (self.cols * self.lambda - d).norm();
        residual <= SINGULAR_RESIDUAL * d.norm().max(self.cols.amax() * self.lambda.amax())
            && self.lambda.iter().all(|x| x.is_finite())
    }

    /// Harris' two-pass ratio test for entering column `alpha = B⁻¹s`: the leaving row.
    fn ratio_test(&self, alpha: &Vector6<f64>) -> Option<usize> {
        let scale = self.lambda.abs().sum();
        let alpha_min = PIVOT * alpha.amax();
        let slack = FEASIBILITY * scale;
        let mut theta_max = f64::INFINITY;
        for j in 0..6 {
            if alpha[j] > alpha_min {
                theta_max = theta_max.min((self.lambda[j].max(0.0) + slack) / alpha[j]);
            }
        }
        if !theta_max.is_finite() {
            return None;
        }
        let mut best: Option<usize> = None;
        for j in 0..6 {
            if alpha[j] > alpha_min
                && self.lambda[j].max(0.0) / alpha[j] <= theta_max
                && best.is_none_or(|b| alpha[j] > alpha[b])
            {
                best = Some(j);
            }
        }
        best
    }

    fn record(&self, trace: &mut Option<(&mut Vec<TraceRow>, Instant)>, upper: Option<f64>) {
        if let Some((rows, start)) = trace {
            rows.push(TraceRow {
                iteration: self.iterations,
                oracle_calls: self.oracle_calls,
                lower_bound: self.lower,
                upper_bound: upper,
                gap: upper
                    .filter(|_| self.lower > 0.0)
                    .map(|u| u / self.lower - 1.0),
                time_us: start.elapsed().as_secs_f64() * 1e6,
            });
        }
    }

    pub(super) fn solve(
        &mut self,
        set: &WrenchSet,
        settings: &RayShootingSettings,
        d: &Wrench,
        warm: Option<&Basis>,
        anchor: Option<Wrench>,
        mut trace: Option<(&mut Vec<TraceRow>, Instant)>,
    ) -> Outcome {
        self.iterations = 0;
        self.oracle_calls = 0;
        self.infeasible = None;
        self.newton_attempts = 0;
        self.polished = false;
        self.warm = warm.is_some();
        // A dual point π with h_W(π) = 1 certifies σ*(d) ≥ πᵀd for every d. Warm starts keep the
        // previous query's best one: for a nearby wrench it is nearly tight at no oracle cost.
        // Cold starts use nothing from earlier queries.
        self.lower = 0.0;
        if warm.is_some() {
            self.lower = self.best_dual.dot(d).max(0.0);
        } else {
            self.best_dual = Wrench::zeros();
        }
        let mut warm_ok = false;
        if let Some(basis) = warm {
            warm_ok = self.load_basis(basis, d);
        }
        if !warm_ok {
            self.load_artificial(d, settings.big_m);
        }
        if warm_ok && self.lambda.min() < -FEASIBILITY * self.lambda.abs().sum() {
            // The previous query's wrench is in the basis cone; without one, the cone's axis is.
            let anchor = anchor.unwrap_or_else(|| self.cols * Vector6::repeat(1.0));
            match self.dual_phase(set, settings, d, anchor, &mut trace) {
                Some(Outcome::Numerical | Outcome::ColdRestart) => {
                    // The warm basis was unusable: start again from the artificial basis.
                    self.load_artificial(d, settings.big_m);
                }
                Some(done) => return done,
                None => {}
            }
        }
        self.primal_phase(set, settings, d, &mut trace)
    }

    /// Dual simplex pivots until `d` is in the basis cone (`None`), or an early outcome.
    fn dual_phase(
        &mut self,
        set: &WrenchSet,
        settings: &RayShootingSettings,
        d: &Wrench,
        anchor: Wrench,
        trace: &mut Option<(&mut Vec<TraceRow>, Instant)>,
    ) -> Option<Outcome> {
        // Walk the segment from the anchor (a point the basis cone holds) to d: the row to leave
        // is the first weight to reach zero along the way, so each pivot crosses one facet of the
        // path — the parametric right-hand-side rule of the dual simplex.
        let mut anchor = anchor;
        let first = self.iterations;
        loop {
            let scale = self.lambda.abs().sum();
            if self.lambda.min() >= -FEASIBILITY * scale {
                return None;
            }
            if self.iterations - first >= DUAL_PIVOTS {
                return Some(Outcome::ColdRestart);
            }
            if self.iterations >= settings.max_iterations {
                return Some(Outcome::IterationLimit);
            }
            let at_anchor = self.binv * anchor;
            let mut r = 0;
            let mut step = f64::INFINITY;
            for j in 0..6 {
                if self.lambda[j] < -FEASIBILITY * scale {
                    let from = at_anchor[j].max(0.0);
                    let s = from / (from - self.lambda[j]);
                    if s < step {
                        step = s;
                        r = j;
                    }
                }
            }
            anchor += (d - anchor) * step;
            let u = self.u;
            let rho: Wrench = self.binv.row(r).transpose();
            let level = self.price(set, &u, d);
            if let Some(cert) = self.infeasible {
                return Some(Outcome::Infeasible(cert));
            }
            self.record(trace, None);
            // The best-priced point enters if it lies on d's side of the ridge (α_r < 0): it is
            // the point furthest beyond the facet, so it crosses with the most progress.
            // Otherwise rotate the facet about the ridge toward d until it touches W.
            let alpha = self.binv * self.support.wrench;
            if !(alpha[r] < -PIVOT * alpha.amax()) {
                if let Some(done) = self.rotate_about_ridge(set, settings, d, &u, &rho, level) {
                    return Some(done);
                }
            }
            let alpha = self.binv * self.support.wrench;
            if !(alpha[r] < -PIVOT * alpha.amax()) {
                return Some(Outcome::Numerical);
            }
            if !self.pivot(r, &alpha, d, settings.refactor_every) {
                return Some(Outcome::Numerical);
            }
        }
    }

    /// Leaves in `self.support` a point of W beyond the ridge opposite column r on d's side:
    /// the point where the facet, rotated about the ridge (`u(t) = u − tρ`, t > 0), first touches W
    /// again at the current level `h_W(u)`. φ(t) = h_W(u(t)) − level is convex with φ(0) = 0, so
    /// past its root the slope `−ρᵀs(t)` is positive: the point has a negative pivot element.
    fn rotate_about_ridge(
        &mut self,
        set: &WrenchSet,
        settings: &RayShootingSettings,
        d: &Wrench,
        u: &Wrench,
        rho: &Wrench,
        level: f64,
    ) -> Option<Outcome> {
        let (u, rho) = (*u, *rho);
        // φ(t) = h_W(u − tρ) − level is convex with φ(0) = 0; find its root t* > 0.
        let phi = |this: &mut Simplex, t: f64| this.price(set, &(u - rho * t), d) - level;
        let mut lo = 0.0;
        let mut t = 1.0;
        let mut value = phi(self, t);
        let mut doublings = 0;
        while value <= 0.0 {
            if let Some(cert) = self.infeasible {
                return Some(Outcome::Infeasible(cert));
            }
            lo = t;
            t *= 4.0;
            doublings += 1;
            if doublings > 30 {
                // h_W(u − tρ) stays bounded while dᵀ(u − tρ) grows without bound.
                return Some(Outcome::Infeasible(u - rho * t));
            }
            value = phi(self, t);
        }
        // Newton from the right (monotone for convex φ), bisection as the safeguard. The
        // entering column is the support point at the right end, where φ > 0: beyond the
        // level set, with a negative pivot element.
        let mut support_at_t = true;
        // The root is needed only well inside the requested gap: a support point slightly
        // beyond the level set enters just as well.
        let accuracy = (1e-3 * settings.tolerance).max(1e-13) * level;
        for _ in 0..40 {
            if value <= accuracy || t - lo <= 1e-14 * t {
                break;
            }
            let slope = -rho.dot(&self.support.wrench);
            let newton = t - value / slope;
            let next = if support_at_t && slope > 0.0 && newton > lo && newton < t {
                newton
            } else {
                0.5 * (lo + t)
            };
            let v = phi(self, next);
            if v > 0.0 {
                t = next;
                value = v;
                support_at_t = true;
            } else {
                lo = next;
                support_at_t = false;
            }
        }
        if !support_at_t {
            phi(self, t);
        }
        None
    }

    /// Primal simplex with Big-M costs for any artificial columns.
    fn primal_phase(
        &mut self,
        set: &WrenchSet,
        settings: &RayShootingSettings,
        d: &Wrench,
        trace: &mut Option<(&mut Vec<TraceRow>, Instant)>,
    ) -> Outcome {
        // Stall detection: degenerate pivots (θ = 0) at the limit of rounding can revisit bases
        // without changing either bound.
        let mut best = (f64::INFINITY, 0.0);
        let mut since_progress = 0;
        // A stalled or numerically broken basis is abandoned once: the solve restarts from the
        // artificial basis, keeping its certified lower bound, with plain pricing.
        let mut restarted = false;
        let mut smooth = settings.dual_smoothing;
        macro_rules! restart_or {
            ($outcome:expr) => {{
                if restarted {
                    return $outcome;
                }
                restarted = true;
                smooth = 0.0;
                best = (f64::INFINITY, 0.0);
                since_progress = 0;
                self.polished = false;
                self.load_artificial(d, settings.big_m);
                continue;
            }};
        }
        loop {
            let scale = self.lambda.abs().sum();
            let artificial = self.has_artificial_weight(scale);
            let u = self.u;
            // Price at the smoothed dual point (Wentges) first: its support point is taken if it
            // improves on the current basis; otherwise ("mis-pricing") price at u itself.
            let mut h = f64::NAN;
            if smooth > 0.0 && self.lower > 0.0 && !artificial {
                let smoothed = self.best_dual * smooth + u * (1.0 - smooth);
                self.price(set, &smoothed, d);
                h = u.dot(&self.support.wrench);
            }
            if !(h > 1.0 + settings.tolerance * 1e-3) {
                h = self.price(set, &u, d);
            }
            if let Some(cert) = self.infeasible {
                return Outcome::Infeasible(cert);
            }
            let upper = (!artificial).then(|| self.real_weight());
            if let Some(up) = upper
                && up <= self.lower * (1.0 + settings.tolerance)
            {
                // The weights are recomputed from B⁻¹ at every pivot with their residual
                // checked, so the certificate holds for the forces they assemble — provided
                // they are non-negative to rounding.
                if self.holds_real_solution() {
                    self.record(trace, upper);
                    return Outcome::Converged;
                }
            }
            // Close enough for Newton: polish the dual (and with it the forces); twice at most,
            // the second time from a basis ten times closer.
            // (Only for tolerances well below the trigger: a loose one is a few pivots away.)
            if let Some(up) = upper
                && settings.tolerance < 0.01 * settings.newton_gap
                && (!self.warm || settings.newton_warm)
                && self.newton_attempts < 2
                && up
                    <= self.lower
                        * (1.0 + settings.newton_gap * 0.1f64.powi(self.newton_attempts as i32))
                && let Some(sigma) = self.try_polish(set, settings, d)
            {
                self.record(trace, Some(sigma));
                return Outcome::Converged;
            }
            self.record(trace, upper);
            if self.iterations >= settings.max_iterations {
                return Outcome::IterationLimit;
            }
            if let Some(up) = upper {
                let progress = up < best.0 * (1.0 - 1e-15) || self.lower > best.1 * (1.0 + 1e-15);
                best = (best.0.min(up), best.1.max(self.lower));
                since_progress = if progress { 0 } else { since_progress + 1 };
                if since_progress >= STALL_PIVOTS {
                    restart_or!(Outcome::Stalled);
                }
            }
            // Reduced cost of the support point: 1 − h (its cost is 1, its price uᵀs = h).
            if h <= 1.0 + settings.tolerance * 1e-3 {
                if !artificial {
                    // Nothing improves yet the gap is open: rounding has the last word.
                    return Outcome::Stalled;
                }
                // Artificial weight left at a Big-M optimum: infeasible, or M too small.
                let phase_one: Vector6<f64> =
                    Vector6::from_fn(|j, _| if self.artificial[j] { 1.0 } else { 0.0 });
                let ui = self.binv.tr_mul(&phase_one);
                let hi = self.price(set, &ui, d);
                let uid = ui.dot(d);
                if self.infeasible.is_some() || (uid > 0.0 && hi <= 1e-12 * uid) {
                    return Outcome::Infeasible(ui);
                }
                if self.cost.max() > 1e15 {
                    return Outcome::Numerical;
                }
                for j in 0..6 {
                    if self.artificial[j] {
                        self.cost[j] *= 100.0;
                    }
                }
                self.u = self.binv.tr_mul(&self.cost);
                continue;
            }
            let alpha = self.binv * self.support.wrench;
            let Some(r) = self.ratio_test(&alpha) else {
                restart_or!(Outcome::Numerical);
            };
            if !self.pivot(r, &alpha, d, settings.refactor_every) {
                restart_or!(Outcome::Numerical);
            }
        }
    }

    fn real_weight(&self) -> f64 {
        (0..6)
            .filter(|&j| !self.artificial[j])
            .map(|j| self.lambda[j].max(0.0))
            .sum()
    }
}

/// `‖B‖₁ ‖B⁻¹‖₁` (NaN-safe: non-finite entries give infinity).
fn condition_1(b: &Matrix6<f64>, inv: &Matrix6<f64>) -> f64 {
    let norm_1 = |m: &Matrix6<f64>| {
        (0..6)
            .map(|k| m.column(k).iter().map(|x| x.abs()).sum::<f64>())
            .fold(
                0.0,
                |a: f64, c| if c.is_nan() { f64::INFINITY } else { a.max(c) },
            )
    };
    norm_1(b) * norm_1(inv)
}
