//! The ray-shooting engine: revised simplex with column generation over the points of any
//! [`SupportOracle`], as one free function, [`shoot`], over a borrowed [`Workspace`].
//!
//! This is the in-place tier under [`RayShootingPrepared`](crate::ray_shooting::RayShootingPrepared), the seam
//! the polytope hierarchy and any other caller reuse (parry's GJK and ray casts over any support
//! map are the pattern). The wrench comes in scaled coordinates; the caller says where to
//! [`Start`]; the engine reports how it ended as data ([`Termination`], argmin's style) with the
//! certified bounds in a [`Report`], and leaves the answer's forces in the workspace
//! ([`Workspace::forces`]). An [`Observer`] sees every iteration. Oracle calls are counted by a
//! wrapper around the oracle, not at the call sites. After the first call with a workspace, a
//! call allocates nothing (tested under a counting allocator), whatever the start.
//!
//! The method (docs/method.md §5): a basis holds six points `B = [b_1 … b_6]` of the set whose cone
//! contains `d`; its weights `λ = B⁻¹d ≥ 0` give feasible, balanced forces `Σ λ_j f^(j)`; its facet
//! normal `u = B⁻ᵀ1` goes to the oracle, whose support point enters if it lies beyond the facet
//! (`uᵀs > 1`), in place of the column the ratio test picks; every oracle call certifies the lower
//! bound `uᵀd / h(u)`. It stops when σ of the assembled forces — the upper bound it reports — is
//! within the tolerance of the best lower bound, and checks those forces' equilibrium residual
//! through the oracle before it says so.
//!
//! * **Cold start**: six artificial columns `sign(d_k) e_k` with a large cost `M` (Big-M). If
//!   pricing finds nothing while an artificial column still carries weight, either `M` was too
//!   small (it grows ×100) or `d` is infeasible: the phase-one direction `u_I = B⁻ᵀ c_I` then has
//!   `h(u_I) ≈ 0 < u_Iᵀd`, the certificate.
//! * **Warm start** from a [`Basis`] or six support points: checked first ([`Basis::check`]); if
//!   `d` is in their cone the primal loop starts at once, otherwise *dual simplex* pivots restore
//!   it, walking from a point the cone holds towards `d` and rotating the facet about the ridge
//!   opposite the leaving column until it touches the set (a safeguarded Newton iteration on the
//!   convex `t ↦ h(u − tρ_r)`). A warm start further than [`DUAL_PIVOTS`] dual pivots from `d`
//!   falls back to a cold start.
//! * **Numerics**: `B⁻¹` by rank-one (eta) updates, the weights recomputed from it at every pivot
//!   with their residual checked, refactorized every `refactor_every` pivots or when that residual
//!   grows; a basis with 1-norm condition number past 1e13 is singular. Harris' two-pass ratio
//!   test, free of data-dependent branches (docs/method.md §5.4 says what a pivot costs). A solve whose bounds stop moving for [`STALL_PIVOTS`] pivots, or whose basis turns
//!   singular (or has no ratio-test row), restarts once from the artificial basis with plain
//!   pricing, keeping its lower bound; the second time it ends `Stalled` or `NumericalFailure`.
//!   When no improving point exists while the gap is open, rounding has the last word: `Stalled`
//!   at once.
//! * **Pricing** is dual-smoothed (Wentges 1997): the oracle is first called between `u` and the
//!   dual point of the best lower bound, and that support point enters if it improves on the basis.
//! * **Newton polish** ([`newton`]): once the gap is below `newton_gap`, for oracles with a
//!   contact structure, the dual KKT system is solved from the best dual point and the roles the
//!   basis' forces name; its forces, when accepted, are the answer.
//! * **Infeasibility certificates.** With artificial weight left near a Big-M optimum, the
//!   phase-one direction `u_I` approaches a certificate, but only in the limit (as `M → ∞`) when
//!   the polar of the wrench cone is curved there — the hyperplane `u_Iᵀw = 0` passes through the
//!   basis' real points, which sit on the far boundary of the set — and that is what ran solves on
//!   grasps that are not force closure into the iteration limit. So the engine finishes the
//!   certificate by Newton instead ([`infeasible::certify_infeasible`]: the contacts near their polar
//!   boundary held on it, the remaining artificial columns as normalizations, or for a
//!   lower-dimensional set a projection onto the complement of its span), a few attempts as the
//!   Big-M gap closes. Every certificate is checked through the oracle before it is reported.

use nalgebra::{Matrix6, Vector6};

use crate::model::Wrench;
use crate::oracle::{DualBound, SupportOracle, SupportPoint, WrenchSet};
use crate::solution::{Solution, SolverError, Status};
use crate::verify::verify_scaled;
use basis::check_point;
use newton::ContactRole;

mod basis;
mod cholesky6;
pub mod infeasible;
pub mod newton;
mod observe;
mod settings;

pub use basis::{Basis, POINT_TOLERANCE};
pub use observe::{Counted, Observer, Progress, TraceRecorder};
pub use settings::EngineSettings;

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
pub const STALL_PIVOTS: usize = 40;
/// Dual simplex pivots a warm start may take before it falls back to a cold start: a basis far
/// from the new ray is left faster from the artificial basis than by walking the dual boundary.
pub const DUAL_PIVOTS: usize = 16;
/// Equilibrium residual, relative to `‖d‖`, that an answer's forces must meet (recomputed through
/// the oracle from the forces themselves) before the engine reports bounds for them.
pub const ANSWER_RESIDUAL: f64 = 1e-9;
/// Cone violation, relative to σ, that an answer's forces must meet (recomputed through the
/// oracle): combinations of support points' forces and multiples of maximizers lie in the cones
/// up to rounding, whatever start produced them.
pub const ANSWER_CONE: f64 = 1e-10;
/// Attempts per solve at finishing an infeasibility certificate by Newton, and the Big-M gap
/// `h − 1` below which the first is made (each further one waits for a gap ten times smaller).
const CERTIFICATE_ATTEMPTS: usize = 4;
const CERTIFICATE_GAP: f64 = 3e-2;

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum Start<'a> {
    /// From the artificial basis, using nothing from earlier solves.
    Cold,
    /// From a basis (checked against the oracle first; an invalid one is an error).
    Basis(&'a Basis),
    /// From six points of the set whose cone should hold the ray (checked like a basis).
    Points(&'a [SupportPoint]),
    /// From six points of the set with the inverse of their matrix, as a caller that keeps them
    /// factored has them (the polytope hierarchy's leaves): neither checked nor factorized on
    /// entry, which is what makes this start cheap. Nothing is trusted for it: the answer's forces
    /// are checked for equilibrium and the cones before they are reported, as for every start,
    /// and a basis whose weights do not reproduce `d` is refactorized, or abandoned for a cold
    /// start when singular.
    Factored(Factored<'a>),
    /// From the basis the workspace's last solve ended on, with that solve's best dual point as
    /// the first lower bound; cold when there is none.
    Previous,
}

/// Six points of the set with their forces and the inverse of their matrix ([`Start::Factored`]).
#[derive(Debug, Clone, Copy)]
pub struct Factored<'a> {
    /// The points, one per column (scaled coordinates).
    pub points: &'a Matrix6<f64>,
    /// Their forces, `m` per point in column order.
    pub forces: &'a [[f64; 4]],
    /// The inverse of `points`.
    pub inverse: &'a Matrix6<f64>,
    /// A dual point with `h(π) = 1` that the caller holds for this wrench (the points' facet
    /// normal scaled by its support value, say): the first lower bound `πᵀd` and the first centre
    /// of the dual smoothing, in place of the workspace's previous one.
    pub dual: Wrench,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Termination {
    /// The certified relative gap is within the tolerance.
    GapReached,
    /// The iteration limit was reached; the bounds so far are reported.
    IterationLimit,
    /// Neither bound moves any more (degenerate pivots at the limit of rounding), or no improving
    /// point exists while the gap is still open; the bounds so far are reported.
    Stalled,
    /// No forces balance the wrench: `direction` (scaled coordinates) has `h(u) ≈ 0 < uᵀd`, as
    /// [`DualBound::proves_infeasible`] states it, checked through the oracle before it is
    /// reported (the engine aims at [`INFEASIBLE`](infeasible::INFEASIBLE), far stricter:
    /// exact certificates have `h(u) = 0` to rounding).
    Infeasible {
        /// The certificate direction.
        direction: Wrench,
    },
    /// The basis broke down numerically twice (singular, or no ratio-test row).
    NumericalFailure,
}

/// What a solve certified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// How it ended.
    pub termination: Termination,
    /// Primal and dual pivots and Newton steps.
    pub iterations: usize,
    /// Oracle calls (support points and support values).
    pub oracle_calls: usize,
    /// The best certified lower bound `uᵀd / h(u)` (0 when none, and for `Infeasible`).
    pub lower_bound: f64,
    /// σ of [`Workspace::forces`] when the workspace holds forces that balance `d` to
    /// [`ANSWER_RESIDUAL`] inside every cone: a certified upper bound.
    pub upper_bound: Option<f64>,
    /// The answer's forces are the Newton polish's rather than the basis'.
    pub polished: bool,
}

impl Report {
    /// `upper/lower − 1` where both bounds exist.
    pub fn gap(&self) -> Option<f64> {
        match self.upper_bound {
            Some(up) if self.lower_bound > 0.0 => Some(up / self.lower_bound - 1.0),
            _ => None,
        }
    }

    /// Writes this report over what `out` already holds (the caller resets it, or keeps fields
    /// of its own such as a hierarchy's facets visited): the status its termination means, its
    /// iterations, its oracle calls added, the certified bounds, an infeasibility certificate,
    /// and `forces` (the workspace's answer, scaled) in grasp units when it has an upper bound.
    pub fn write_into(&self, set: &WrenchSet, forces: &[[f64; 4]], out: &mut Solution) {
        out.status = match self.termination {
            Termination::GapReached => Status::Solved,
            Termination::IterationLimit => Status::IterationLimit,
            Termination::Stalled => Status::Stalled,
            Termination::Infeasible { .. } => Status::Infeasible,
            Termination::NumericalFailure => Status::NumericalFailure,
        };
        out.iterations = self.iterations;
        out.oracle_calls += self.oracle_calls;
        if self.lower_bound > 0.0 || self.upper_bound == Some(0.0) {
            out.lower_bound = Some(self.lower_bound);
        }
        if let Termination::Infeasible { direction } = self.termination {
            out.set_certificate(&set.grasp().frame().direction_to_grasp_units(&direction));
        }
        if let Some(sigma) = self.upper_bound {
            out.sigma = Some(sigma);
            out.upper_bound = Some(sigma);
            set.write_contact_forces(forces, &mut out.contacts);
        }
    }
}

/// How the inner loops ended; `ColdRestart` never leaves this module.
enum LoopEnd {
    Converged,
    IterationLimit,
    Stalled,
    Infeasible(Wrench),
    Numerical,
    /// The warm basis is of no use (singular, or too far from the new ray): start cold.
    ColdRestart,
}

/// Everything a solve needs, sized for one contact count: the basis, its inverse, weights, dual,
/// the support-point scratch, the Newton polish's scratch, the answer's forces, and the basis the
/// last solve ended on (for [`Start::Previous`]).
pub struct Workspace {
    m: usize,
    cols: Matrix6<f64>,
    forces: Vec<[f64; 4]>,
    artificial: [bool; 6],
    cost: Vector6<f64>,
    binv: Matrix6<f64>,
    lambda: Vector6<f64>,
    /// The dual `u = B⁻ᵀc`: the basis facet's normal when every cost is 1.
    u: Vector6<f64>,
    updates: usize,
    support: SupportPoint,
    iterations: usize,
    lower: f64,
    /// The dual point `u/h(u)` that certified `lower`.
    best_dual: Wrench,
    infeasible: Option<Wrench>,
    newton: newton::Workspace,
    certificate: infeasible::Scratch,
    roles: Vec<ContactRole>,
    newton_attempts: usize,
    certificate_attempts: usize,
    polished: bool,
    /// This solve started from a given basis.
    warm: bool,
    carried: Vec<f64>,
    /// The answer's forces (when not polished).
    answer: Vec<[f64; 4]>,
    /// The basis the last solve ended on, its inverse, and the wrench it was computed for.
    previous_cols: Matrix6<f64>,
    previous_binv: Matrix6<f64>,
    previous_forces: Vec<[f64; 4]>,
    previous_wrench: Option<Wrench>,
    /// Set when the workspace was last used with this oracle fingerprint.
    fingerprint: Option<u64>,
    /// Answers for the twelve ±axis wrenches of one set ([`Workspace::set_axes`]).
    axes: Option<Axes>,
}

/// The twelve ±axis answers a workspace holds for the polish's stop, and the set they are for.
struct Axes {
    fingerprint: u64,
    sigma: [f64; 12],
    forces: Vec<[f64; 4]>,
}

impl Workspace {
    /// A workspace for sets of `contacts` contacts.
    pub fn new(contacts: usize) -> Workspace {
        let m = contacts;
        Workspace {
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
            lower: 0.0,
            best_dual: Wrench::zeros(),
            infeasible: None,
            newton: newton::Workspace::new(m),
            certificate: infeasible::Scratch::new(m),
            roles: vec![ContactRole::Idle; m],
            newton_attempts: 0,
            certificate_attempts: 0,
            polished: false,
            warm: false,
            carried: vec![0.0; m],
            answer: vec![[0.0; 4]; m],
            previous_cols: Matrix6::zeros(),
            previous_binv: Matrix6::identity(),
            previous_forces: vec![[0.0; 4]; 6 * m],
            previous_wrench: None,
            fingerprint: None,
            axes: None,
        }
    }

    /// Gives the Newton polish the answers for the twelve ±axis wrenches of the set with
    /// `fingerprint` ([`newton::AxisForces`]: `forces` holds `m` per wrench, scaled to σ = 1, and
    /// `sigma[j]` upper-bounds σ* of wrench j), so that it may stop as soon as its forces, their
    /// residual cancelled with these, certify the gap ([`newton::Stop::axes`]). Used only with
    /// that set; the forces are still checked with every answer.
    pub fn set_axes(&mut self, fingerprint: u64, sigma: [f64; 12], forces: &[[f64; 4]]) {
        assert_eq!(forces.len(), 12 * self.m, "12 × m axis forces");
        self.axes = Some(Axes {
            fingerprint,
            sigma,
            forces: forces.to_vec(),
        });
    }

    /// The contact count this workspace is sized for.
    pub fn contact_count(&self) -> usize {
        self.m
    }

    /// The forces of the last solve's answer (scaled spin), valid when its report has an upper
    /// bound.
    pub fn forces(&self) -> &[[f64; 4]] {
        if self.polished {
            self.newton.forces()
        } else {
            &self.answer
        }
    }

    /// The dual point `u/h(u)` of the best lower bound of the last solve (`h = 1` there): a
    /// certificate `σ*(d') ≥ uᵀd'` for every wrench `d'`.
    pub fn best_dual(&self) -> &Wrench {
        &self.best_dual
    }

    /// The basis the last solve that found forces ended on (a copy), for warm starts elsewhere or
    /// for storing.
    pub fn previous_basis(&self) -> Option<Basis> {
        let fingerprint = self.fingerprint?;
        self.previous_wrench?;
        Some(Basis::from_parts(
            self.previous_cols,
            self.previous_forces.clone(),
            fingerprint,
        ))
    }

    /// Forgets the previous basis: the next [`Start::Previous`] starts cold.
    pub fn forget(&mut self) {
        self.previous_wrench = None;
    }
}

/// Shoots the ray along `d` (scaled coordinates) at `oracle`'s set: minimum-σ forces with
/// certified bounds, left in `ws` (see the module docs). Errors only on bad input: a workspace of
/// another size, a non-finite `d`, a start that fails its check.
pub fn shoot<O: SupportOracle + ?Sized, V: Observer + ?Sized>(
    oracle: &O,
    d: &Wrench,
    start: Start<'_>,
    settings: &EngineSettings,
    ws: &mut Workspace,
    observer: &mut V,
) -> Result<Report, SolverError> {
    if ws.m != oracle.contact_count() {
        return Err(SolverError::InvalidSettings(format!(
            "the workspace is sized for {} contacts, the set has {}",
            ws.m,
            oracle.contact_count()
        )));
    }
    if d.iter().any(|x| !x.is_finite()) {
        return Err(SolverError::InvalidWrench((*d).into()));
    }
    if ws.fingerprint != Some(oracle.fingerprint()) {
        // A workspace moved to another set keeps nothing of the old one.
        ws.previous_wrench = None;
        ws.best_dual = Wrench::zeros();
        ws.fingerprint = Some(oracle.fingerprint());
    }
    match start {
        Start::Basis(b) => b.check(oracle)?,
        Start::Points(points) => {
            if points.len() != 6 {
                return Err(SolverError::InvalidWarmStart(format!(
                    "a basis needs 6 points, got {}",
                    points.len()
                )));
            }
            for (j, p) in points.iter().enumerate() {
                check_point(oracle, &p.wrench, &p.forces)
                    .map_err(|why| SolverError::InvalidWarmStart(format!("point {j}: {why}")))?;
            }
        }
        Start::Factored(f) => {
            if f.forces.len() != 6 * ws.m {
                return Err(SolverError::InvalidWarmStart(format!(
                    "a basis needs 6 × {} forces, got {}",
                    ws.m,
                    f.forces.len()
                )));
            }
        }
        Start::Cold | Start::Previous => {}
    }
    let counted = Counted::new(oracle);
    if d.iter().all(|x| *x == 0.0) {
        ws.iterations = 0;
        ws.polished = false;
        ws.answer.iter_mut().for_each(|f| *f = [0.0; 4]);
        return Ok(Report {
            termination: Termination::GapReached,
            iterations: 0,
            oracle_calls: 0,
            lower_bound: 0.0,
            upper_bound: Some(0.0),
            polished: false,
        });
    }
    let outcome = ws.solve(&counted, settings, d, start, observer);
    let termination = match outcome {
        LoopEnd::Converged => Termination::GapReached,
        LoopEnd::IterationLimit => Termination::IterationLimit,
        LoopEnd::Stalled => Termination::Stalled,
        // Every certificate is re-checked here, whichever path produced it, on the project's
        // one stated scale.
        LoopEnd::Infeasible(u) if DualBound::of(&counted, &u, d).proves_infeasible() => {
            Termination::Infeasible { direction: u }
        }
        LoopEnd::Infeasible(_) | LoopEnd::Numerical | LoopEnd::ColdRestart => {
            Termination::NumericalFailure
        }
    };
    let mut report = Report {
        termination,
        iterations: ws.iterations,
        oracle_calls: 0,
        lower_bound: ws.lower,
        upper_bound: None,
        polished: ws.polished,
    };
    match termination {
        Termination::Infeasible { .. } => report.lower_bound = 0.0,
        Termination::GapReached => {
            // Converged answers were confirmed on their assembled forces already.
            report.upper_bound = Some(oracle.sigma(ws.forces()));
        }
        _ => {
            if !ws.polished && ws.holds_real_solution() {
                ws.assemble_forces();
            }
            if (ws.polished || ws.holds_real_solution()) && ws.answer_is_balanced(oracle, d) {
                report.upper_bound = Some(oracle.sigma(ws.forces()));
            }
        }
    }
    if let Some(up) = report.upper_bound {
        // Two bounds tight to rounding can cross by an ulp; a lower bound may always be lowered.
        report.lower_bound = report.lower_bound.min(up);
        if !matches!(termination, Termination::NumericalFailure) {
            ws.previous_cols = ws.cols;
            ws.previous_binv = ws.binv;
            ws.previous_forces.copy_from_slice(&ws.forces);
            ws.previous_wrench = Some(*d);
        }
    }
    report.oracle_calls = counted.calls();
    Ok(report)
}

impl Workspace {
    fn progress<O: SupportOracle + ?Sized>(
        &self,
        oracle: &Counted<O>,
        upper: Option<f64>,
    ) -> Progress {
        Progress {
            iterations: self.iterations,
            oracle_calls: oracle.calls(),
            lower_bound: self.lower,
            upper_bound: upper,
        }
    }

    fn solve<O: SupportOracle + ?Sized, V: Observer + ?Sized>(
        &mut self,
        oracle: &Counted<O>,
        settings: &EngineSettings,
        d: &Wrench,
        start: Start<'_>,
        observer: &mut V,
    ) -> LoopEnd {
        self.iterations = 0;
        self.infeasible = None;
        self.newton_attempts = 0;
        self.certificate_attempts = 0;
        self.polished = false;
        let previous = matches!(start, Start::Previous) && self.previous_wrench.is_some();
        self.warm = previous
            || matches!(
                start,
                Start::Basis(_) | Start::Points(_) | Start::Factored(_)
            );
        // A dual point π with h(π) = 1 certifies σ*(d) ≥ πᵀd for every d. Warm starts keep the
        // previous query's best one: for a nearby wrench it is nearly tight at no oracle cost.
        // Cold starts use nothing from earlier queries.
        self.lower = 0.0;
        if let Start::Factored(f) = start {
            self.best_dual = f.dual;
        }
        if self.warm {
            self.lower = self.best_dual.dot(d).max(0.0);
        } else {
            self.best_dual = Wrench::zeros();
        }
        let mut anchor = None;
        let warm_ok = match start {
            Start::Cold => false,
            Start::Previous if previous => {
                anchor = self.previous_wrench;
                self.cols = self.previous_cols;
                self.forces.copy_from_slice(&self.previous_forces);
                // The inverse the last solve ended with: checked against d, refactorized if it
                // does not reproduce it, so a drifted one costs a factorization, not an error.
                let inverse = self.previous_binv;
                self.load_factored(&inverse, d)
            }
            Start::Previous => false,
            Start::Basis(b) => {
                self.cols = *b.wrenches();
                self.forces.copy_from_slice(b.all_forces());
                self.load_columns(d)
            }
            Start::Points(points) => {
                let m = self.m;
                for (j, p) in points.iter().enumerate() {
                    self.cols.set_column(j, &p.wrench);
                    self.forces[j * m..(j + 1) * m].copy_from_slice(&p.forces);
                }
                self.load_columns(d)
            }
            Start::Factored(f) => {
                self.cols = *f.points;
                self.forces.copy_from_slice(f.forces);
                self.load_factored(f.inverse, d)
            }
        };
        if !warm_ok {
            self.load_artificial(d, settings.big_m);
        }
        if warm_ok && self.lambda.min() < -FEASIBILITY * self.lambda.abs().sum() {
            // The previous query's wrench is in the basis cone; without one, the cone's axis is.
            let anchor = anchor.unwrap_or_else(|| self.cols * Vector6::repeat(1.0));
            match self.dual_phase(oracle, settings, d, anchor, observer) {
                Some(LoopEnd::Numerical | LoopEnd::ColdRestart) => {
                    // The warm basis was unusable: start again from the artificial basis.
                    self.load_artificial(d, settings.big_m);
                }
                Some(done) => return done,
                None => {}
            }
        }
        self.primal_phase(oracle, settings, d, observer)
    }

    /// Tries to finish an infeasibility certificate from the phase-one direction of the current
    /// basis ([`infeasible::certify_infeasible`]), the artificial columns still in it as
    /// normalizations.
    fn try_certificate<O: SupportOracle + ?Sized>(
        &mut self,
        oracle: &Counted<O>,
        d: &Wrench,
    ) -> Option<Wrench> {
        self.certificate_attempts += 1;
        let phase_one: Vector6<f64> =
            Vector6::from_fn(|j, _| if self.artificial[j] { 1.0 } else { 0.0 });
        let u0 = self.binv.tr_mul(&phase_one);
        let mut normalizers = [Wrench::zeros(); 6];
        let mut q = 0;
        for j in 0..6 {
            if self.artificial[j] {
                normalizers[q] = self.cols.column(j).into_owned();
                q += 1;
            }
        }
        let u = infeasible::certify_infeasible(
            oracle,
            d,
            &u0,
            &normalizers[..q],
            16,
            &mut self.certificate,
        )?;
        self.iterations += 1;
        Some(u)
    }

    /// Tries the Newton polish from the current basis; σ of its forces when they certify the gap.
    fn try_polish<O: SupportOracle + ?Sized>(
        &mut self,
        oracle: &Counted<O>,
        settings: &EngineSettings,
        d: &Wrench,
    ) -> Option<f64> {
        let set = oracle.as_wrench_set()?;
        self.newton_attempts += 1;
        let m = self.m;
        self.carried.iter_mut().for_each(|w| *w = 0.0);
        let upper = self.real_weight();
        if set.magnitude().is_sum() {
            // Each column of a sum magnitude is one contact's point: pool the weights by contact.
            for j in 0..6 {
                if self.artificial[j] || self.lambda[j] <= 0.0 {
                    continue;
                }
                let column = &self.forces[j * m..(j + 1) * m];
                if let Some(i) = column.iter().position(|f| f.iter().any(|x| *x != 0.0)) {
                    self.carried[i] += self.lambda[j];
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
                self.carried[i] = c.magnitude(&f, normal);
            }
        }
        let start = if self.lower > 0.0 {
            self.best_dual
        } else {
            self.u
        };
        let gap = upper / self.lower.max(f64::MIN_POSITIVE) - 1.0;
        ContactRole::guess(set.magnitude(), &self.carried, upper, gap, &mut self.roles);
        let fingerprint = oracle.fingerprint();
        let stop = newton::Stop {
            axes: self
                .axes
                .as_ref()
                .filter(|a| a.fingerprint == fingerprint)
                .map(|a| newton::AxisForces {
                    sigma: a.sigma,
                    forces: &a.forces,
                }),
            // The basis' roles as they are: role changes inside the polish (an active-set update)
            // did not pay here (results/2026-12-17-tail).
            revisions: 0,
            ..newton::Stop::certifying(settings.tolerance, self.lower, 0.5 * ANSWER_RESIDUAL)
        };
        let p = newton::polish(
            oracle,
            d,
            &start,
            &self.roles,
            upper,
            settings.newton_steps,
            &stop,
            &mut self.newton,
        )?;
        self.iterations += p.steps;
        if p.lower > self.lower {
            self.lower = p.lower;
            self.best_dual = p.dual;
        }
        let sigma = p
            .sigma
            .filter(|&s| s <= self.lower * (1.0 + settings.tolerance))?;
        // Judge the polished forces as they will be reported: balanced through the oracle.
        self.polished = true;
        if !self.answer_is_balanced(oracle, d) {
            self.polished = false;
            return None;
        }
        Some(sigma)
    }

    fn has_artificial_weight(&self, scale: f64) -> bool {
        // Without short-circuits: which columns are artificial, and how much weight they carry,
        // changes from pivot to pivot, and branches on it were mispredicted.
        let limit = FEASIBILITY * scale;
        (0..6).fold(false, |any, j| {
            any | (self.artificial[j] & (self.lambda[j] > limit))
        })
    }

    fn holds_real_solution(&self) -> bool {
        let scale = self.lambda.abs().sum();
        !self.has_artificial_weight(scale) && self.lambda.min() >= -1e-9 * scale
    }

    /// `answer = Σ_j λ_j⁺ f^(j)` over the real columns, summed over `j` in order.
    fn assemble_forces(&mut self) {
        let m = self.m;
        let answer = &mut self.answer[..m];
        answer.iter_mut().for_each(|f| *f = [0.0; 4]);
        for j in 0..6 {
            let w = self.lambda[j];
            if self.artificial[j] || w <= 0.0 {
                continue;
            }
            let column = &self.forces[j * m..(j + 1) * m];
            for i in 0..m {
                let (t, f) = (&mut answer[i], &column[i]);
                for k in 0..4 {
                    t[k] += w * f[k];
                }
            }
        }
    }

    /// Whether the answer's forces balance `d` to [`ANSWER_RESIDUAL`] and lie in the cones to
    /// [`ANSWER_CONE`] (relative to their σ), recomputed through the oracle from the forces alone.
    fn answer_is_balanced<O: SupportOracle + ?Sized>(&self, oracle: &O, d: &Wrench) -> bool {
        let check = verify_scaled(oracle, d, self.forces());
        check.residual <= ANSWER_RESIDUAL && check.cone_violation <= ANSWER_CONE
    }

    /// Whether the basis' answer certifies the gap, judged on what will be reported: σ of the
    /// assembled forces against the best lower bound, and their residual through the oracle.
    fn confirm<O: SupportOracle + ?Sized>(
        &mut self,
        oracle: &Counted<O>,
        d: &Wrench,
        tolerance: f64,
    ) -> bool {
        self.assemble_forces();
        oracle.sigma(&self.answer) <= self.lower * (1.0 + tolerance)
            && self.answer_is_balanced(oracle, d)
    }

    /// Calls the oracle at `u` and keeps the lower bound it certifies. Returns `h`.
    fn price<O: SupportOracle + ?Sized>(
        &mut self,
        oracle: &Counted<O>,
        u: &Wrench,
        d: &Wrench,
    ) -> f64 {
        oracle.support(u, &mut self.support);
        let h = self.support.value;
        let ud = u.dot(d);
        if h > 0.0 {
            if ud > 0.0 && ud / h > self.lower {
                self.lower = ud / h;
                self.best_dual = u / h;
            }
        } else if ud > 0.0 {
            // h(u) = 0 < uᵀd: no point of the set has uᵀw > 0, yet d does.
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

    /// Takes `cols` / `forces` as a basis of real points; false when it is singular.
    fn load_columns(&mut self, d: &Wrench) -> bool {
        self.artificial = [false; 6];
        self.cost = Vector6::repeat(1.0);
        self.refresh(d)
    }

    /// Takes `cols` / `forces` as a basis of real points with the given inverse; when the weights
    /// it gives do not reproduce `d` (a wrong or drifted inverse), refactorizes. False when `B` is
    /// singular.
    fn load_factored(&mut self, inverse: &Matrix6<f64>, d: &Wrench) -> bool {
        self.artificial = [false; 6];
        self.cost = Vector6::repeat(1.0);
        self.binv = *inverse;
        self.updates = 0;
        self.lambda = self.binv * d;
        self.u = self.binv.tr_mul(&self.cost);
        let residual = (self.cols * self.lambda - d).norm();
        if residual <= RESIDUAL_REFACTOR * d.norm() && self.lambda.iter().all(|x| x.is_finite()) {
            return true;
        }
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
        eta_update(&mut self.binv, r, alpha);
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

    /// Dual simplex pivots until `d` is in the basis cone (`None`), or an early outcome.
    fn dual_phase<O: SupportOracle + ?Sized, V: Observer + ?Sized>(
        &mut self,
        oracle: &Counted<O>,
        settings: &EngineSettings,
        d: &Wrench,
        anchor: Wrench,
        observer: &mut V,
    ) -> Option<LoopEnd> {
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
                return Some(LoopEnd::ColdRestart);
            }
            if self.iterations >= settings.max_iterations {
                return Some(LoopEnd::IterationLimit);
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
            let level = self.price(oracle, &u, d);
            if let Some(cert) = self.infeasible {
                return Some(LoopEnd::Infeasible(cert));
            }
            observer.observe(&self.progress(oracle, None));
            // The best-priced point enters if it lies on d's side of the ridge (α_r < 0): it is
            // the point furthest beyond the facet, so it crosses with the most progress.
            // Otherwise rotate the facet about the ridge toward d until it touches the set.
            let alpha = self.binv * self.support.wrench;
            if !(alpha[r] < -PIVOT * alpha.amax())
                && let Some(done) = self.rotate_about_ridge(oracle, settings, d, &u, &rho, level)
            {
                return Some(done);
            }
            let alpha = self.binv * self.support.wrench;
            if !(alpha[r] < -PIVOT * alpha.amax()) {
                return Some(LoopEnd::Numerical);
            }
            if !self.pivot(r, &alpha, d, settings.refactor_every) {
                return Some(LoopEnd::Numerical);
            }
        }
    }

    /// Leaves in `self.support` a point of the set beyond the ridge opposite column r on d's
    /// side: the point where the facet, rotated about the ridge (`u(t) = u − tρ`, t > 0), first
    /// touches the set again at the current level `h(u)`. φ(t) = h(u(t)) − level is convex with
    /// φ(0) = 0, so past its root the slope `−ρᵀs(t)` is positive: the point has a negative pivot
    /// element.
    fn rotate_about_ridge<O: SupportOracle + ?Sized>(
        &mut self,
        oracle: &Counted<O>,
        settings: &EngineSettings,
        d: &Wrench,
        u: &Wrench,
        rho: &Wrench,
        level: f64,
    ) -> Option<LoopEnd> {
        let (u, rho) = (*u, *rho);
        let mut lo = 0.0;
        let mut t = 1.0;
        let mut value = self.price(oracle, &(u - rho * t), d) - level;
        let mut doublings = 0;
        while value <= 0.0 {
            if let Some(cert) = self.infeasible {
                return Some(LoopEnd::Infeasible(cert));
            }
            lo = t;
            t *= 4.0;
            doublings += 1;
            if doublings > 30 {
                // h(u − tρ) stays bounded while dᵀ(u − tρ) grows without bound.
                return Some(LoopEnd::Infeasible(u - rho * t));
            }
            value = self.price(oracle, &(u - rho * t), d) - level;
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
            let v = self.price(oracle, &(u - rho * next), d) - level;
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
            self.price(oracle, &(u - rho * t), d);
        }
        None
    }

    /// Primal simplex with Big-M costs for any artificial columns.
    fn primal_phase<O: SupportOracle + ?Sized, V: Observer + ?Sized>(
        &mut self,
        oracle: &Counted<O>,
        settings: &EngineSettings,
        d: &Wrench,
        observer: &mut V,
    ) -> LoopEnd {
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
                self.price(oracle, &smoothed, d);
                h = u.dot(&self.support.wrench);
            }
            if !(h > 1.0 + settings.tolerance * 1e-3) {
                h = self.price(oracle, &u, d);
            }
            if let Some(cert) = self.infeasible {
                return LoopEnd::Infeasible(cert);
            }
            let upper = (!artificial).then(|| self.real_weight());
            if let Some(up) = upper
                && up <= self.lower * (1.0 + settings.tolerance)
                && self.holds_real_solution()
                && self.confirm(oracle, d, settings.tolerance)
            {
                observer.observe(&self.progress(oracle, upper));
                return LoopEnd::Converged;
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
                && let Some(sigma) = self.try_polish(oracle, settings, d)
            {
                observer.observe(&self.progress(oracle, Some(sigma)));
                return LoopEnd::Converged;
            }
            observer.observe(&self.progress(oracle, upper));
            if self.iterations >= settings.max_iterations {
                return LoopEnd::IterationLimit;
            }
            if let Some(up) = upper {
                let progress = up < best.0 * (1.0 - 1e-15) || self.lower > best.1 * (1.0 + 1e-15);
                best = (best.0.min(up), best.1.max(self.lower));
                since_progress = if progress { 0 } else { since_progress + 1 };
                if since_progress >= STALL_PIVOTS {
                    restart_or!(LoopEnd::Stalled);
                }
            }
            // Artificial weight near a Big-M optimum: the phase-one direction approaches an
            // infeasibility certificate, which Newton can finish (a few attempts, closer each time).
            if artificial
                && self.certificate_attempts < CERTIFICATE_ATTEMPTS
                && h <= 1.0 + CERTIFICATE_GAP * 0.1f64.powi(self.certificate_attempts as i32)
                && let Some(u) = self.try_certificate(oracle, d)
            {
                return LoopEnd::Infeasible(u);
            }
            // Reduced cost of the support point: 1 − h (its cost is 1, its price uᵀs = h).
            if h <= 1.0 + settings.tolerance * 1e-3 {
                if !artificial {
                    // Nothing improves yet the gap is open: rounding has the last word.
                    return LoopEnd::Stalled;
                }
                // Artificial weight left at a Big-M optimum: infeasible, or M too small.
                let phase_one: Vector6<f64> =
                    Vector6::from_fn(|j, _| if self.artificial[j] { 1.0 } else { 0.0 });
                let ui = self.binv.tr_mul(&phase_one);
                let hi = self.price(oracle, &ui, d);
                let uid = ui.dot(d);
                if self.infeasible.is_some()
                    || (uid > 0.0 && hi <= infeasible::INFEASIBLE * uid / d.norm())
                {
                    return LoopEnd::Infeasible(ui);
                }
                if let Some(u) = self.try_certificate(oracle, d) {
                    return LoopEnd::Infeasible(u);
                }
                if self.cost.max() > 1e15 {
                    return LoopEnd::Numerical;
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
            let Some(r) = ratio_test(&self.lambda, &alpha) else {
                restart_or!(LoopEnd::Numerical);
            };
            if !self.pivot(r, &alpha, d, settings.refactor_every) {
                restart_or!(LoopEnd::Numerical);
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

/// Harris' two-pass ratio test for the entering column `alpha = B⁻¹s` at weights `lambda`: the
/// leaving row. Pass one finds the largest step that keeps every weight above `−slack`; pass two,
/// among the rows whose exact ratio is within that step, leaves the one with the largest pivot
/// element — the numerically safest of the near-ties.
fn ratio_test(lambda: &Vector6<f64>, alpha: &Vector6<f64>) -> Option<usize> {
    let scale = lambda.abs().sum();
    let alpha_min = PIVOT * alpha.amax();
    let slack = FEASIBILITY * scale;
    let (lambda, alpha) = (&lambda.data.0[0], &alpha.data.0[0]);
    // Branch-free: whether a row is eligible (`α_j` above the pivot tolerance) is as good as
    // random from pivot to pivot, and a mispredicted branch per row cost more than the divisions
    // of every row (ineligible rows' quotients are computed and masked out). The minimum and
    // the selection are plain comparisons, so NaNs are dropped as before.
    let weight: [f64; 6] = std::array::from_fn(|j| if lambda[j] > 0.0 { lambda[j] } else { 0.0 });
    let ratio: [f64; 6] = std::array::from_fn(|j| weight[j] / alpha[j]);
    // (`black_box` keeps the compiler from moving the divisions back under branches on
    // eligibility.)
    let bound: [f64; 6] =
        std::hint::black_box(std::array::from_fn(|j| (weight[j] + slack) / alpha[j]));
    let eligible: [bool; 6] = std::array::from_fn(|j| alpha[j] > alpha_min);
    let mut theta_max = f64::INFINITY;
    for j in 0..6 {
        let bound = select(eligible[j], bound[j], f64::INFINITY);
        theta_max = if bound < theta_max { bound } else { theta_max };
    }
    if !theta_max.is_finite() {
        return None;
    }
    // Among the rows whose exact ratio is within that step, the largest pivot element (the
    // first of equals).
    let mut best = usize::MAX;
    let mut best_alpha = f64::NEG_INFINITY;
    for j in 0..6 {
        let candidate = eligible[j] & (ratio[j] <= theta_max);
        let a = select(candidate, alpha[j], f64::NEG_INFINITY);
        let better = a > best_alpha;
        best = if better { j } else { best };
        best_alpha = if better { a } else { best_alpha };
    }
    (best != usize::MAX).then_some(best)
}

/// The eta update of `B⁻¹` when column `r` is replaced by a point with `α = B⁻¹s`:
/// `B'⁻¹ = B⁻¹ − (α − e_r) ρ_rᵀ/α_r` (ρ_r: row r of `B⁻¹`), which divides row r by α_r and
/// eliminates α from the others, as one branch-free rank-one update.
fn eta_update(binv: &mut Matrix6<f64>, r: usize, alpha: &Vector6<f64>) {
    let rho: Vector6<f64> = binv.row(r).transpose();
    let mut shift = *alpha;
    shift[r] -= 1.0;
    binv.ger(-1.0 / alpha[r], &shift, &rho, 1.0);
}

/// `if c { a } else { b }` by masks on the bits, which the compiler keeps free of branches.
#[inline(always)]
fn select(c: bool, a: f64, b: f64) -> f64 {
    let mask = u64::from(c).wrapping_neg();
    f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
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

#[cfg(test)]
mod tests {
    use super::*;

    fn well_conditioned() -> Matrix6<f64> {
        Matrix6::from_fn(|r, c| {
            if r == c {
                3.0
            } else {
                ((r * 7 + c * 3) % 5) as f64 * 0.2 - 0.4
            }
        })
    }

    #[test]
    fn eta_updates_match_a_fresh_inverse() {
        let mut b = well_conditioned();
        let mut binv = b.try_inverse().unwrap();
        // Twelve column replacements in a row, as pivots make them.
        for step in 0..12 {
            let r = (step * 5) % 6;
            let s = Vector6::from_fn(|k, _| {
                ((k + step) % 4) as f64 * 0.3 + if k == r { 2.0 } else { 0.1 }
            });
            let alpha = binv * s;
            assert!(alpha[r].abs() > 1e-3, "a valid pivot");
            eta_update(&mut binv, r, &alpha);
            b.set_column(r, &s);
            let fresh = b.try_inverse().unwrap();
            let err = (binv - fresh).amax() / fresh.amax();
            assert!(err < 1e-12, "step {step}: relative error {err:e}");
            assert!((b * binv - Matrix6::identity()).amax() < 1e-12);
        }
    }

    /// The two-pass Harris test as it was written with branches and `f64::max`/`min`: the
    /// reference the branch-free [`ratio_test`] must reproduce.
    fn ratio_test_reference(lambda: &Vector6<f64>, alpha: &Vector6<f64>) -> Option<usize> {
        let scale = lambda.abs().sum();
        let alpha_min = PIVOT * alpha.amax();
        let slack = FEASIBILITY * scale;
        let mut theta_max = f64::INFINITY;
        for j in 0..6 {
            if alpha[j] > alpha_min {
                theta_max = theta_max.min((lambda[j].max(0.0) + slack) / alpha[j]);
            }
        }
        if !theta_max.is_finite() {
            return None;
        }
        let mut best: Option<usize> = None;
        for j in 0..6 {
            if alpha[j] > alpha_min
                && lambda[j].max(0.0) / alpha[j] <= theta_max
                && best.is_none_or(|b| alpha[j] > alpha[b])
            {
                best = Some(j);
            }
        }
        best
    }

    #[test]
    fn the_branch_free_ratio_test_is_the_two_pass_test() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // Entries drawn from a small set of values so that ties, zero weights, zero and
        // tiny pivot elements, exact near-ties within the slack and infinities are common.
        let values = [
            0.0,
            -0.0,
            1.0,
            2.0,
            0.5,
            -1.0,
            -3.0,
            1e-14,
            -1e-14,
            1e-300,
            3.0,
            1.0 + 1e-13,
            f64::INFINITY,
        ];
        let mut found = [0usize; 2];
        for k in 0..200_000 {
            let draw = |rng: &mut rand_chacha::ChaCha8Rng| {
                if k % 2 == 0 {
                    values[rng.random_range(0..values.len())]
                } else {
                    rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-3..4))
                }
            };
            let lambda = Vector6::from_fn(|_, _| draw(&mut rng));
            let alpha = Vector6::from_fn(|_, _| draw(&mut rng));
            let expected = ratio_test_reference(&lambda, &alpha);
            assert_eq!(
                ratio_test(&lambda, &alpha),
                expected,
                "λ {lambda:?}, α {alpha:?}"
            );
            found[usize::from(expected.is_some())] += 1;
        }
        assert!(
            found[0] > 1000 && found[1] > 1000,
            "both outcomes drawn: {found:?}"
        );
    }

    #[test]
    fn ratio_test_takes_the_minimum_ratio() {
        let lambda = Vector6::new(1.0, 2.0, 0.5, 3.0, 1.0, 4.0);
        let alpha = Vector6::new(1.0, 1.0, 1.0, -1.0, 0.0, 2.0);
        // Ratios: 1, 2, 0.5, –, –, 2: row 2 leaves.
        assert_eq!(ratio_test(&lambda, &alpha), Some(2));
        // No positive pivot element: the ray is unbounded along s, no row leaves.
        let alpha = Vector6::new(-1.0, 0.0, -2.0, 0.0, 0.0, -0.5);
        assert_eq!(ratio_test(&lambda, &alpha), None);
    }

    #[test]
    fn ratio_test_ties_go_to_the_largest_pivot_element() {
        // Rows 0 and 3 tie at ratio 0.5 (a degenerate vertex); Harris leaves the larger pivot.
        let lambda = Vector6::new(0.5, 2.0, 3.0, 1.0, 1.0, 1.0);
        let alpha = Vector6::new(1.0, 0.1, 0.2, 2.0, 0.0, 0.0);
        assert_eq!(ratio_test(&lambda, &alpha), Some(3));
        // A near-tie within the slack counts as a tie too.
        let lambda = Vector6::new(0.5, 2.0, 3.0, 1.0 + 1e-14, 1.0, 1.0);
        assert_eq!(ratio_test(&lambda, &alpha), Some(3));
        // Zero weights (degenerate pivots): the zero-ratio rows tie; the largest element leaves.
        let lambda = Vector6::new(0.0, 0.0, 1.0, 1.0, 1.0, 1.0);
        let alpha = Vector6::new(0.5, 3.0, 1.0, 1.0, 0.0, 0.0);
        assert_eq!(ratio_test(&lambda, &alpha), Some(1));
    }
}
