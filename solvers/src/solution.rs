//! One report for every solver: status, σ, certified bounds, forces, effort and time.
//!
//! Solvers never return an `Err` for an algorithmic outcome: "infeasible", "iteration limit" and
//! "numerical failure" are [`Status`]es, stored in the [`Solution`] with whatever the solver could
//! still certify (an infeasibility direction, the best bounds so far). Errors
//! ([`SolverError`]) are reserved for bad input and bad settings.

use std::fmt;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::model::{ContactForce, Wrench};
use crate::oracle::WrenchSet;

/// How a solve ended, and what it promises about σ* and the forces. The same promise from every
/// solver (docs/method.md §"What a status promises", the README's status table); "accuracy" is
/// [`Solution::accuracy`], the requested tolerance or the method's stated accuracy, and "within
/// the accuracy" for forces means an equilibrium residual and a cone violation relative to σ no
/// larger than it (what [`crate::verify()`] recomputes).
///
/// | status | σ | bounds | forces |
/// |---|---|---|---|
/// | `solved` | within the accuracy of σ*: `|σ − lower| ≤ accuracy · max(σ, lower)` | lower certified | balance d, in the cones, within the accuracy |
/// | `approximate` | σ of feasible forces, an upper bound, further from σ* than the accuracy | certified `lower ≤ σ* ≤ upper` | balance d, in the cones, within the accuracy |
/// | `relaxed` | the certified lower bound (σ = `lower_bound`), not the σ of any feasible forces | lower only | the relaxation's: balance d, **outside** the cones |
/// | `reduced-accuracy` | σ of forces feasible only to 1e-6 | as reported | usable, not to the accuracy |
/// | `infeasible` | none | none | none; `certificate` proves it |
/// | `iteration-limit`, `stalled` | the best so far, if any | as reported | the best so far, if any |
/// | `numerical-failure` | nothing to trust beyond `verify` | as reported | as reported |
///
/// `Solution::seal` holds every solver to the first row: a `solved` answer whose certified gap
/// is not within its accuracy is reported `approximate` (with both bounds) instead.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// σ is within the accuracy of σ*, as certified: a lower bound with `|σ − lower| ≤
    /// accuracy · max(σ, lower)`; the forces balance the wrench and lie in the cones to that
    /// accuracy.
    Solved,
    /// The forces are feasible (to the accuracy) and `lower_bound ≤ σ* ≤ upper_bound = σ` are
    /// both certified, but they are further apart than the accuracy: the linearized inner LP's
    /// usual answer. The relative gap says how far σ can be from σ*.
    Approximate,
    /// A relaxation's answer (the outer LP): σ is the certified *lower bound* on σ*
    /// (`sigma == lower_bound`), no upper bound is claimed, and the forces are the relaxation's —
    /// they balance the wrench but leave the true friction cones (`verify`'s cone violation says
    /// by how much). Never a σ below its own lower bound.
    Relaxed,
    /// An answer whose forces are usable (feasible to 1e-6) but whose certificates fall short of
    /// the accuracy (for the clarabel-backed methods: a residual or cone violation above it); σ
    /// and the bounds say how far.
    ReducedAccuracy,
    /// No forces in the friction cones balance the wrench; `certificate` holds a unit direction
    /// `u` (dual to grasp-unit wrenches) with `h_W(u) ≈ 0 < uᵀd`: no contact force has a
    /// positive component along it, and `closest_contact` names the contact that comes closest.
    Infeasible,
    /// The iteration limit was reached; the bounds and forces so far are reported.
    IterationLimit,
    /// Progress stopped short of the requested accuracy (typically a gap below what rounding
    /// allows); the certified bounds and forces so far are reported.
    Stalled,
    /// The method broke down numerically; nothing reported should be trusted beyond `verify`.
    NumericalFailure,
}

impl Status {
    /// Every status, in a fixed order.
    pub const ALL: [Status; 8] = [
        Status::Solved,
        Status::Approximate,
        Status::Relaxed,
        Status::ReducedAccuracy,
        Status::Infeasible,
        Status::IterationLimit,
        Status::Stalled,
        Status::NumericalFailure,
    ];

    /// Kebab-case name as in JSON output.
    pub fn name(self) -> &'static str {
        match self {
            Status::Solved => "solved",
            Status::Approximate => "approximate",
            Status::Relaxed => "relaxed",
            Status::ReducedAccuracy => "reduced-accuracy",
            Status::Infeasible => "infeasible",
            Status::IterationLimit => "iteration-limit",
            Status::Stalled => "stalled",
            Status::NumericalFailure => "numerical-failure",
        }
    }

    /// `solved` only: σ within the accuracy of σ*. What success rates count.
    pub fn is_solved(self) -> bool {
        self == Status::Solved
    }

    /// An answer with a σ and forces meant to be used or measured: `solved`, `approximate`,
    /// `relaxed` (a lower bound, forces outside the cones) or `reduced-accuracy`.
    pub fn has_answer(self) -> bool {
        matches!(
            self,
            Status::Solved | Status::Approximate | Status::Relaxed | Status::ReducedAccuracy
        )
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Errors in a solver's input or settings (not algorithmic outcomes: see [`Status`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// The wrench has a NaN or infinite component.
    #[error("the wrench must be 6 finite numbers, got {}", crate::solution::typed(.0))]
    InvalidWrench([f64; 6]),
    /// A finite wrench whose scale is outside `normalize::WRENCH_RANGE` for this grasp.
    #[error(
        "the wrench {} is out of range: its largest component in the grasp's scaled coordinates is about 1e{magnitude:.0}, and that times the grasp's size must be within 1e-280 … 1e280 too",
        crate::solution::typed(wrench)
    )]
    WrenchOutOfRange {
        /// The wrench as given.
        wrench: [f64; 6],
        /// log10 of its largest scaled component.
        magnitude: f64,
    },
    /// A setting is out of its range.
    #[error("invalid setting: {0}")]
    InvalidSettings(String),
    /// The backend refused the problem (for example clarabel's setup checks).
    #[error("backend error: {0}")]
    Backend(String),
    /// A warm-start basis does not fit this grasp or does not hold the wrench.
    #[error("invalid warm start: {0}")]
    InvalidWarmStart(String),
    /// The method needs a force-closure grasp (the hierarchy does) and this one is not: no
    /// force the contacts can apply has a positive component along `certificate` (dual to
    /// grasp-unit wrenches), when one was found.
    #[error("the grasp is not force closure{}", match certificate {
        Some(u) => format!(": no contact force has a positive component along u = {u:?}"),
        None => String::new(),
    })]
    NotForceClosure {
        /// A direction `u` with `h_W(u) ≈ 0`.
        certificate: Option<[f64; 6]>,
    },
}

/// The answer of one solve, in the grasp's units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Solution {
    /// How the solve ended.
    pub status: Status,
    /// σ of the returned forces as the solver computed it (`None` when it returned no forces).
    pub sigma: Option<f64>,
    /// A certified lower bound on σ* (`None` where the method certifies none).
    pub lower_bound: Option<f64>,
    /// A certified upper bound on σ* (`None` where the method certifies none).
    pub upper_bound: Option<f64>,
    /// Per-contact forces in input order (empty when none were found).
    pub contacts: Vec<ContactForce>,
    /// Iterations of the method (interior-point steps, pivots, facets visited...).
    pub iterations: usize,
    /// Support-oracle calls (0 for methods that do not use the oracle).
    pub oracle_calls: usize,
    /// Wall time of the solve (not of the preparation), in microseconds.
    pub time_us: f64,
    /// For `infeasible`: a wrench direction `u = (u_f, u_τ)` dual to grasp-unit wrenches
    /// (`uᵀw = u_f·f + u_τ·τ`, torques about the grasp file's origin), of unit Euclidean length,
    /// with `h_W(u) ≈ 0 < uᵀd`: no force the contacts can apply has a positive component along
    /// it, and the wrench has. `u_f` is dimensionless, `u_τ` per grasp length unit. Normalised in
    /// one place (`Solution::seal`), whichever solver found it.
    pub certificate: Option<[f64; 6]>,
    /// For `infeasible`: the contact that comes closest to pushing along the certificate.
    pub closest_contact: Option<ClosestContact>,
    /// The relative accuracy `solved` was judged against: the requested tolerance, or the
    /// method's stated accuracy (`100 τ` for the clarabel-backed methods).
    pub accuracy: Option<f64>,
    /// Facets of a precomputed polytope examined to locate the answer (0 for methods without one).
    pub facets_visited: usize,
    /// The certified relative gap of the located facet, before any refinement (methods with a
    /// precomputed polytope only).
    pub located_gap: Option<f64>,
}

impl Solution {
    /// An empty solution with the given status.
    pub fn with_status(status: Status) -> Solution {
        Solution {
            status,
            sigma: None,
            lower_bound: None,
            upper_bound: None,
            contacts: Vec::new(),
            iterations: 0,
            oracle_calls: 0,
            time_us: 0.0,
            certificate: None,
            closest_contact: None,
            accuracy: None,
            facets_visited: 0,
            located_gap: None,
        }
    }

    /// Resets every field to [`Solution::with_status`]'s, keeping the allocation of `contacts`.
    pub fn reset(&mut self, status: Status) {
        let mut contacts = std::mem::take(&mut self.contacts);
        contacts.clear();
        *self = Solution {
            contacts,
            ..Solution::with_status(status)
        };
    }

    /// The relative gap `upper/lower − 1` where both bounds are certified.
    pub fn relative_gap(&self) -> Option<f64> {
        match (self.lower_bound, self.upper_bound) {
            (Some(lo), Some(up)) if lo > 0.0 => Some(up / lo - 1.0),
            _ => None,
        }
    }

    /// The per-contact force components `[f1, f2, f3, f4]`.
    pub fn components(&self) -> Vec<[f64; 4]> {
        self.contacts.iter().map(ContactForce::components).collect()
    }

    /// The one check every method's answer passes on its way out (`normalize::Normalized::
    /// restore`), which holds every solver to what its [`Status`] promises:
    ///
    /// * a bound that is not finite certifies nothing and is dropped; σ or forces that are not
    ///   finite are no answer, and a status that promises an answer without a finite one becomes
    ///   `numerical-failure` (so `solved` with NaN or ∞ cannot be reported);
    /// * `solved` needs a certified lower bound within `accuracy` of σ
    ///   (`|σ − lower| ≤ accuracy · max(σ, lower)`); otherwise it is `approximate`, with σ as its
    ///   upper bound;
    /// * an infeasibility certificate is scaled to unit length (grasp units, `uᵀd > 0` kept) and
    ///   the contact closest to pushing along it is recorded.
    pub(crate) fn seal(&mut self, set: &WrenchSet, accuracy: f64) {
        self.accuracy = Some(accuracy);
        for bound in [&mut self.lower_bound, &mut self.upper_bound] {
            if bound.is_some_and(|x| !x.is_finite()) {
                *bound = None;
            }
        }
        let finite_forces = self
            .contacts
            .iter()
            .all(|c| c.components().iter().chain(&c.force).all(|x| x.is_finite()));
        if !finite_forces || self.sigma.is_some_and(|x| !x.is_finite()) {
            self.sigma = None;
            self.contacts.clear();
        }
        if self.status.has_answer() && (self.sigma.is_none() || self.contacts.is_empty()) {
            self.status = Status::NumericalFailure;
        }
        if self.status == Status::Solved {
            let sigma = self.sigma.unwrap_or(f64::NAN);
            let within = self
                .lower_bound
                .is_some_and(|lo| (sigma - lo).abs() <= accuracy * sigma.max(lo));
            if !within {
                self.status = Status::Approximate;
                self.upper_bound = self.upper_bound.or(self.sigma);
            }
        }
        self.closest_contact = None;
        if let Some(u) = self.certificate {
            match normalize_certificate(u) {
                Some(unit) => {
                    self.certificate = Some(unit);
                    self.closest_contact = closest_contact(set, &unit);
                }
                None => self.certificate = None,
            }
        }
    }

    pub(crate) fn set_time(&mut self, elapsed: Duration) {
        self.time_us = elapsed.as_secs_f64() * 1e6;
    }

    pub(crate) fn set_certificate(&mut self, u: &Wrench) {
        self.certificate = Some([u[0], u[1], u[2], u[3], u[4], u[5]]);
    }
}

/// The contact that comes closest to pushing along an infeasibility certificate `u`: the largest
/// reach `r_i(u)` over the contacts (see [`contact_reach`]). `reach ≤ 0` (to rounding) for every
/// contact is what makes `u` a certificate; the contacts at the largest reach are those whose
/// cones touch the separating hyperplane `uᵀw = 0`, the ones a change of grasp would start from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClosestContact {
    /// Its index in the grasp (input order).
    pub contact: usize,
    /// Its reach `r_i(u)` along the certificate (force units: `uᵀw` for a unit normal force).
    pub reach: f64,
}

/// Scales a direction to unit Euclidean length (`None` for zero or non-finite directions), the
/// one normalisation of infeasibility certificates ([`Solution::certificate`],
/// [`SolverError::NotForceClosure`]).
pub fn normalize_certificate(u: [f64; 6]) -> Option<[f64; 6]> {
    // Divide by the largest component first, so that the norm can neither overflow nor underflow.
    let big = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(big > 0.0 && big.is_finite()) {
        return None;
    }
    let v = u.map(|x| x / big);
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    Some(v.map(|x| x / norm))
}

/// Each contact's reach along a direction `u` dual to grasp-unit wrenches: `r_i(u) = max uᵀ(G_i
/// f)` over the forces `f` of contact `i`'s friction cone with unit normal force, `c₁ +
/// sqrt(μ²(c₂² + c₃²) + μ_s² c₄²)` with `c = G_iᵀu` (contact frame: normal, two tangents,
/// spin). It is positive exactly when the contact can push along `u`; the same sign for every
/// magnitude, since each contact's unit set is a slice of its cone.
pub fn contact_reach<'a>(set: &'a WrenchSet, u: &[f64; 6]) -> impl Iterator<Item = f64> + 'a {
    let scaled = set
        .grasp()
        .frame()
        .direction_from_grasp_units(&Wrench::from(*u));
    set.contacts().iter().map(move |c| {
        let k = c.dual_of(&scaled);
        k[0] + (c.mu * c.mu * (k[1] * k[1] + k[2] * k[2]) + c.mu_spin * c.mu_spin * k[3] * k[3])
            .sqrt()
    })
}

/// The contact with the largest [`contact_reach`] along `u` (the first of equals).
pub fn closest_contact(set: &WrenchSet, u: &[f64; 6]) -> Option<ClosestContact> {
    contact_reach(set, u).enumerate().fold(
        None,
        |best: Option<ClosestContact>, (i, r)| match best {
            Some(b) if b.reach >= r => Some(b),
            _ => Some(ClosestContact {
                contact: i,
                reach: r,
            }),
        },
    )
}

/// One row of a solve's convergence trace: the certified bounds after some iterations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceRow {
    /// Iterations so far (pivots and Newton steps).
    pub iteration: usize,
    /// Oracle calls so far.
    pub oracle_calls: usize,
    /// Best certified lower bound so far (0 while none).
    pub lower_bound: f64,
    /// Current certified upper bound (`None` while there are no feasible forces).
    pub upper_bound: Option<f64>,
    /// `upper/lower − 1` where both exist.
    pub gap: Option<f64>,
    /// Time since the start of the solve, µs.
    pub time_us: f64,
}

/// A wrench as the user typed it, for an error message: each number in the shortest form that
/// reads back to it.
pub(crate) fn typed(w: &[f64; 6]) -> String {
    let parts: Vec<String> = w.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", parts.join(", "))
}

/// Checks a wrench given by the caller.
pub(crate) fn check_wrench(w: &Wrench) -> Result<(), SolverError> {
    if w.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(SolverError::InvalidWrench([
            w[0], w[1], w[2], w[3], w[4], w[5],
        ]))
    }
}
