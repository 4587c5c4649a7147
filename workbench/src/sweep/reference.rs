//! σ*, the reference every error column is measured against: the SOCP at tolerance 1e-10, an
//! answer independent of the oracle-based methods, cross-checked against the interval ray
//! shooting certifies at the same tolerance (docs/method.md §9).
//!
//! A SOCP σ outside that interval by more than the SOCP's own accuracy (1e-8 relative: its forces
//! leave the cones by about its tolerance, and `weighted-max` often ends at reduced accuracy) is
//! counted as a disagreement and kept; errors below ~1e-9 are below the reference's resolution.
//! `graspbench bench` and `graspbench sweep` both use it, so their error columns mean the same.

use grasp_solvers::{
    ForceDistributor, Grasp, Magnitude, PreparedGrasp, RayShooting, RayShootingSettings, Socp,
    SocpSettings, Status, Wrench,
};

/// Relative slack of the SOCP reference against the certified interval.
pub const REFERENCE_SLACK: f64 = 1e-8;

/// How the reference fared on one query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceOutcome {
    /// The SOCP solved and its σ lies in ray shooting's certified interval.
    Agrees,
    /// The SOCP solved, but its σ lies outside ray shooting's certified interval (kept as σ*).
    Disagrees,
    /// The SOCP did not solve: no σ* for this query.
    Failed,
}

impl ReferenceOutcome {
    /// The name written in result rows.
    pub fn name(self) -> &'static str {
        match self {
            ReferenceOutcome::Agrees => "ok",
            ReferenceOutcome::Disagrees => "disagrees",
            ReferenceOutcome::Failed => "failed",
        }
    }
}

/// The reference solvers prepared for one grasp and magnitude.
pub struct Reference {
    socp: Box<dyn PreparedGrasp>,
    bounds: Box<dyn PreparedGrasp>,
    /// Queries so far whose SOCP σ fell outside the certified interval.
    pub disagreements: usize,
}

impl Reference {
    /// Prepares the reference SOCP and the certifying ray shooting for `grasp`.
    pub fn prepare(grasp: &Grasp, magnitude: Magnitude) -> Result<Reference, String> {
        let socp = Socp::new(SocpSettings::reference())
            .prepare(grasp, magnitude)
            .map_err(|e| e.to_string())?;
        let bounds = RayShooting::new(RayShootingSettings {
            tolerance: SocpSettings::REFERENCE_TOLERANCE,
            ..Default::default()
        })
        .prepare(grasp, magnitude)
        .map_err(|e| e.to_string())?;
        Ok(Reference {
            socp: Box::new(socp),
            bounds: Box::new(bounds),
            disagreements: 0,
        })
    }

    /// σ* for `d` with how the cross-check went.
    pub fn judge(&mut self, d: &Wrench) -> Result<(Option<f64>, ReferenceOutcome), String> {
        let socp = self.socp.solve(d).map_err(|e| e.to_string())?;
        let certified = self.bounds.solve(d).map_err(|e| e.to_string())?;
        let sigma = match (socp.status, socp.sigma) {
            (Status::Solved | Status::Approximate | Status::ReducedAccuracy, Some(x)) => Some(x),
            _ => None,
        };
        let Some(x) = sigma else {
            return Ok((None, ReferenceOutcome::Failed));
        };
        if let (Some(lo), Some(up)) = (certified.lower_bound, certified.upper_bound)
            && (x < lo * (1.0 - REFERENCE_SLACK) || x > up * (1.0 + REFERENCE_SLACK))
        {
            self.disagreements += 1;
            return Ok((sigma, ReferenceOutcome::Disagrees));
        }
        Ok((sigma, ReferenceOutcome::Agrees))
    }
}
