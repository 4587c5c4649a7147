//! The Newton polish: quadratic convergence on the KKT system of the dual, from a dual
//! direction and an active structure that are already close (docs/method.md §6).
//!
//! The dual of the minimum-force problem is `max uᵀd s.t. h_i(u) ≤ 1` for every contact (4a,
//! sum magnitudes) or `Σ_i h_i(u) ≤ 1` (4b, max magnitudes), where each `h_i` is smooth away
//! from a few kinks ([`ScaledContact::curvature_form`](crate::oracle::ScaledContact::curvature_form)).
//! A start names which contacts the optimum uses and how ([`ContactRole`]): for 4a every contact
//! that carries force is *active* (`h_k(u) = 1`, its own multiplier μ_k); for 4b the contacts at
//! the maximal magnitude are *full* (they share σ and the constraint `Σ h_i = 1`) and those below
//! it are *partial*: their force lies on the side of the friction cone, where `u` sits exactly on
//! the boundary `h_i(u) = 0` of the contact's active region, with its own multiplier
//! `s_i ∈ [0, σ]`. The structure comes from any nearly optimal forces — a simplex basis' (the
//! engine), a hierarchy facet's — through [`ContactRole::guess`]. The optimality conditions are
//! then a square system
//!
//! ```text
//!     4a:  Σ_{k} μ_k ∇h_k(u) = d,                          h_k(u) = 1   (k active)
//!     4b:  σ Σ_{full} ∇h_i(u) + Σ_{partial} s_i ∇h_i(u) = d,  Σ_{full} h_i(u) = 1,  h_i(u) = 0
//! ```
//!
//! (for partial contacts `h_i` is the unclipped rim piece), and `∇h_i(u) = G_i f_i(u)` is contact
//! i's support point, so a solution *is* a primal answer: contact i applies its multiplier times
//! `f_i(u)`, which lies in its cone, balances `d` up to the KKT residual, and has σ = Σμ_k (4a) or σ
//! (4b, the partial multipliers being below it). Newton's method on this system,
//!
//! ```text
//!     [ A   G ] [δu]     [r1]      A = Σ_k μ_k ∇²h_k(u),  G = [∇h_k(u)] by group,
//!     [ Gᵀ  0 ] [δμ] = − [r2]      r1 = Σ_k μ_k ∇h_k − d,  r2 = h_k − target_k,
//! ```
//!
//! is solved through the Schur complement of `A + GGᵀ` (positive definite when the optimum is
//! nondegenerate, while `A` alone is singular along u by homogeneity), and backtracks on the
//! certified lower bound `φ(u) = uᵀd / h_W(u)`, with `h_W` always from the oracle itself. When the
//! guess of roles or the structure is wrong (a kink, a contact changing region, an indefinite
//! system, a negative or too large multiplier) the polish gives up and the caller carries on by
//! other means: it is an accelerator, never the only path to an answer. Iteration counts with and
//! without it are in `results/2026-12-13-baselines/out/iterations.txt`.
//!
//! A caller may let the polish change the roles it was given ([`Stop::revisions`], an active-set
//! update, docs/method.md §6.4): when a nearly converged iterate has a multiplier that is no force
//! (negative: the contact idles; a partial one above σ: it is at the maximum), or when no step can
//! be taken or none improves the certificate (then also an idle contact whose support value says
//! it carries force joins, and for a max magnitude the full contact nearest its boundary moves
//! below the maximum), and steps longer than `‖u‖` are cut to it instead of ending the polish.
//! The hierarchy's Newton-first starts of the sum magnitudes use it; the engine's polish does not
//! (measured in `results/2026-12-17-tail`). [`Polished::ended`] says why a polish ended.

use nalgebra::Vector6;

use super::cholesky6::Cholesky6;
use crate::model::{Magnitude, Wrench};
use crate::oracle::{CurvatureForm, Region, SupportOracle};

/// Relative width of a kink: closer than this (relative to `‖G_iᵀu‖`) counts as on it.
pub(crate) const KINK: f64 = 1e-9;

/// Relative KKT residual at which the iteration stops.
const CONVERGED: f64 = 1e-14;

/// Relative KKT residual below which the polished forces are accepted as balanced.
const ACCEPTED: f64 = 1e-12;

/// Largest relative residual [`Stop::axes`] is asked to cancel (a larger one means forces far from
/// balancing `d`, not worth patching).
const CANCELLED: f64 = 0.1;

/// Backtracking halvings of a Newton step before the polish gives up.
const HALVINGS: i32 = 3;

/// Longest Newton step, relative to `|u|` (longer ones are cut to it).
const TRUST: f64 = 1.0;

/// Role changes [`Stop::certifying`] allows a polish ([`Stop::revisions`]).
pub const REVISIONS: usize = 3;

/// What a contact does at the optimum, as the polish is told (see the module docs): the active
/// structure a start names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactRole {
    /// Carries nothing; its constraint only bounds the certificate.
    Idle,
    /// Sum magnitudes: carries force, `h_k(u) = 1`, with its own multiplier (its magnitude).
    Active {
        /// Initial multiplier μ_k.
        multiplier: f64,
    },
    /// Max magnitudes: at the maximal magnitude; the full contacts share σ and `Σ h_i(u) = 1`.
    AtMaximum,
    /// Max magnitudes: below the maximum, on the side of its cone (`h_i(u) = 0` on the unclipped
    /// rim piece), with its own multiplier.
    BelowMaximum {
        /// Initial multiplier s_i ∈ [0, σ].
        multiplier: f64,
    },
}

impl ContactRole {
    /// Guesses each contact's role from the magnitude it carries in some nearly optimal forces
    /// (`carried[i]`, e.g. a simplex basis' or a hierarchy facet's), their σ `upper` and their
    /// certified relative `gap`: every contact with weight is active (sum magnitudes); a contact
    /// within a few gaps of the maximum is at it, one carrying more than a small fraction of it is
    /// below it, the rest idle (max magnitudes).
    pub fn guess(
        magnitude: Magnitude,
        carried: &[f64],
        upper: f64,
        gap: f64,
        roles: &mut [ContactRole],
    ) {
        // The forces are only that accurate: a contact within a few gaps of the maximum is at it.
        let full = 1.0 - 4.0 * gap.max(1e-9);
        for (role, &w) in roles.iter_mut().zip(carried) {
            *role = if magnitude.is_sum() {
                if w > 0.0 {
                    ContactRole::Active { multiplier: w }
                } else {
                    ContactRole::Idle
                }
            } else if w >= full * upper {
                ContactRole::AtMaximum
            } else if w > 1e-6 * upper {
                ContactRole::BelowMaximum { multiplier: w }
            } else {
                ContactRole::Idle
            };
        }
    }
}

/// Scratch space sized for one grasp, so that a polish does not allocate.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// The polished per-contact forces (scaled), valid after a successful polish.
    forces: Vec<[f64; 4]>,
    maximizers: Vec<[f64; 4]>,
    /// Group of each contact (`usize::MAX`: not active).
    group: Vec<usize>,
    /// Each contact's support value at the last evaluation (for an active contact its smooth
    /// piece's, for a partial one the unclipped rim piece's).
    values: Vec<f64>,
    /// Each active contact's curvature at the last evaluation, in factored form `(α, region,
    /// z)` ([`ScaledContact::curvature_form`](crate::oracle::ScaledContact::curvature_form)),
    /// mapped to wrench space only when a step is taken ([`curvature`]).
    forms: Vec<(f64, Region, [f64; 4])>,
}

impl Workspace {
    /// Scratch space for a grasp of `contacts` contacts.
    pub fn new(contacts: usize) -> Workspace {
        Workspace {
            forces: vec![[0.0; 4]; contacts],
            maximizers: vec![[0.0; 4]; contacts],
            group: vec![usize::MAX; contacts],
            values: vec![0.0; contacts],
            forms: vec![(0.0, Region::Linear, [0.0; 4]); contacts],
        }
    }

    /// The polished forces (scaled spin), valid when the last [`polish`] returned `sigma`.
    pub fn forces(&self) -> &[[f64; 4]] {
        &self.forces
    }
}

/// When a polish may stop: as soon as the forces of an iterate — its multipliers times its
/// maximizers — balance `d` to `residual` (relative to `‖d‖`) and their σ is within `gap` of the
/// best certified lower bound (the polish's own, or `lower`, one the caller already holds). The
/// KKT residual need not reach rounding level: those forces are the answer, certified by what
/// the caller checks of them. A stop with zero gap and residual asks for the KKT system solved to rounding.
///
/// With `axes`, forces for the ±axis wrenches, a larger residual is cancelled instead: forces
/// that balance `d + r` plus `|r_k|` times the answer for `−sign(r_k) e_k`, for each axis, balance
/// `d` exactly and stay in the cones, at a σ cost of at most `Σ_k |r_k| σ*(−sign(r_k) e_k)`; the
/// polish stops once the cancelled forces certify the gap, whatever the residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop<'a> {
    /// Certified relative gap `σ(f)/lower − 1` that suffices.
    pub gap: f64,
    /// Relative equilibrium residual `‖Σ_i G_i f_i − d‖/‖d‖` the forces must meet.
    pub residual: f64,
    /// A certified lower bound on σ*(d) the caller holds (0 when none).
    pub lower: f64,
    /// Answers for the twelve ±axis wrenches that cancel a residual.
    pub axes: Option<AxisForces<'a>>,
    /// Role changes the polish may make when the start's roles turn out wrong (an active-set
    /// update, see [`polish`]); 0 keeps the roles it was given (but for the full contacts of a
    /// max magnitude found inactive, which are always moved below the maximum, twice at most).
    pub revisions: usize,
}

/// Forces for the twelve ±axis wrenches of scaled coordinates: `forces[j·m..(j+1)·m]` produce
/// `e_k / sigma[j]` for `j = 2k` and `−e_k / sigma[j]` for `j = 2k + 1`, lie in the cones and have
/// σ ≤ 1, so `sigma[j]` is an upper bound on σ*(±e_k) (the hierarchy's axis points).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisForces<'a> {
    /// σ of the answer for `+e_k` (entry `2k`) and `−e_k` (entry `2k + 1`).
    pub sigma: [f64; 12],
    /// The forces, `m` per wrench, scaled to unit σ.
    pub forces: &'a [[f64; 4]],
}

impl AxisForces<'_> {
    /// The σ cost of cancelling the residual `r = Σ_i G_i f_i − d`: `Σ_k |r_k| σ*(−sign(r_k) e_k)`.
    #[inline]
    pub fn cost(&self, r: &[f64; 6]) -> f64 {
        (0..6)
            .map(|k| {
                let j = if r[k] > 0.0 { 2 * k + 1 } else { 2 * k };
                r[k].abs() * self.sigma[j]
            })
            .sum()
    }

    /// Adds to `forces` (which balance `d + r`) the axis answers for `−r`.
    pub fn cancel(&self, r: &[f64; 6], forces: &mut [[f64; 4]]) {
        let m = forces.len();
        for k in 0..6 {
            if r[k] == 0.0 {
                continue;
            }
            let j = if r[k] > 0.0 { 2 * k + 1 } else { 2 * k };
            let weight = r[k].abs() * self.sigma[j];
            for (f, a) in forces.iter_mut().zip(&self.forces[j * m..(j + 1) * m]) {
                for q in 0..4 {
                    f[q] += weight * a[q];
                }
            }
        }
    }
}

/// Relative equilibrium residual, per unit of requested gap, at which [`Stop::certifying`] lets
/// a polish stop. Forces that balance `d + r` bound σ*(d + r), not σ*(d): their σ can fall below
/// σ*(d) by about `σ*·‖r‖/‖d‖`, so the residual is kept four orders of magnitude below the gap it
/// is to certify.
pub const RESIDUAL_PER_GAP: f64 = 1e-4;

impl Stop<'_> {
    /// Stop once the forces certify `gap` against the best of the polish's lower bounds and
    /// `lower`, balanced to [`RESIDUAL_PER_GAP`] times the gap and at most to `residual`.
    pub fn certifying(gap: f64, lower: f64, residual: f64) -> Stop<'static> {
        Stop {
            gap,
            residual: (RESIDUAL_PER_GAP * gap).min(residual),
            lower,
            axes: None,
            revisions: REVISIONS,
        }
    }
}

/// The outcome of a polish.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Polished {
    /// Certified lower bound `uᵀd / h_W(u)` at the best evaluated dual point.
    pub lower: f64,
    /// That dual point scaled to `h_W = 1` (a certificate for every wrench).
    pub dual: Wrench,
    /// σ of [`Workspace::forces`], when they were accepted (converged KKT system, admissible
    /// multipliers).
    pub sigma: Option<f64>,
    /// Newton steps taken.
    pub steps: usize,
    /// Why the iteration ended.
    pub ended: Ended,
}

/// Why a polish ended (for diagnosis: only [`Polished::sigma`] says whether it succeeded).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Ended {
    /// The forces of an iterate met the [`Stop`].
    Stopped,
    /// The KKT residual reached rounding level (or was accepted at the step limit or at a step
    /// that could not be taken).
    Converged,
    /// Converged, but a multiplier is negative (a contact named active or partial carries none)
    /// or a partial multiplier exceeds σ (the contact is at the maximum).
    Inadmissible,
    /// An active contact at a kink, gone inactive, or a non-finite evaluation.
    Kink,
    /// A step lowered the certificate three halvings long.
    Backtracking,
    /// A step longer than `‖u‖`.
    StepTooLong,
    /// A factorization of the step failed (a degenerate structure).
    Singular,
    /// The step limit, with the residual above acceptance.
    StepLimit,
}

/// The last accepted Newton iterate and the step taken from it, for backtracking.
#[derive(Clone, Copy)]
struct Accepted {
    u: Wrench,
    mu: Vector6<f64>,
    merit: f64,
    du: Wrench,
    dmu: Vector6<f64>,
}

/// The KKT residual and Jacobian at one dual point (filled in place by [`evaluate`]).
struct Kkt {
    /// `A = Σ_k μ_k Σ_{i∈k} ∇²h_i(u)`, a packed lower triangle (entry `(i, j ≤ i)` at
    /// `i(i+1)/2 + j`), filled by [`curvature`] before a step.
    a: [f64; 21],
    /// The columns `g_k = Σ_{i∈k} ∇h_i(u)` of `G`, one per group.
    g: [[f64; 6]; 6],
    r1: [f64; 6],
    r2: [f64; 6],
    /// `h_W(u)` over every contact.
    support: f64,
    /// `uᵀd / h_W(u)`.
    merit: f64,
    /// `‖r1‖/‖d‖`.
    balance: f64,
    /// `‖r1‖/‖d‖ + max |r2|`.
    residual: f64,
}

impl Kkt {
    fn new() -> Kkt {
        Kkt {
            a: [0.0; 21],
            g: [[0.0; 6]; 6],
            r1: [0.0; 6],
            r2: [0.0; 6],
            support: 0.0,
            merit: 0.0,
            balance: 0.0,
            residual: 0.0,
        }
    }
}

/// Runs at most `max_steps` Newton steps on the dual KKT system of `d` (scaled coordinates), from
/// the dual direction `u0` and the active structure `roles` (one per contact), with σ `sigma` as
/// the initial shared multiplier of the max magnitudes, until the KKT residual is at rounding
/// level or the forces of an iterate meet `stop`. `None` when the oracle has no contact
/// structure or the roles name nothing. Every certificate comes from `oracle.support_value`.
#[allow(clippy::too_many_arguments)]
pub fn polish<O: SupportOracle + ?Sized>(
    oracle: &O,
    d: &Wrench,
    u0: &Wrench,
    roles: &[ContactRole],
    sigma: f64,
    max_steps: usize,
    stop: &Stop,
    ws: &mut Workspace,
) -> Option<Polished> {
    let set = oracle.as_wrench_set()?;
    let sum = set.magnitude().is_sum();
    let (mut mu, mut target, mut groups) = assign_groups(sum, roles, sigma, &mut ws.group)?;
    let mut u = *u0;
    let (mut steps, mut halvings) = (0, 0);
    let mut accepted: Option<Accepted> = None;
    let mut best: Option<(Wrench, f64, f64)> = None;
    // A contact guessed at the maximum that turns out inactive is below it: it is moved to a
    // partial group of its own and the iteration restarts (at most twice).
    let mut moved = 0;
    // Role changes made (at most `stop.revisions`), and a failure waiting for the evaluation of
    // the point the polish fell back to, where the roles are revised or the polish gives up.
    let mut revisions = 0;
    let mut pending: Option<Ended> = None;
    let mut kkt = Kkt::new();
    let ended = loop {
        match evaluate(oracle, d, &u, &mu, &target, groups, ws, &mut kkt) {
            Ok(()) => {}
            Err(Some(i)) if !sum && moved < 2 && groups < 6 => {
                moved += 1;
                ws.group[i] = groups;
                mu[groups] = 0.5 * sigma;
                target[groups] = 0.0;
                groups += 1;
                u = *u0;
                mu[0] = sigma;
                accepted = None;
                halvings = 0;
                pending = None;
                continue;
            }
            Err(Some(i)) if sum && revisions < stop.revisions && groups > 1 => {
                // An active contact of a sum magnitude gone inactive or onto a kink: idle from
                // here on (an idle contact needs no smoothness).
                revisions += 1;
                let k = ws.group[i];
                remove_group(
                    k,
                    usize::MAX,
                    &mut ws.group,
                    &mut mu,
                    &mut target,
                    &mut groups,
                );
                accepted = None;
                halvings = 0;
                pending = None;
                continue;
            }
            Err(_) => break pending.unwrap_or(Ended::Kink),
        }
        if best.is_none_or(|b| kkt.merit > b.1) {
            best = Some((u, kkt.merit, kkt.support));
        }
        if (stop.residual > 0.0 || stop.axes.is_some()) && admissible(&mu, groups, sum) {
            // This iterate's forces may already be the answer: balanced to the residual, or
            // once their residual is cancelled.
            let lower = best.map_or(0.0, |b| b.1).max(stop.lower);
            let enough = lower * (1.0 + stop.gap);
            let sigma = if kkt.balance <= stop.residual {
                Some(assemble(set, &mu, ws))
            } else if let Some(axes) = &stop.axes
                && kkt.balance <= CANCELLED
                && assemble(set, &mu, ws) + axes.cost(&kkt.r1) <= enough
            {
                axes.cancel(&kkt.r1, &mut ws.forces);
                Some(set.sigma(&ws.forces))
            } else {
                None
            };
            if let Some(sigma) = sigma.filter(|&s| s <= enough) {
                let (u_best, lower, support) = best?;
                return Some(Polished {
                    lower,
                    dual: u_best / support,
                    sigma: Some(sigma),
                    steps,
                    ended: Ended::Stopped,
                });
            }
        }
        if let Some(failure) = pending.take() {
            // Back at the last accepted iterate after a failed step: change the roles there, or
            // give up.
            if revise(sum, true, ws, &mut mu, &mut target, &mut groups) {
                revisions += 1;
                accepted = None;
                halvings = 0;
                continue;
            }
            break failure;
        }
        if let Some(Accepted {
            u: u_prev,
            mu: mu_prev,
            merit: merit_prev,
            du,
            dmu,
        }) = accepted
            && kkt.merit < merit_prev * (1.0 - 1e-14)
        {
            // The step overshot: halve it.
            if halvings == HALVINGS {
                if revisions < stop.revisions {
                    pending = Some(Ended::Backtracking);
                    (u, mu) = (u_prev, mu_prev);
                    accepted = None;
                    halvings = 0;
                    continue;
                }
                break Ended::Backtracking;
            }
            halvings += 1;
            let t = 0.5f64.powi(halvings);
            u = u_prev + du * t;
            mu = mu_prev + dmu * t;
            continue;
        }
        halvings = 0;
        if kkt.residual <= REVISE_AT
            && !admissible(&mu, groups, sum)
            && revisions < stop.revisions
            && revise(sum, false, ws, &mut mu, &mut target, &mut groups)
        {
            // Nearly converged with a multiplier that is no force: the roles were wrong.
            revisions += 1;
            accepted = None;
            continue;
        }
        if kkt.residual <= CONVERGED {
            break Ended::Converged;
        }
        let failure = if steps >= max_steps {
            if kkt.residual <= ACCEPTED {
                break Ended::Converged;
            }
            Ended::StepLimit
        } else {
            curvature(set, &mu, ws, &mut kkt);
            match newton_step(&kkt, groups) {
                None if kkt.residual <= ACCEPTED => break Ended::Converged,
                None => Ended::Singular,
                Some((du, _)) if !du.norm().is_finite() => Ended::StepTooLong,
                Some((mut du, mut dmu)) => {
                    // A step longer than `u` leaves the region where the roles describe the
                    // problem: it is cut to half of `|u|` (a trust region) and judged by the
                    // certificate like any other.
                    let (ud, uu) = (du.norm(), u.norm());
                    if ud > uu && stop.revisions == 0 {
                        break Ended::StepTooLong;
                    }
                    if ud > TRUST * uu {
                        let t = TRUST * uu / ud;
                        du *= t;
                        dmu *= t;
                    }
                    accepted = Some(Accepted {
                        u,
                        mu,
                        merit: kkt.merit,
                        du,
                        dmu,
                    });
                    u += du;
                    mu += dmu;
                    steps += 1;
                    continue;
                }
            }
        };
        // A step that cannot be taken (or no step left): change the roles here, or give up.
        if failure != Ended::StepLimit
            && revisions < stop.revisions
            && revise(sum, true, ws, &mut mu, &mut target, &mut groups)
        {
            revisions += 1;
            accepted = None;
            continue;
        }
        break failure;
    };
    let (u_best, lower, support) = best?;
    let mut out = Polished {
        lower,
        dual: u_best / support,
        sigma: None,
        steps,
        ended,
    };
    // Forces only from a converged evaluation at the current u (the maximizers in `ws` are its).
    if ended == Ended::Converged {
        if admissible(&mu, groups, sum) {
            out.sigma = Some(assemble(set, &mu, ws));
        } else {
            out.ended = Ended::Inadmissible;
        }
    }
    Some(out)
}

/// Relative KKT residual below which a polish trusts the signs of its multipliers: a
/// multiplier that is no force there means wrong roles ([`revise`]).
const REVISE_AT: f64 = 1e-6;

/// Removes multiplier group `k` of `groups`: its contacts go to group `to` (`usize::MAX`: idle;
/// 0: the full group of a max magnitude), the later groups move down by one.
fn remove_group(
    k: usize,
    to: usize,
    group: &mut [usize],
    mu: &mut Vector6<f64>,
    target: &mut [f64; 6],
    groups: &mut usize,
) {
    for g in group.iter_mut() {
        if *g == k {
            *g = to;
        } else if *g != usize::MAX && *g > k {
            *g -= 1;
        }
    }
    for j in k..*groups - 1 {
        mu[j] = mu[j + 1];
        target[j] = target[j + 1];
    }
    mu[*groups - 1] = 0.0;
    target[*groups - 1] = 1.0;
    *groups -= 1;
}

/// One role change from the last evaluation (an active-set update), in order: the group whose
/// multiplier is furthest from a force (negative: its contacts idle; a partial one above σ: at
/// the maximum); with `stuck` (no step can be taken, or none improves the certificate), else
/// an idle contact whose support value says it carries force at the optimum (sum magnitudes:
/// above the active contacts'; max magnitudes: above zero), added with a small multiplier, and
/// for a max magnitude the full contact nearest its boundary moved below the maximum. Whether a
/// change was made.
fn revise(
    sum: bool,
    stuck: bool,
    ws: &mut Workspace,
    mu: &mut Vector6<f64>,
    target: &mut [f64; 6],
    groups: &mut usize,
) -> bool {
    let scale = if sum {
        mu.iter().take(*groups).map(|x| x.abs()).sum::<f64>()
    } else {
        mu[0].abs()
    };
    if !(scale > 0.0) {
        return false;
    }
    // The worst multiplier.
    let mut worst: Option<(usize, usize, f64)> = None;
    for k in (if sum { 0 } else { 1 })..*groups {
        let (to, violation) = if mu[k] < 0.0 {
            (usize::MAX, -mu[k])
        } else if !sum && mu[k] > mu[0] {
            (0, mu[k] - mu[0])
        } else {
            continue;
        };
        if worst.is_none_or(|w| violation > w.2) {
            worst = Some((k, to, violation));
        }
    }
    if let Some((k, to, _)) = worst
        && (*groups > 1 || to == 0)
    {
        remove_group(k, to, &mut ws.group, mu, target, groups);
        return true;
    }
    if !stuck || *groups == 6 {
        return false;
    }
    // The idle contact with the largest support value, against the active ones'.
    let (mut idle, mut active) = (None::<(usize, f64)>, 0.0f64);
    let mut nearest_full: Option<(usize, f64)> = None;
    let mut full = 0;
    for (i, (&g, &h)) in ws.group.iter().zip(&ws.values).enumerate() {
        if g == usize::MAX {
            if idle.is_none_or(|b| h > b.1) {
                idle = Some((i, h));
            }
        } else if target[g] != 0.0 {
            active = active.max(h);
            if !sum {
                full += 1;
                if nearest_full.is_none_or(|b| h < b.1) {
                    nearest_full = Some((i, h));
                }
            }
        }
    }
    let added = if sum {
        idle.filter(|&(_, h)| h > active)
            .map(|(i, _)| (i, 0.1 * scale / *groups as f64, 1.0))
    } else {
        idle.filter(|&(_, h)| h > 1e-12)
            .map(|(i, _)| (i, 0.1 * scale, 0.0))
            .or(nearest_full
                .filter(|_| full > 1)
                .map(|(i, _)| (i, 0.5 * scale, 0.0)))
    };
    let Some((i, multiplier, goal)) = added else {
        return false;
    };
    ws.group[i] = *groups;
    mu[*groups] = multiplier;
    target[*groups] = goal;
    *groups += 1;
    true
}

/// The groups of `roles` (see [`polish`]) into `group` (one per contact, `usize::MAX` for an
/// idle one): the initial multipliers, each group's target value of `Σ_{i∈k} h_i` and the group
/// count; `None` when the roles do not fit the magnitude or name nothing.
fn assign_groups(
    sum: bool,
    roles: &[ContactRole],
    sigma: f64,
    group: &mut [usize],
) -> Option<(Vector6<f64>, [f64; 6], usize)> {
    let mut mu = Vector6::zeros();
    let mut target = [1.0; 6];
    let mut groups = 0;
    if !sum {
        // Group 0: the contacts at the maximal magnitude, sharing σ and Σ h_i = 1.
        mu[0] = sigma;
        groups = 1;
    }
    for (slot, role) in group.iter_mut().zip(roles) {
        *slot = match *role {
            ContactRole::Idle => usize::MAX,
            ContactRole::AtMaximum if !sum => 0,
            ContactRole::Active { multiplier } if sum => {
                if groups == 6 {
                    return None;
                }
                mu[groups] = multiplier;
                groups += 1;
                groups - 1
            }
            ContactRole::BelowMaximum { multiplier } if !sum => {
                if groups == 6 {
                    return None;
                }
                mu[groups] = multiplier;
                target[groups] = 0.0;
                groups += 1;
                groups - 1
            }
            // A role of the other kind of magnitude: the start does not fit this set.
            _ => return None,
        };
    }
    if groups == 0 || (!sum && !group.contains(&0)) {
        return None;
    }
    Some((mu, target, groups))
}

/// First derivatives of the optimum of the dual KKT system in `d` (the implicit function
/// theorem): at a solution `(u*, μ*)` of `F(u, μ; d) = 0` (the system of the module docs),
/// `∂F/∂(u, μ) = [A G; Gᵀ 0]` and `∂F/∂d = [−I; 0]`, so `∂(u*, μ*)/∂d_j` solves
/// `[A G; Gᵀ 0] x = [e_j; 0]` — six solves with the Newton step's factorization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivity {
    /// The multipliers at the optimum, one per group (group 0 is σ for the max magnitudes).
    pub mu: [f64; 6],
    /// Groups in use.
    pub groups: usize,
    /// `∂u*/∂d_j`, column `j` (`du[j][r] = ∂u*_r/∂d_j`).
    pub du: [[f64; 6]; 6],
    /// `∂μ*_k/∂d_j` at `dmu[j][k]`.
    pub dmu: [[f64; 6]; 6],
}

/// [`Sensitivity`] of the optimum of `d` at the dual point `u` (a converged polish's, `h_W(u) = 1`)
/// with the active structure `roles` and σ `sigma`, the multipliers the roles carry (for a
/// converged answer, each contact's magnitude); the group of each contact into `group` (as
/// [`polish`] numbers them). `None` at a kink, when the roles do not fit, or when the system is
/// degenerate or its residual at `u` is not small (`u` is not the optimum these roles describe).
pub fn sensitivity(
    set: &crate::oracle::WrenchSet,
    d: &Wrench,
    u: &Wrench,
    roles: &[ContactRole],
    sigma: f64,
    ws: &mut Workspace,
) -> Option<Sensitivity> {
    let sum = set.magnitude().is_sum();
    let (mu, target, groups) = assign_groups(sum, roles, sigma, &mut ws.group)?;
    let mut kkt = Kkt::new();
    evaluate(set, d, u, &mu, &target, groups, ws, &mut kkt).ok()?;
    if !(kkt.residual <= 1e-6) {
        return None;
    }
    curvature(set, &mu, ws, &mut kkt);
    let mut out = Sensitivity {
        mu: std::array::from_fn(|k| mu[k]),
        groups,
        du: [[0.0; 6]; 6],
        dmu: [[0.0; 6]; 6],
    };
    kkt.r2 = [0.0; 6];
    for j in 0..6 {
        // `newton_step` solves `K x = −[r1; r2]`.
        kkt.r1 = [0.0; 6];
        kkt.r1[j] = -1.0;
        let (du, dmu) = newton_step(&kkt, groups)?;
        out.du[j] = du.into();
        out.dmu[j] = dmu.into();
    }
    Some(out)
}

impl Workspace {
    /// Group of each contact in the last polish or [`sensitivity`] (`usize::MAX`: not active).
    pub fn groups(&self) -> &[usize] {
        &self.group
    }
}

/// Multipliers that are forces: non-negative, and for the partial contacts of a max magnitude at
/// most the maximum.
#[inline]
fn admissible(mu: &Vector6<f64>, groups: usize, sum: bool) -> bool {
    (0..groups).all(|k| mu[k] >= 0.0 && (sum || k == 0 || mu[k] <= mu[0]))
}

/// The forces of the last evaluation, each contact's multiplier times its maximizer, into
/// `ws.forces`; returns their σ.
fn assemble(set: &crate::oracle::WrenchSet, mu: &Vector6<f64>, ws: &mut Workspace) -> f64 {
    for (i, slot) in ws.forces.iter_mut().enumerate() {
        let weight = match ws.group[i] {
            usize::MAX => 0.0,
            k => mu[k],
        };
        let f = ws.maximizers[i];
        *slot = [f[0] * weight, f[1] * weight, f[2] * weight, f[3] * weight];
    }
    set.sigma(&ws.forces)
}

/// The KKT residual and Jacobian at u into `kkt`, and the maximizers in `ws`, in one pass over
/// the contacts that also gives the certificate `h_W(u)`: each contact's dual `G_iᵀu` is formed
/// once, its exact support value is the smooth piece's value where the contact is active on it
/// (bit for bit what the oracle computes, see
/// [`ScaledContact::curvature_form`](crate::oracle::ScaledContact::curvature_form)) and the
/// oracle's own per-contact support elsewhere, and each active contact's curvature is kept in
/// factored form for [`curvature`] (which forms `A` only when a step is taken). The evaluation counts as one support-value call of `oracle`. An error at a kink or when an active
/// contact has gone inactive; for a full contact of a max magnitude, it names the contact.
#[allow(clippy::too_many_arguments)]
fn evaluate<O: SupportOracle + ?Sized>(
    oracle: &O,
    d: &Wrench,
    u: &Wrench,
    mu: &Vector6<f64>,
    target: &[f64; 6],
    groups: usize,
    ws: &mut Workspace,
    kkt: &mut Kkt,
) -> Result<(), Option<usize>> {
    let set = oracle.as_wrench_set().ok_or(None)?;
    let sum = set.magnitude().is_sum();
    let normal = set.magnitude().is_normal();
    kkt.g = [[0.0; 6]; 6];
    kkt.r1 = std::array::from_fn(|r| -d[r]);
    kkt.r2 = [0.0; 6];
    // h_W(u): the largest contact support value (sum magnitudes), or their sum (max magnitudes),
    // as `WrenchSet::support_value` forms it.
    let mut support = 0.0;
    for (i, c) in set.contacts().iter().enumerate() {
        let dual = c.dual_of(u);
        let group = ws.group[i];
        if group == usize::MAX {
            // Not in the active set: it only bounds the certificate.
            ws.maximizers[i] = [0.0; 4];
            let h = c.support(&dual, normal).0;
            ws.values[i] = h;
            support = if sum {
                f64::max(support, h)
            } else {
                support + h
            };
            continue;
        }
        // A contact below the maximum sits on the boundary h_i = 0 of its active region: there
        // the smooth piece that meets it (the rim's) is what the equation h_i(u) = 0 is about.
        let partial = target[group] == 0.0;
        let (h, f, alpha, region, z) = match c.curvature_form(&dual, normal, KINK, partial) {
            CurvatureForm::Smooth {
                h,
                f,
                alpha,
                region,
                z,
            } => (h, f, alpha, region, z),
            // A full contact of a max magnitude gone inactive (or onto its boundary) is named,
            // so that the caller can treat it as partial; so is an active contact of a sum
            // magnitude, which the caller may make idle.
            CurvatureForm::Inactive | CurvatureForm::Kink if !partial => {
                return Err(Some(i));
            }
            _ => return Err(None),
        };
        // The certificate never takes the extended rim piece (off its own region it can be
        // below the true h_i): a partial contact's exact value is the oracle's.
        let exact = if partial {
            c.support(&dual, normal).0
        } else {
            h
        };
        support = if sum {
            f64::max(support, exact)
        } else {
            support + exact
        };
        ws.maximizers[i] = f;
        ws.values[i] = h;
        // ∇h_i = G_i f, column by column of the contact map.
        let m = &c.map;
        let weight = mu[group];
        let column = &mut kkt.g[group];
        for r in 0..6 {
            let g = (m[(r, 0)] * f[0] + m[(r, 1)] * f[1]) + (m[(r, 2)] * f[2] + m[(r, 3)] * f[3]);
            column[r] += g;
            kkt.r1[r] += weight * g;
        }
        kkt.r2[group] += h;
        ws.forms[i] = (alpha, region, z);
    }
    oracle.note_support_value();
    for k in 0..groups {
        kkt.r2[k] -= target[k];
    }
    kkt.support = support;
    kkt.balance = norm6(&kkt.r1) / d.norm();
    kkt.residual = kkt.balance
        + kkt.r2[..groups]
            .iter()
            .fold(0.0, |a: f64, x| a.max(x.abs()));
    if !(kkt.residual.is_finite() && kkt.support > 0.0) {
        return Err(None);
    }
    kkt.merit = u.dot(d) / kkt.support;
    Ok(())
}

/// `A = Σ_k μ_k Σ_{i∈k} ∇²h_i(u)` into `kkt.a` from the curvatures the last [`evaluate`] kept
/// (only before a step: most evaluations end the polish or are backtracked from, and need none).
fn curvature(set: &crate::oracle::WrenchSet, mu: &Vector6<f64>, ws: &Workspace, kkt: &mut Kkt) {
    kkt.a = [0.0; 21];
    for ((c, &group), (alpha, region, z)) in set.contacts().iter().zip(&ws.group).zip(&ws.forms) {
        if group != usize::MAX {
            add_curvature(c, *alpha, *region, z, mu[group], &mut kkt.a);
        }
    }
}

/// One contact's term of [`curvature`], kept out of line: inlined into the loop it compiles to
/// about 60% more instructions (callgrind, `results/2026-12-17-newton`).
#[inline(never)]
fn add_curvature(
    c: &crate::oracle::ScaledContact,
    alpha: f64,
    region: Region,
    z: &[f64; 4],
    weight: f64,
    a: &mut [f64; 21],
) {
    c.add_wrench_curvature_packed(alpha, region, z, weight, a);
}

#[inline]
fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]) + (a[4] * b[4] + a[5] * b[5])
}

#[inline]
fn norm6(a: &[f64; 6]) -> f64 {
    dot6(a, a).sqrt()
}

/// One Newton step by the Schur complement of `A' = A + GGᵀ`. Adding `G` times the second block
/// row (`Gᵀδu = −r2`) to the first gives `A' δu + G δμ = −r1 − G r2 = b`; with `A' = LLᵀ`,
/// `W = L⁻¹G` and `y = L⁻¹b`, the multipliers solve `(WᵀW) δμ = Wᵀy + r2` and
/// `δu = L⁻ᵀ(y − W δμ)`: one 6×6 Cholesky factorization, forward substitutions for `b` and the
/// columns of `G`, one back substitution. Either factorization fails, and so does the step, when
/// the optimum is degenerate. The step is compiled once per group count (1 to 6), so that every
/// loop has constant bounds.
fn newton_step(kkt: &Kkt, groups: usize) -> Option<(Wrench, Vector6<f64>)> {
    match groups {
        1 => step_with::<1>(kkt),
        2 => step_with::<2>(kkt),
        3 => step_with::<3>(kkt),
        4 => step_with::<4>(kkt),
        5 => step_with::<5>(kkt),
        6 => step_with::<6>(kkt),
        _ => None,
    }
}

/// [`newton_step`] for `N` groups.
#[inline]
fn step_with<const N: usize>(kkt: &Kkt) -> Option<(Wrench, Vector6<f64>)> {
    // Only the first N columns of G are in use.
    let g = &kkt.g;
    let mut a = kkt.a;
    // A + Σ_k g_k g_kᵀ entry by entry, each entry's sum in a register (the same additions in the
    // same order as one rank-one update per group, so the same bits).
    let mut k = 0;
    for i in 0..6 {
        for j in 0..=i {
            let mut s = a[k];
            for gk in &g[..N] {
                s += gk[i] * gk[j];
            }
            a[k] = s;
            k += 1;
        }
    }
    let l = Cholesky6::factor_packed(&a)?;
    let mut y: [f64; 6] = std::array::from_fn(|r| -kkt.r1[r]);
    for (gk, r2) in g[..N].iter().zip(&kkt.r2) {
        for r in 0..6 {
            y[r] -= gk[r] * r2;
        }
    }
    l.forward(&mut y);
    let mut w = [[0.0; 6]; N];
    for (wk, gk) in w.iter_mut().zip(&g[..N]) {
        *wk = *gk;
        l.forward(wk);
    }
    // The Schur complement WᵀW = Gᵀ A'⁻¹ G over the multipliers in use.
    let mut schur = [[0.0; 6]; 6];
    let mut dmu = [0.0; 6];
    for k in 0..N {
        for j in 0..=k {
            schur[k][j] = dot6(&w[k], &w[j]);
        }
        dmu[k] = dot6(&w[k], &y) + kkt.r2[k];
    }
    Cholesky6::factor_leading(&schur, N)?.solve_leading(&mut dmu, N);
    let mut du = y;
    for (wk, dm) in w.iter().zip(&dmu) {
        for r in 0..6 {
            du[r] -= wk[r] * dm;
        }
    }
    l.backward(&mut du);
    // `x * 0` is 0 for a finite x and NaN otherwise: one branch for all twelve entries.
    let mut zero = 0.0;
    for x in du.iter().chain(&dmu[..N]) {
        zero += x * 0.0;
    }
    let finite = zero == 0.0;
    finite.then(|| (Wrench::from(du), Vector6::from(dmu)))
}

#[cfg(test)]
mod tests {
    use nalgebra::Matrix6;

    use super::*;

    /// The Schur-complement step solves the full saddle-point system `[A G; Gᵀ 0]`, with `A`
    /// singular along a direction (as homogeneity makes it), for every number of groups.
    #[test]
    fn the_newton_step_solves_the_kkt_system() {
        let m = Matrix6::from_fn(|r, c| ((r * 5 + c * 7) % 9) as f64 * 0.3 - 1.1);
        // A positive semidefinite A with a null direction n.
        let n = Vector6::new(0.3, -0.2, 0.5, 0.1, 0.7, -0.4).normalize();
        let p = Matrix6::identity() - n * n.transpose();
        let a = p * (m * m.transpose() + Matrix6::identity()) * p;
        for groups in 1..=6 {
            let mut kkt = Kkt::new();
            let mut k = 0;
            for i in 0..6 {
                for j in 0..=i {
                    kkt.a[k] = a[(i, j)];
                    k += 1;
                }
            }
            for k in 0..groups {
                kkt.g[k] = std::array::from_fn(|r| {
                    ((r * 3 + k * 11) % 7) as f64 * 0.25 - 0.6 + if r == k { 1.0 } else { 0.0 }
                });
            }
            kkt.r1 = [0.1, -0.3, 0.2, 0.05, -0.15, 0.4];
            kkt.r2 = [0.02, -0.01, 0.03, -0.04, 0.05, 0.01];
            let (du, dmu) = newton_step(&kkt, groups).expect("a nondegenerate system");
            let size = 6 + groups;
            let mut full = nalgebra::DMatrix::zeros(size, size);
            let mut rhs = nalgebra::DVector::zeros(size);
            for i in 0..6 {
                for j in 0..6 {
                    full[(i, j)] = a[(i, j)];
                }
                rhs[i] = -kkt.r1[i];
            }
            for k in 0..groups {
                for i in 0..6 {
                    full[(i, 6 + k)] = kkt.g[k][i];
                    full[(6 + k, i)] = kkt.g[k][i];
                }
                rhs[6 + k] = -kkt.r2[k];
            }
            let x = full.lu().solve(&rhs).expect("nonsingular");
            for i in 0..6 {
                assert!(
                    (du[i] - x[i]).abs() <= 1e-10 * x.amax(),
                    "{groups}: δu {du} vs {x}"
                );
            }
            for k in 0..groups {
                assert!(
                    (dmu[k] - x[6 + k]).abs() <= 1e-10 * x.amax(),
                    "{groups}: δμ"
                );
            }
        }
    }
}
