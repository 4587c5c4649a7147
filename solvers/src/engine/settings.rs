//! The engine's settings: what [`shoot`](super::shoot) reads, and nothing a method adds on top
//! (a prepared solver's warm-start or trace switches are its own). Methods hold their settings
//! flat and give these through a method of their own
//! ([`RayShootingSettings::engine`](crate::ray_shooting::RayShootingSettings::engine)), as the
//! LPs give clarabel's.

use crate::solution::SolverError;

/// How [`shoot`](super::shoot) runs: tolerance, limits, numerics, pricing and the Newton polish.
/// `Default` is the home of ray shooting's defaults as well.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineSettings {
    /// Certified relative gap `σ_up/σ_lo − 1` at which to stop.
    pub tolerance: f64,
    /// Iteration limit: primal and dual pivots and Newton steps together.
    pub max_iterations: usize,
    /// Refactorize `B⁻¹` from `B` after this many rank-one updates.
    pub refactor_every: usize,
    /// Initial cost of an artificial column in the cold start (per unit of scaled wrench).
    pub big_m: f64,
    /// Dual smoothing weight α ∈ [0, 1): price at `α π_best + (1 − α) u`, where `π_best` is the
    /// dual point of the best lower bound so far (Wentges, "Weighted Dantzig–Wolfe
    /// decomposition", 1997). 0 prices at the basis normal `u` alone.
    pub dual_smoothing: f64,
    /// Try the Newton polish of the dual once the certified gap is below this (0 disables it).
    pub newton_gap: f64,
    /// Newton steps per polish.
    pub newton_steps: usize,
    /// Polish solves that start from a given basis too.
    pub newton_warm: bool,
}

impl Default for EngineSettings {
    fn default() -> Self {
        EngineSettings {
            tolerance: 1e-6,
            max_iterations: 1000,
            refactor_every: 24,
            big_m: 1e4,
            dual_smoothing: 0.4,
            newton_gap: 3e-2,
            newton_steps: 8,
            newton_warm: false,
        }
    }
}

impl EngineSettings {
    /// Checks the ranges; the message names the field (a method prefixes its own name).
    pub fn validate(&self) -> Result<(), SolverError> {
        let bad = |m: String| Err(SolverError::InvalidSettings(m));
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return bad(format!(
                "tolerance must be positive, got {}",
                self.tolerance
            ));
        }
        if self.max_iterations == 0 {
            return bad("max_iterations must be positive".into());
        }
        if self.refactor_every == 0 {
            return bad("refactor_every must be positive".into());
        }
        if !(0.0..1.0).contains(&self.dual_smoothing) {
            return bad(format!(
                "dual_smoothing must be in [0, 1), got {}",
                self.dual_smoothing
            ));
        }
        if !(self.big_m > 1.0 && self.big_m.is_finite()) {
            return bad(format!("big_m must be > 1, got {}", self.big_m));
        }
        Ok(())
    }
}
