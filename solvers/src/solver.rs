//! The one interface every force-distribution method implements: prepare a grasp once (offline),
//! then solve for many wrenches (online).
//!
//! [`ForceDistributor`] is the static interface a controller embeds (no boxing, the prepared type
//! keeps its own workspace); [`SolverChoice`] names every method the project has and prepares any
//! of them behind `Box<dyn PreparedGrasp>`, which is what the workbench and the conformance tests
//! iterate over.

use std::fmt;
use std::str::FromStr;

use crate::lp::{LpInner, LpOuter, LpSettings};
use crate::model::{Grasp, Magnitude, Wrench};
use crate::oracle::WrenchSet;
use crate::ray_shooting::{RayShooting, RayShootingSettings};
use crate::socp::{Socp, SocpSettings};
use crate::solution::{Solution, SolverError};

/// A force-distribution method: turns a grasp into something that answers wrenches.
pub trait ForceDistributor {
    /// What preparation produces.
    type Prepared: PreparedGrasp;
    /// The method's command-line name.
    fn name(&self) -> &'static str;
    /// Offline work for one grasp and magnitude.
    fn prepare(&self, grasp: &Grasp, magnitude: Magnitude) -> Result<Self::Prepared, SolverError>;
}

/// A grasp prepared by some method: answers required resultant wrenches `w_res` in grasp units.
pub trait PreparedGrasp {
    /// The grasp and magnitude this was prepared for.
    fn wrench_set(&self) -> &WrenchSet;
    /// Minimum-σ forces balancing `wrench`. Infeasibility and limits are statuses, not errors.
    fn solve(&mut self, wrench: &Wrench) -> Result<Solution, SolverError>;
}

impl<P: PreparedGrasp + ?Sized> PreparedGrasp for Box<P> {
    fn wrench_set(&self) -> &WrenchSet {
        (**self).wrench_set()
    }
    fn solve(&mut self, wrench: &Wrench) -> Result<Solution, SolverError> {
        (**self).solve(wrench)
    }
}

/// The methods the project has, by command-line name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolverKind {
    /// The clarabel SOCP ([`crate::socp`]).
    Socp,
    /// Iterative ray shooting, cold start ([`crate::ray_shooting`]).
    RayShooting,
    /// The inner (conservative) linearized-cone LP ([`crate::lp`]).
    LpInner,
    /// The outer (relaxation) linearized-cone LP ([`crate::lp`]).
    LpOuter,
}

impl SolverKind {
    /// Every method, in the order they are documented.
    pub const ALL: [SolverKind; 4] = [
        SolverKind::Socp,
        SolverKind::RayShooting,
        SolverKind::LpInner,
        SolverKind::LpOuter,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Socp => "socp",
            SolverKind::RayShooting => "ray-shooting",
            SolverKind::LpInner => "lp-inner",
            SolverKind::LpOuter => "lp-outer",
        }
    }
}

impl fmt::Display for SolverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SolverKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SolverKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = SolverKind::ALL.iter().map(|k| k.name()).collect();
                format!(
                    "unknown solver '{s}' (expected one of: {})",
                    names.join(", ")
                )
            })
    }
}

/// Settings shared by the command line across methods; `None` keeps each method's default.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CommonSettings {
    /// The method's accuracy knob (clarabel's tolerances; the certified relative gap of
    /// oracle-based methods).
    pub tolerance: Option<f64>,
    /// Generators (inner) or facets (outer) per contact of the linearized-cone LPs.
    pub generators: Option<usize>,
    /// Iteration limit of iterative methods.
    pub max_iterations: Option<usize>,
}

/// A method with its settings, preparable behind a trait object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SolverChoice {
    /// The clarabel SOCP.
    Socp(SocpSettings),
    /// Iterative ray shooting.
    RayShooting(RayShootingSettings),
    /// The inner linearized-cone LP.
    LpInner(LpSettings),
    /// The outer linearized-cone LP.
    LpOuter(LpSettings),
}

impl SolverChoice {
    /// The method `kind` with defaults overridden by `common`.
    pub fn new(kind: SolverKind, common: &CommonSettings) -> SolverChoice {
        match kind {
            SolverKind::Socp => {
                let mut s = SocpSettings::default();
                if let Some(t) = common.tolerance {
                    s.tolerance = t;
                }
                SolverChoice::Socp(s)
            }
            SolverKind::RayShooting => {
                let mut s = RayShootingSettings::default();
                if let Some(t) = common.tolerance {
                    s.tolerance = t;
                }
                if let Some(n) = common.max_iterations {
                    s.max_iterations = n;
                }
                SolverChoice::RayShooting(s)
            }
            SolverKind::LpInner => SolverChoice::LpInner(lp_settings(common)),
            SolverKind::LpOuter => SolverChoice::LpOuter(lp_settings(common)),
        }
    }

    /// Which method this is.
    pub fn kind(&self) -> SolverKind {
        match self {
            SolverChoice::Socp(_) => SolverKind::Socp,
            SolverChoice::RayShooting(_) => SolverKind::RayShooting,
            SolverChoice::LpInner(_) => SolverKind::LpInner,
            SolverChoice::LpOuter(_) => SolverKind::LpOuter,
        }
    }

    /// Prepares `grasp` for this method.
    pub fn prepare(
        &self,
        grasp: &Grasp,
        magnitude: Magnitude,
    ) -> Result<Box<dyn PreparedGrasp>, SolverError> {
        Ok(match self {
            SolverChoice::Socp(s) => Box::new(Socp::new(*s).prepare(grasp, magnitude)?),
            SolverChoice::RayShooting(s) => {
                Box::new(RayShooting::new(*s).prepare(grasp, magnitude)?)
            }
            SolverChoice::LpInner(s) => Box::new(LpInner::new(*s).prepare(grasp, magnitude)?),
            SolverChoice::LpOuter(s) => Box::new(LpOuter::new(*s).prepare(grasp, magnitude)?),
        })
    }
}

/// The LP settings with defaults overridden by `common`.
fn lp_settings(common: &CommonSettings) -> LpSettings {
    let mut s = LpSettings::default();
    if let Some(t) = common.tolerance {
        s.tolerance = t;
    }
    if let Some(k) = common.generators {
        s.generators = k;
    }
    if let Some(n) = common.max_iterations {
        s.max_iterations = u32::try_from(n).unwrap_or(u32::MAX);
    }
    s
}
