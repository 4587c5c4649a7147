//! The registry of methods: every force-distribution method the project has, by command-line
//! name, with its settings, preparable behind `Box<dyn PreparedGrasp>`.
//!
//! This is the one module that imports every method (the methods import only the traits of
//! [`crate::solver`]), and the one place where a method's command-line name is written. The
//! workbench and the conformance test iterate over [`SolverKind::ALL`] and build methods through
//! [`SolverChoice::new`], so a method added here reaches the command line, the benchmark and the
//! tests without any other change.

use std::fmt;
use std::path::Path;
use std::str::FromStr;
use std::sync::Arc;

use serde::{Deserialize, Deserializer};

use crate::hierarchy::{
    Hierarchy, HierarchyMethod, HierarchyPrepared, HierarchySettings, StoreError,
};
use crate::lp::{LpInner, LpOuter, LpSettings};
use crate::model::{Grasp, Magnitude};
use crate::ray_shooting::{RayShooting, RayShootingSettings};
use crate::socp::{Socp, SocpSettings};
use crate::solution::SolverError;
use crate::solver::{ForceDistributor, PreparedGrasp};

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
    /// The polytope hierarchy, built in memory per grasp ([`crate::hierarchy`]).
    Hierarchy,
    /// Ray shooting as the seed paper's time had it, the baseline its speed claim was made
    /// against: the same engine with [`RayShootingSettings::paper`] (no dual smoothing, so one
    /// support point per pivot; no Newton polish).
    RayShootingPaper,
}

impl SolverKind {
    /// Every method, in the order they are documented.
    pub const ALL: [SolverKind; 6] = [
        SolverKind::Socp,
        SolverKind::RayShooting,
        SolverKind::LpInner,
        SolverKind::LpOuter,
        SolverKind::Hierarchy,
        SolverKind::RayShootingPaper,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Socp => "socp",
            SolverKind::RayShooting => "ray-shooting",
            SolverKind::LpInner => "lp-inner",
            SolverKind::LpOuter => "lp-outer",
            SolverKind::Hierarchy => "hierarchy",
            SolverKind::RayShootingPaper => "ray-shooting-paper",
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
    /// Iteration limit of iterative methods (pivots; interior-point iterations for clarabel).
    pub max_iterations: Option<usize>,
    /// Target worst certified facet gap of a precomputed polytope (the hierarchy's build).
    pub epsilon: Option<f64>,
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
    /// The polytope hierarchy.
    Hierarchy(HierarchySettings),
    /// Ray shooting of the paper's time: settings with the engine's later additions off
    /// ([`RayShootingSettings::is_paper`] holds; checked by `validate`).
    RayShootingPaper(RayShootingSettings),
}

impl SolverChoice {
    /// The method `kind` with its defaults overridden by `common`; a setting out of the method's
    /// range (for example an iteration limit clarabel cannot take) is an error, never clamped.
    pub fn new(kind: SolverKind, common: &CommonSettings) -> Result<SolverChoice, SolverError> {
        let choice = match kind {
            SolverKind::Socp => {
                let mut s = SocpSettings::default();
                if let Some(t) = common.tolerance {
                    s.tolerance = t;
                }
                if let Some(n) = common.max_iterations {
                    s.max_iterations = clarabel_iterations(n)?;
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
            SolverKind::RayShootingPaper => {
                let mut s = RayShootingSettings::paper();
                if let Some(t) = common.tolerance {
                    s.tolerance = t;
                }
                if let Some(n) = common.max_iterations {
                    s.max_iterations = n;
                }
                SolverChoice::RayShootingPaper(s)
            }
            SolverKind::LpInner => SolverChoice::LpInner(lp_settings(common)?),
            SolverKind::LpOuter => SolverChoice::LpOuter(lp_settings(common)?),
            SolverKind::Hierarchy => {
                let mut s = HierarchySettings::default();
                if let Some(t) = common.tolerance {
                    s.tolerance = t;
                }
                s.epsilon = common.epsilon;
                if let Some(n) = common.max_iterations {
                    s.max_iterations = n;
                }
                SolverChoice::Hierarchy(s)
            }
        };
        choice.validate()?;
        Ok(choice)
    }

    /// The method `kind` with its defaults overridden by `settings`: a table of the method's own
    /// settings in any serde format (a TOML table of a sweep file, a JSON object). The keys are the
    /// fields of the method's settings struct, whose `serde(default, deny_unknown_fields)` makes a
    /// missing key keep its default and an unknown key an error naming it; a value out of range
    /// is an error too. This is how the workbench builds any registered method, present or
    /// future, from a configuration file.
    pub fn with_settings<'de, D: Deserializer<'de>>(
        kind: SolverKind,
        settings: D,
    ) -> Result<SolverChoice, SolverError> {
        fn read<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
            kind: SolverKind,
            settings: D,
        ) -> Result<T, SolverError> {
            T::deserialize(settings)
                .map_err(|e| SolverError::InvalidSettings(format!("{kind} settings: {e}")))
        }
        let choice = match kind {
            SolverKind::Socp => SolverChoice::Socp(read(kind, settings)?),
            SolverKind::RayShooting => SolverChoice::RayShooting(read(kind, settings)?),
            SolverKind::LpInner => SolverChoice::LpInner(read(kind, settings)?),
            SolverKind::LpOuter => SolverChoice::LpOuter(read(kind, settings)?),
            SolverKind::Hierarchy => SolverChoice::Hierarchy(read(kind, settings)?),
            // Keys it lacks keep the paper's settings, not ray shooting's defaults.
            SolverKind::RayShootingPaper => {
                let given: serde_json::Value = read(kind, settings)?;
                let mut table =
                    SolverChoice::RayShootingPaper(RayShootingSettings::paper()).settings_json();
                if let (Some(table), Some(given)) = (table.as_object_mut(), given.as_object()) {
                    for (k, v) in given {
                        table.insert(k.clone(), v.clone());
                    }
                } else if !given.is_null() {
                    return Err(SolverError::InvalidSettings(format!(
                        "{kind} settings: expected a table, got {given}"
                    )));
                }
                SolverChoice::RayShootingPaper(read(kind, table)?)
            }
        };
        choice.validate()?;
        Ok(choice)
    }

    /// Every setting of this choice, defaults included, as a JSON object keyed as
    /// [`SolverChoice::with_settings`] reads it (so `with_settings(kind, settings_json())`
    /// rebuilds the same choice).
    pub fn settings_json(&self) -> serde_json::Value {
        let value = match self {
            SolverChoice::Socp(s) => serde_json::to_value(s),
            SolverChoice::RayShooting(s) | SolverChoice::RayShootingPaper(s) => {
                serde_json::to_value(s)
            }
            SolverChoice::LpInner(s) | SolverChoice::LpOuter(s) => serde_json::to_value(s),
            SolverChoice::Hierarchy(s) => serde_json::to_value(s),
        };
        value.expect("settings are plain numbers and flags")
    }

    /// Which method this is.
    pub fn kind(&self) -> SolverKind {
        match self {
            SolverChoice::Socp(_) => SolverKind::Socp,
            SolverChoice::RayShooting(_) => SolverKind::RayShooting,
            SolverChoice::LpInner(_) => SolverKind::LpInner,
            SolverChoice::LpOuter(_) => SolverKind::LpOuter,
            SolverChoice::Hierarchy(_) => SolverKind::Hierarchy,
            SolverChoice::RayShootingPaper(_) => SolverKind::RayShootingPaper,
        }
    }

    /// Checks the method's settings.
    pub fn validate(&self) -> Result<(), SolverError> {
        match self {
            SolverChoice::Socp(s) => s.validate(),
            SolverChoice::RayShooting(s) => s.validate(),
            SolverChoice::LpInner(s) | SolverChoice::LpOuter(s) => s.validate(),
            SolverChoice::Hierarchy(s) => s.validate(),
            SolverChoice::RayShootingPaper(s) => {
                s.validate()?;
                if !s.is_paper() {
                    return Err(SolverError::InvalidSettings(format!(
                        "{} keeps dual_smoothing 0 and newton_gap 0 (got {} and {}): use ray-shooting for the engine's later additions",
                        SolverKind::RayShootingPaper,
                        s.dual_smoothing,
                        s.newton_gap
                    )));
                }
                Ok(())
            }
        }
    }

    /// The same method warm-starting each solve from its previous answer (ray shooting from the
    /// last basis), or `None` for a method that cannot (clarabel has no warm start). Trajectory
    /// benchmarks and sweeps use it; every method declares it here.
    pub fn warm_started(&self) -> Option<SolverChoice> {
        match self {
            SolverChoice::RayShooting(s) => Some(SolverChoice::RayShooting(RayShootingSettings {
                warm_start: true,
                ..*s
            })),
            SolverChoice::RayShootingPaper(s) => {
                Some(SolverChoice::RayShootingPaper(RayShootingSettings {
                    warm_start: true,
                    ..*s
                }))
            }
            // The walk starts from the previous answer's facet.
            SolverChoice::Hierarchy(s) => Some(SolverChoice::Hierarchy(HierarchySettings {
                warm_start: true,
                ..*s
            })),
            SolverChoice::Socp(_) | SolverChoice::LpInner(_) | SolverChoice::LpOuter(_) => None,
        }
    }

    /// Whether each solve starts from the previous answer.
    pub fn is_warm_started(&self) -> bool {
        match self {
            SolverChoice::RayShooting(s) | SolverChoice::RayShootingPaper(s) => s.warm_start,
            SolverChoice::Hierarchy(s) => s.warm_start,
            SolverChoice::Socp(_) | SolverChoice::LpInner(_) | SolverChoice::LpOuter(_) => false,
        }
    }

    /// The same method recording the per-iteration trace of every solve (read back with
    /// [`PreparedGrasp::trace`]), or `None` for a method that records none.
    pub fn solve_traced(&self) -> Option<SolverChoice> {
        match self {
            SolverChoice::RayShooting(s) => Some(SolverChoice::RayShooting(RayShootingSettings {
                trace: true,
                ..*s
            })),
            SolverChoice::RayShootingPaper(s) => {
                Some(SolverChoice::RayShootingPaper(RayShootingSettings {
                    trace: true,
                    ..*s
                }))
            }
            SolverChoice::Hierarchy(s) => Some(SolverChoice::Hierarchy(HierarchySettings {
                trace_queries: true,
                ..*s
            })),
            SolverChoice::Socp(_) | SolverChoice::LpInner(_) | SolverChoice::LpOuter(_) => None,
        }
    }

    /// The same method recording a trace of its preparation (read back with
    /// [`SolverChoice::prepare_with_trace`]), or `None` for a method whose preparation records
    /// none (the hierarchy's build records its trace).
    pub fn preparation_traced(&self) -> Option<SolverChoice> {
        match self {
            SolverChoice::Hierarchy(s) => Some(SolverChoice::Hierarchy(HierarchySettings {
                trace_build: true,
                ..*s
            })),
            SolverChoice::Socp(_)
            | SolverChoice::RayShooting(_)
            | SolverChoice::RayShootingPaper(_)
            | SolverChoice::LpInner(_)
            | SolverChoice::LpOuter(_) => None,
        }
    }

    /// Prepares `grasp` like [`SolverChoice::prepare`], returning with it the method's trace of
    /// the preparation: one JSON object of named numbers per step (for a hierarchy build, per
    /// insertion), empty for methods that record none.
    pub fn prepare_with_trace(
        &self,
        grasp: &Grasp,
        magnitude: Magnitude,
    ) -> Result<(Box<dyn PreparedGrasp + Send>, Vec<serde_json::Value>), SolverError> {
        match self {
            SolverChoice::Hierarchy(s) => {
                let prepared = HierarchyMethod::new(*s).prepare(grasp, magnitude)?;
                let rows = prepared
                    .hierarchy()
                    .report()
                    .trace
                    .iter()
                    .map(|row| serde_json::to_value(row).expect("trace rows are numbers"))
                    .collect();
                Ok((Box::new(prepared), rows))
            }
            SolverChoice::Socp(_)
            | SolverChoice::RayShooting(_)
            | SolverChoice::RayShootingPaper(_)
            | SolverChoice::LpInner(_)
            | SolverChoice::LpOuter(_) => Ok((self.prepare(grasp, magnitude)?, Vec::new())),
        }
    }

    /// Prepares `grasp` for this method. The prepared grasp is `Send`: it can be moved to the
    /// worker thread that answers with it (one per thread; it is not shared).
    pub fn prepare(
        &self,
        grasp: &Grasp,
        magnitude: Magnitude,
    ) -> Result<Box<dyn PreparedGrasp + Send>, SolverError> {
        Ok(match self {
            SolverChoice::Socp(s) => Box::new(Socp::new(*s).prepare(grasp, magnitude)?),
            SolverChoice::RayShooting(s) | SolverChoice::RayShootingPaper(s) => {
                Box::new(RayShooting::new(*s).prepare(grasp, magnitude)?)
            }
            SolverChoice::LpInner(s) => Box::new(LpInner::new(*s).prepare(grasp, magnitude)?),
            SolverChoice::LpOuter(s) => Box::new(LpOuter::new(*s).prepare(grasp, magnitude)?),
            SolverChoice::Hierarchy(s) => {
                Box::new(HierarchyMethod::new(*s).prepare(grasp, magnitude)?)
            }
        })
    }
}

/// Why a saved preparation could not be used ([`SolverChoice::prepare_saved`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SavedPreparationError {
    /// The method prepares nothing that can be saved (only the hierarchy's build is).
    #[error("{0} has no saved preparation")]
    NotSaved(SolverKind),
    /// The file could not be read, or was made for another grasp or magnitude.
    #[error("{0}")]
    Load(#[from] StoreError),
    /// The method refused its settings.
    #[error("{0}")]
    Solver(#[from] SolverError),
}

impl SolverChoice {
    /// Whether this method's preparation can be saved and loaded (the hierarchy's build).
    pub fn has_saved_preparation(&self) -> bool {
        matches!(self, SolverChoice::Hierarchy(_))
    }

    /// Prepares `grasp` from a preparation saved at `path` (a hierarchy written by
    /// [`Hierarchy::save`](crate::Hierarchy::save)), checked against `grasp` and `magnitude` as
    /// it loads; the settings' query part applies.
    pub fn prepare_saved(
        &self,
        grasp: &Grasp,
        magnitude: Magnitude,
        path: &Path,
    ) -> Result<Box<dyn PreparedGrasp + Send>, SavedPreparationError> {
        match self {
            SolverChoice::Hierarchy(s) => {
                let hierarchy = Hierarchy::load(path, grasp, magnitude)?;
                Ok(Box::new(HierarchyPrepared::new(Arc::new(hierarchy), *s)?))
            }
            SolverChoice::Socp(_)
            | SolverChoice::RayShooting(_)
            | SolverChoice::RayShootingPaper(_)
            | SolverChoice::LpInner(_)
            | SolverChoice::LpOuter(_) => Err(SavedPreparationError::NotSaved(self.kind())),
        }
    }
}

/// clarabel counts iterations in a `u32`.
fn clarabel_iterations(n: usize) -> Result<u32, SolverError> {
    u32::try_from(n).map_err(|_| {
        SolverError::InvalidSettings(format!(
            "max_iterations {n} is beyond clarabel's limit of {}",
            u32::MAX
        ))
    })
}

/// The LP settings with defaults overridden by `common`.
fn lp_settings(common: &CommonSettings) -> Result<LpSettings, SolverError> {
    let mut s = LpSettings::default();
    if let Some(t) = common.tolerance {
        s.tolerance = t;
    }
    if let Some(k) = common.generators {
        s.generators = k;
    }
    if let Some(n) = common.max_iterations {
        s.max_iterations = clarabel_iterations(n)?;
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for kind in SolverKind::ALL {
            assert_eq!(kind.name().parse::<SolverKind>(), Ok(kind));
        }
        let err = "simplex".parse::<SolverKind>().unwrap_err();
        assert!(err.contains("unknown solver 'simplex'"), "{err}");
    }

    #[test]
    fn settings_tables_override_defaults_and_name_unknown_keys() {
        let table = serde_json::json!({"tolerance": 1e-3, "max_iterations": 50});
        let choice = SolverChoice::with_settings(SolverKind::RayShooting, &table).unwrap();
        let SolverChoice::RayShooting(s) = choice else {
            panic!("{choice:?}")
        };
        assert_eq!((s.tolerance, s.max_iterations), (1e-3, 50));
        assert_eq!(
            s.refactor_every,
            RayShootingSettings::default().refactor_every
        );
        let err =
            SolverChoice::with_settings(SolverKind::Socp, serde_json::json!({"tolerence": 1e-3}))
                .unwrap_err()
                .to_string();
        assert!(err.contains("unknown field `tolerence`"), "{err}");
        let err =
            SolverChoice::with_settings(SolverKind::LpInner, serde_json::json!({"generators": 2}))
                .unwrap_err()
                .to_string();
        assert!(err.contains("generators"), "{err}");
        // The full settings read back into the same choice, for every method.
        for kind in SolverKind::ALL {
            let choice = SolverChoice::new(kind, &CommonSettings::default()).unwrap();
            let again = SolverChoice::with_settings(kind, choice.settings_json()).unwrap();
            assert_eq!(again, choice, "{kind}");
        }
    }

    #[test]
    fn capabilities_switch_only_their_own_setting() {
        for kind in SolverKind::ALL {
            let choice = SolverChoice::new(kind, &CommonSettings::default()).unwrap();
            assert!(!choice.is_warm_started(), "{kind}");
            if let Some(warm) = choice.warm_started() {
                assert!(warm.is_warm_started(), "{kind}");
                assert_eq!(warm.kind(), kind);
                // Only the switch differs.
                let (mut a, b) = (choice.settings_json(), warm.settings_json());
                let differing: Vec<_> = b
                    .as_object()
                    .unwrap()
                    .iter()
                    .filter(|(k, v)| a[k.as_str()] != **v)
                    .map(|(k, _)| k.clone())
                    .collect();
                assert_eq!(differing.len(), 1, "{kind}: {differing:?}");
                a[differing[0].as_str()] = b[differing[0].as_str()].clone();
                assert_eq!(a, b);
            }
            if let Some(traced) = choice.solve_traced() {
                assert_eq!(traced.kind(), kind);
                assert!(!traced.is_warm_started());
            }
        }
        // Ray shooting warm-starts and traces; clarabel has no warm start.
        let rs = SolverChoice::new(SolverKind::RayShooting, &CommonSettings::default()).unwrap();
        assert!(rs.warm_started().is_some() && rs.solve_traced().is_some());
        let socp = SolverChoice::new(SolverKind::Socp, &CommonSettings::default()).unwrap();
        assert!(socp.warm_started().is_none());
    }

    #[test]
    fn paper_variant_is_ray_shooting_without_smoothing_or_polish() {
        let paper =
            SolverChoice::new(SolverKind::RayShootingPaper, &CommonSettings::default()).unwrap();
        let SolverChoice::RayShootingPaper(s) = paper else {
            panic!("{paper:?}")
        };
        let rs = RayShootingSettings::default();
        assert_eq!((s.dual_smoothing, s.newton_gap), (0.0, 0.0));
        assert!(rs.dual_smoothing > 0.0 && rs.newton_gap > 0.0);
        // Everything else is ray shooting's default.
        assert_eq!(
            RayShootingSettings {
                dual_smoothing: rs.dual_smoothing,
                newton_gap: rs.newton_gap,
                ..s
            },
            rs
        );
        // A table's missing keys keep the paper's settings, not ray shooting's defaults.
        let choice = SolverChoice::with_settings(
            SolverKind::RayShootingPaper,
            serde_json::json!({"tolerance": 1e-2}),
        )
        .unwrap();
        let SolverChoice::RayShootingPaper(t) = choice else {
            panic!("{choice:?}")
        };
        assert_eq!(
            (t.tolerance, t.dual_smoothing, t.newton_gap),
            (1e-2, 0.0, 0.0)
        );
        assert_eq!(choice.kind(), SolverKind::RayShootingPaper);
        // Turning an addition back on is an error naming it.
        let err = SolverChoice::with_settings(
            SolverKind::RayShootingPaper,
            serde_json::json!({"dual_smoothing": 0.4}),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("dual_smoothing"), "{err}");
    }

    #[test]
    fn out_of_range_iteration_limit_is_an_error_not_a_clamp() {
        let common = CommonSettings {
            max_iterations: Some(u32::MAX as usize + 1),
            ..Default::default()
        };
        for kind in [SolverKind::Socp, SolverKind::LpInner, SolverKind::LpOuter] {
            let err = SolverChoice::new(kind, &common).unwrap_err().to_string();
            assert!(err.contains("beyond clarabel's limit"), "{kind}: {err}");
        }
        // Ray shooting counts pivots in a usize: any positive limit is fine.
        assert!(SolverChoice::new(SolverKind::RayShooting, &common).is_ok());
        let zero = CommonSettings {
            max_iterations: Some(0),
            ..Default::default()
        };
        for kind in SolverKind::ALL {
            assert!(SolverChoice::new(kind, &zero).is_err(), "{kind}");
        }
    }
}
