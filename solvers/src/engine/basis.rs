//! A simplex basis: six points of a wrench set with the forces that produce them — the state a
//! warm start resumes from, and what a stored polytope facet is.
//!
//! A basis is opaque. The engine builds one from its own pivots, [`Basis::from_points`] builds one
//! from support points, and deserialization reads one from a file; none of them is trusted. Before
//! a basis is used it is checked against the oracle it is used with ([`Basis::check`]): the
//! fingerprint must be that oracle's (a basis of another grasp or magnitude is refused), and every
//! column must be a point of the set — its forces produce its wrench, lie in every cone and have
//! σ ≤ 1 — to [`POINT_TOLERANCE`] relative to the point's own scale. A basis whose columns pass is
//! safe to start from whatever else is wrong with it: the engine's answers are non-negative
//! combinations of the columns' forces, so they balance the wrench and stay in the cones, and the
//! bounds it reports are recomputed from those forces.

use nalgebra::Matrix6;
use serde::{Deserialize, Serialize};

use crate::model::Wrench;
use crate::oracle::{SupportOracle, SupportPoint};
use crate::solution::SolverError;

/// Relative tolerance of a point check: the equilibrium residual of a column's forces against
/// its wrench, relative to the larger of the wrench's norm and the forces' σ; the excess of σ
/// over 1; and the cone violation relative to σ. Points the oracle produces pass with room to
/// spare (their errors are rounding, ~1e-16); a point altered by more than this does not.
pub const POINT_TOLERANCE: f64 = 1e-10;

/// Six points of a wrench set (scaled coordinates) with their per-contact forces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BasisData", into = "BasisData")]
pub struct Basis {
    wrenches: Matrix6<f64>,
    /// Column j's per-contact forces are `forces[j*m .. (j+1)*m]` (scaled spin).
    forces: Vec<[f64; 4]>,
    fingerprint: u64,
}

impl Basis {
    /// A basis from six points of `oracle`'s set, checked (see [`Basis::check`]).
    pub fn from_points<O: SupportOracle + ?Sized>(
        oracle: &O,
        points: &[SupportPoint],
    ) -> Result<Basis, SolverError> {
        if points.len() != 6 {
            return Err(SolverError::InvalidWarmStart(format!(
                "a basis needs 6 points, got {}",
                points.len()
            )));
        }
        let m = oracle.contact_count();
        let mut wrenches = Matrix6::zeros();
        let mut forces = Vec::with_capacity(6 * m);
        for (j, p) in points.iter().enumerate() {
            if p.forces.len() != m {
                return Err(SolverError::InvalidWarmStart(format!(
                    "point {j} carries forces for {} contacts, the set has {m}",
                    p.forces.len()
                )));
            }
            wrenches.set_column(j, &p.wrench);
            forces.extend_from_slice(&p.forces);
        }
        let basis = Basis {
            wrenches,
            forces,
            fingerprint: oracle.fingerprint(),
        };
        basis.check(oracle)?;
        Ok(basis)
    }

    /// A basis from raw columns, forces and fingerprint, as the engine keeps them. Unchecked:
    /// [`Basis::check`] runs when it is used.
    pub(crate) fn from_parts(
        wrenches: Matrix6<f64>,
        forces: Vec<[f64; 4]>,
        fingerprint: u64,
    ) -> Basis {
        Basis {
            wrenches,
            forces,
            fingerprint,
        }
    }

    /// Contacts per point.
    pub fn contact_count(&self) -> usize {
        self.forces.len() / 6
    }

    /// The fingerprint of the set the basis was made for.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// The six points as columns (scaled coordinates).
    pub fn wrenches(&self) -> &Matrix6<f64> {
        &self.wrenches
    }

    /// The per-contact forces of column `j` (scaled spin).
    pub fn forces(&self, j: usize) -> &[[f64; 4]] {
        let m = self.contact_count();
        &self.forces[j * m..(j + 1) * m]
    }

    pub(crate) fn all_forces(&self) -> &[[f64; 4]] {
        &self.forces
    }

    /// Checks that the basis belongs to `oracle`'s set and that every column is a point of it.
    pub fn check<O: SupportOracle + ?Sized>(&self, oracle: &O) -> Result<(), SolverError> {
        if self.fingerprint != oracle.fingerprint() {
            return Err(SolverError::InvalidWarmStart(format!(
                "the basis was made for another grasp or magnitude (fingerprint {:016x}, this set \
                 has {:016x})",
                self.fingerprint,
                oracle.fingerprint()
            )));
        }
        if self.forces.len() != 6 * oracle.contact_count() {
            return Err(SolverError::InvalidWarmStart(format!(
                "the basis carries forces for {} contacts, the set has {}",
                self.contact_count(),
                oracle.contact_count()
            )));
        }
        for j in 0..6 {
            let w: Wrench = self.wrenches.column(j).into_owned();
            check_point(oracle, &w, self.forces(j))
                .map_err(|why| SolverError::InvalidWarmStart(format!("column {j}: {why}")))?;
        }
        Ok(())
    }
}

/// Whether `forces` make `wrench` a point of `oracle`'s set, to [`POINT_TOLERANCE`]; the defect
/// otherwise.
pub(crate) fn check_point<O: SupportOracle + ?Sized>(
    oracle: &O,
    wrench: &Wrench,
    forces: &[[f64; 4]],
) -> Result<(), String> {
    if forces.len() != oracle.contact_count() {
        return Err(format!(
            "forces for {} contacts, the set has {}",
            forces.len(),
            oracle.contact_count()
        ));
    }
    if wrench
        .iter()
        .chain(forces.iter().flatten())
        .any(|x| !x.is_finite())
    {
        return Err("non-finite entries".into());
    }
    let sigma = oracle.sigma(forces);
    let residual = (oracle.resultant(forces) - wrench).norm();
    let scale = wrench.norm().max(sigma);
    if !(residual <= POINT_TOLERANCE * scale) {
        return Err(format!(
            "its forces do not produce its wrench (residual {residual:.3e} against a scale of \
             {scale:.3e})"
        ));
    }
    if !(sigma <= 1.0 + POINT_TOLERANCE) {
        return Err(format!(
            "its forces have σ = {sigma} > 1: not a point of the set"
        ));
    }
    let violation = oracle.cone_violation(forces);
    if !(violation <= POINT_TOLERANCE * sigma) {
        return Err(format!(
            "its forces leave a friction cone by {violation:.3e} (σ = {sigma:.3e})"
        ));
    }
    Ok(())
}

/// The serialized form: checked for shape on reading, for membership when used.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BasisData {
    fingerprint: u64,
    columns: [[f64; 6]; 6],
    forces: Vec<[f64; 4]>,
}

impl From<Basis> for BasisData {
    fn from(b: Basis) -> BasisData {
        BasisData {
            fingerprint: b.fingerprint,
            columns: std::array::from_fn(|j| std::array::from_fn(|r| b.wrenches[(r, j)])),
            forces: b.forces,
        }
    }
}

impl TryFrom<BasisData> for Basis {
    type Error = String;
    fn try_from(data: BasisData) -> Result<Basis, String> {
        if data.forces.is_empty() || data.forces.len() % 6 != 0 {
            return Err(format!(
                "a basis carries 6 × (contacts) forces, got {}",
                data.forces.len()
            ));
        }
        Ok(Basis {
            wrenches: Matrix6::from_fn(|r, j| data.columns[j][r]),
            forces: data.forces,
            fingerprint: data.fingerprint,
        })
    }
}
