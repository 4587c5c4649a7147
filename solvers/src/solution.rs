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

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Optimal to the method's stated accuracy, as checked from its certificates; the forces are
    /// feasible up to that accuracy.
    Solved,
    /// An answer whose certificates fall short of the stated accuracy (for the clarabel-backed
    /// methods: σ and the certified lower bound further apart than the accuracy, forces still
    /// usable); σ and the bounds say how far.
    ReducedAccuracy,
    /// No forces in the friction cones balance the wrench; `certificate` holds a direction `u`
    /// with `h_W(u) ≈ 0 < uᵀd`, on the scale of [`DualBound`](crate::DualBound).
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
    /// Kebab-case name as in JSON output.
    pub fn name(self) -> &'static str {
        match self {
            Status::Solved => "solved",
            Status::ReducedAccuracy => "reduced-accuracy",
            Status::Infeasible => "infeasible",
            Status::IterationLimit => "iteration-limit",
            Status::Stalled => "stalled",
            Status::NumericalFailure => "numerical-failure",
        }
    }

    /// Solved, at full or reduced accuracy.
    pub fn is_solved(self) -> bool {
        matches!(self, Status::Solved | Status::ReducedAccuracy)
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
    /// For `infeasible`: a wrench direction `u` (dual to grasp-unit wrenches) with
    /// `h_W(u) ≈ 0 < uᵀd`.
    pub certificate: Option<[f64; 6]>,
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
    /// restore`): a bound that is not finite certifies nothing and is dropped; σ or forces that
    /// are not finite are no answer, and a `solved` (or reduced-accuracy) status without a
    /// finite answer becomes `numerical-failure`. So `solved` with NaN or ∞ cannot be reported.
    pub(crate) fn seal(&mut self) {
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
        if self.status.is_solved() && (self.sigma.is_none() || self.contacts.is_empty()) {
            self.status = Status::NumericalFailure;
        }
    }

    pub(crate) fn set_time(&mut self, elapsed: Duration) {
        self.time_us = elapsed.as_secs_f64() * 1e6;
    }

    pub(crate) fn set_certificate(&mut self, u: &Wrench) {
        self.certificate = Some([u[0], u[1], u[2], u[3], u[4], u[5]]);
    }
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
