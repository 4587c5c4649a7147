//! The grasp model: contacts, friction cones, force magnitudes and the wrench frame.
//!
//! A [`Grasp`] is a list of [`Contact`]s, each with a position `p`, an inward unit normal `n` (the
//! direction the finger pushes), a right-handed tangent frame `o`, `t = n × o`, a tangential
//! friction coefficient `μ ≥ 0` and a torsional coefficient `μ_s ≥ 0` (a length). A contact force
//! has four components `f = [f1 f2 f3 f4]`: the normal force, two tangential forces along `o` and
//! `t`, and the spin moment about `n` (seed paper, eqs. 1–2). It maps to the object wrench
//! `[force; torque]` through the 6×4 contact map
//!
//! ```text
//!     G_i = [ n_i        o_i        t_i        0   ]
//!           [ p_i×n_i    p_i×o_i    p_i×t_i    n_i ]
//! ```
//!
//! and it must lie in the friction cone `F_i = { f1 ≥ 0, sqrt((f2²+f3²)/μ² + f4²/μ_s²) ≤ f1 }`.
//! `μ_s = 0` is the hard finger (`f4 = 0`), `μ = 0` the frictionless contact (`f2 = f3 = 0`, and
//! then `μ_s` must be 0 too); the cone is read with those terms removed, never divided by zero.
//!
//! [`Magnitude`] names the four overall force magnitudes σ of the seed's eqs. (3)–(4).
//!
//! Accepted ranges. Every closed form downstream (the oracle's `1/sqrt(1+μ²)`, `μ²`, `μ_s/μ`, the
//! curvature's squares) is evaluated in plain `f64`; instead of rescaling each of them, the model
//! accepts only the inputs on which they cannot overflow, underflow or lose the cone to rounding,
//! with a one-line error naming the range otherwise: μ = 0 or `μ ∈` [`MU_RANGE`]; μ_s = 0 or
//! `μ_s/L ∈` [`MU_SPIN_RANGE`] (the torsional coefficient relative to the grasp's size `L`, the
//! quantity the solvers see); every coordinate at most [`COORDINATE_LIMIT`] in magnitude and a
//! size `L ≥` [`MIN_SIZE`] unless all contacts coincide. Physical coefficients are far inside
//! (μ ≈ 0.1 … 2, μ_s/L ≈ 1e-3 … 1e-1); `tests/extremes.rs` checks the oracle against brute force
//! and every method against ray shooting's certified interval at both ends of every range.
//!
//! [`WrenchFrame`] is the internal change of wrench coordinates every solver works in: torques are
//! taken about the contact centroid `c` and divided by a characteristic length `L` (the largest
//! contact distance from `c`), so that a wrench `[f; τ]` becomes `[f; (τ − c×f)/L]`. σ* does not
//! change under this linear map, but every geometric tolerance does: in these coordinates a
//! tolerance means the same whether the grasp file is in metres or millimetres. The spin moment is
//! scaled with the torques (`g4 = f4/L`, `μ_s' = μ_s/L`), so the scaled contact map is the same
//! formula on the scaled positions `(p − c)/L`.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Matrix3, SMatrix, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// A wrench `[fx, fy, fz, τx, τy, τz]` (force, then torque), or a direction in wrench space.
pub type Wrench = Vector6<f64>;

/// A wrench in the scaled coordinates of [`WrenchFrame`] (torques about the contact centroid,
/// divided by the grasp's size), as a plain array: what the hierarchy's locators and certificates
/// take. A caller's wrench becomes one through `WrenchSet::scale_wrench`.
pub type ScaledWrench = [f64; 6];

/// The 6×4 map from one contact's force components to the object wrench.
pub type ContactMap = SMatrix<f64, 6, 4>;

/// Accepted tangential friction coefficients: μ = 0 (frictionless) or μ in this range.
pub const MU_RANGE: std::ops::RangeInclusive<f64> = 1e-3..=1e3;

/// Accepted torsional friction coefficients relative to the grasp's size: μ_s = 0 (hard finger)
/// or `μ_s / L` in this range (`L` of [`WrenchFrame`]).
pub const MU_SPIN_RANGE: std::ops::RangeInclusive<f64> = 1e-4..=1e3;

/// Largest accepted magnitude of a position coordinate (grasp units): torques `p × f` of unit
/// forces stay far from overflow.
pub const COORDINATE_LIMIT: f64 = 1e150;

/// Smallest accepted grasp size `L` (grasp units) when the contacts do not all coincide: scaled
/// positions `(p − c)/L` and torques `τ/L` stay far from overflow.
pub const MIN_SIZE: f64 = 1e-150;

/// Errors in a grasp's definition. Each names the offending contact (0-based, as in the file's
/// `contacts` array) and field, so the message can point the user at the line to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspError {
    /// The grasp has no contacts at all.
    #[error("the grasp has no contacts")]
    NoContacts,
    /// A number that must be finite is NaN or infinite.
    #[error("contacts[{contact}].{field} is not finite")]
    NotFinite {
        /// Index of the contact.
        contact: usize,
        /// Name of the field.
        field: &'static str,
    },
    /// The normal is the zero vector (or too small to normalize).
    #[error("contacts[{contact}].normal is zero: a contact needs a non-zero inward normal")]
    ZeroNormal {
        /// Index of the contact.
        contact: usize,
    },
    /// The optional tangent is zero or parallel to the normal.
    #[error("contacts[{contact}].tangent is parallel to the normal (or zero)")]
    DegenerateTangent {
        /// Index of the contact.
        contact: usize,
    },
    /// A friction coefficient is negative.
    #[error("contacts[{contact}].{field} is negative ({value}); friction coefficients must be ≥ 0")]
    NegativeFriction {
        /// Index of the contact.
        contact: usize,
        /// `mu` or `mu_spin`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A friction coefficient or coordinate outside the accepted range (module docs).
    #[error("contacts[{contact}].{field} = {value:e} is outside the accepted range: {range}")]
    OutOfRange {
        /// Index of the contact.
        contact: usize,
        /// `mu`, `mu_spin` or `position`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range, in words.
        range: &'static str,
    },
    /// The contacts are closer together than [`MIN_SIZE`] without coinciding.
    #[error(
        "the grasp's size (largest contact distance from the centroid) is {size:e}, below the accepted {MIN_SIZE:e}: express the grasp in a smaller length unit"
    )]
    TooSmall {
        /// The size `L` computed.
        size: f64,
    },
    /// Spin friction without tangential friction is not a physical contact model.
    #[error(
        "contacts[{contact}] has mu_spin = {mu_spin} > 0 with mu = 0: spin friction needs tangential friction"
    )]
    SpinWithoutFriction {
        /// Index of the contact.
        contact: usize,
        /// The torsional coefficient given.
        mu_spin: f64,
    },
}

/// One of the four overall force magnitudes σ (seed eqs. 3–4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Magnitude {
    /// (3a, 4a): σ = Σ_i f_i1, the sum of normal forces.
    NormalSum,
    /// (3a, 4b): σ = max_i f_i1, the largest normal force.
    NormalMax,
    /// (3b, 4a): σ = Σ_i ‖f_i‖ with ‖f‖ = sqrt(f1² + f2² + f3² + μ² f4²/μ_s²).
    WeightedSum,
    /// (3b, 4b): σ = max_i ‖f_i‖ with the weighted norm of (3b).
    WeightedMax,
}

impl Magnitude {
    /// All four magnitudes, in the seed's order.
    pub const ALL: [Magnitude; 4] = [
        Magnitude::NormalSum,
        Magnitude::NormalMax,
        Magnitude::WeightedSum,
        Magnitude::WeightedMax,
    ];

    /// The command-line and file name (`normal-sum`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Magnitude::NormalSum => "normal-sum",
            Magnitude::NormalMax => "normal-max",
            Magnitude::WeightedSum => "weighted-sum",
            Magnitude::WeightedMax => "weighted-max",
        }
    }

    /// Whether the per-contact magnitude is the normal force (3a) rather than the weighted norm (3b).
    pub fn is_normal(self) -> bool {
        matches!(self, Magnitude::NormalSum | Magnitude::NormalMax)
    }

    /// Whether σ sums the contacts (4a) rather than taking their maximum (4b).
    pub fn is_sum(self) -> bool {
        matches!(self, Magnitude::NormalSum | Magnitude::WeightedSum)
    }
}

impl fmt::Display for Magnitude {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Magnitude {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Magnitude::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown magnitude '{s}' (expected normal-sum, normal-max, weighted-sum or weighted-max)"
                )
            })
    }
}

/// One point contact between a finger and the object.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    position: Vector3<f64>,
    normal: Vector3<f64>,
    tangent: Vector3<f64>,
    mu: f64,
    mu_spin: f64,
}

impl Contact {
    /// A contact at `position` pushing along `normal` (any finite non-zero vector; it is
    /// normalized), with tangential friction `mu` and torsional friction `mu_spin` (a length).
    /// The tangent frame is a fixed completion of the normal; the answer does not depend on it.
    ///
    /// `index` is only used to name the contact in error messages.
    pub fn new(
        index: usize,
        position: [f64; 3],
        normal: [f64; 3],
        mu: f64,
        mu_spin: f64,
    ) -> Result<Contact, GraspError> {
        Self::with_tangent(index, position, normal, None, mu, mu_spin)
    }

    /// As [`Contact::new`], with an explicit first tangent direction `o` (projected onto the plane
    /// orthogonal to the normal and normalized).
    pub fn with_tangent(
        index: usize,
        position: [f64; 3],
        normal: [f64; 3],
        tangent: Option<[f64; 3]>,
        mu: f64,
        mu_spin: f64,
    ) -> Result<Contact, GraspError> {
        let not_finite = |field| GraspError::NotFinite {
            contact: index,
            field,
        };
        if position.iter().any(|x| !x.is_finite()) {
            return Err(not_finite("position"));
        }
        if normal.iter().any(|x| !x.is_finite()) {
            return Err(not_finite("normal"));
        }
        if !mu.is_finite() {
            return Err(not_finite("mu"));
        }
        if !mu_spin.is_finite() {
            return Err(not_finite("mu_spin"));
        }
        if mu < 0.0 {
            return Err(GraspError::NegativeFriction {
                contact: index,
                field: "mu",
                value: mu,
            });
        }
        if mu_spin < 0.0 {
            return Err(GraspError::NegativeFriction {
                contact: index,
                field: "mu_spin",
                value: mu_spin,
            });
        }
        if mu == 0.0 && mu_spin > 0.0 {
            return Err(GraspError::SpinWithoutFriction {
                contact: index,
                mu_spin,
            });
        }
        if mu != 0.0 && !MU_RANGE.contains(&mu) {
            return Err(GraspError::OutOfRange {
                contact: index,
                field: "mu",
                value: mu,
                range: "0, or 1e-3 ≤ mu ≤ 1e3",
            });
        }
        if let Some(&value) = position.iter().find(|x| x.abs() > COORDINATE_LIMIT) {
            return Err(GraspError::OutOfRange {
                contact: index,
                field: "position",
                value,
                range: "|coordinate| ≤ 1e150",
            });
        }
        let n = Vector3::from(normal);
        // Divide by the largest component first: the norm of huge finite components overflows.
        let scale = n.amax();
        if scale == 0.0 {
            return Err(GraspError::ZeroNormal { contact: index });
        }
        let n = (n / scale).normalize();
        let o = match tangent {
            Some(tangent) => {
                if tangent.iter().any(|x| !x.is_finite()) {
                    return Err(not_finite("tangent"));
                }
                let t = Vector3::from(tangent);
                let scale = t.amax();
                if scale == 0.0 {
                    return Err(GraspError::DegenerateTangent { contact: index });
                }
                let t = t / scale;
                let projected = t - n * n.dot(&t);
                // Relative test: a tangent within ~1e-6 rad of the normal has no usable direction.
                if projected.norm() <= 1e-6 * t.norm() {
                    return Err(GraspError::DegenerateTangent { contact: index });
                }
                projected.normalize()
            }
            None => any_orthogonal(&n),
        };
        Ok(Contact {
            position: Vector3::from(position),
            normal: n,
            tangent: o,
            mu,
            mu_spin,
        })
    }

    /// Contact position `p` in the object frame.
    pub fn position(&self) -> Vector3<f64> {
        self.position
    }
    /// Inward unit normal `n`.
    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }
    /// First unit tangent `o`.
    pub fn tangent(&self) -> Vector3<f64> {
        self.tangent
    }
    /// Second unit tangent `t = n × o`.
    pub fn bitangent(&self) -> Vector3<f64> {
        self.normal.cross(&self.tangent)
    }
    /// Tangential friction coefficient μ.
    pub fn mu(&self) -> f64 {
        self.mu
    }
    /// Torsional friction coefficient μ_s (a length, in the grasp's units).
    pub fn mu_spin(&self) -> f64 {
        self.mu_spin
    }
    /// A hard finger transmits no spin moment (μ_s = 0).
    pub fn is_hard(&self) -> bool {
        self.mu_spin == 0.0
    }
    /// A frictionless contact transmits only a normal force (μ = 0).
    pub fn is_frictionless(&self) -> bool {
        self.mu == 0.0
    }

    /// The contact map `G_i` in the grasp's own units.
    pub fn map(&self) -> ContactMap {
        contact_map(&self.position, &self.normal, &self.tangent)
    }

    /// The object-frame force vector `f1 n + f2 o + f3 t` of force components `f`.
    pub fn force_vector(&self, f: &[f64; 4]) -> Vector3<f64> {
        self.normal * f[0] + self.tangent * f[1] + self.bitangent() * f[2]
    }
}

/// `G` for a contact at `p` with frame `n`, `o`, `t = n × o` (seed eq. 1).
pub(crate) fn contact_map(p: &Vector3<f64>, n: &Vector3<f64>, o: &Vector3<f64>) -> ContactMap {
    let t = n.cross(o);
    let mut g = ContactMap::zeros();
    for (k, axis) in [n, o, &t].into_iter().enumerate() {
        g.fixed_view_mut::<3, 1>(0, k).copy_from(axis);
        g.fixed_view_mut::<3, 1>(3, k).copy_from(&p.cross(axis));
    }
    g.fixed_view_mut::<3, 1>(3, 3).copy_from(n);
    g
}

/// A unit vector orthogonal to the unit vector `n`, chosen continuously away from the axis
/// closest to `n` so it is well conditioned.
fn any_orthogonal(n: &Vector3<f64>) -> Vector3<f64> {
    let a = n.abs();
    let helper = if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    };
    (helper - n * n.dot(&helper)).normalize()
}

/// The force one contact applies: its four components in the contact frame and, for convenience,
/// the resulting force vector in the object frame. Units are the grasp's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactForce {
    /// Force along the inward normal, `f1`.
    pub normal_force: f64,
    /// Tangential components `[f2, f3]` along `o` and `t`.
    pub tangential: [f64; 2],
    /// Spin moment about the normal, `f4`.
    pub spin: f64,
    /// `f1 n + f2 o + f3 t` in the object frame.
    pub force: [f64; 3],
}

impl ContactForce {
    /// The components `[f1, f2, f3, f4]`.
    pub fn components(&self) -> [f64; 4] {
        [
            self.normal_force,
            self.tangential[0],
            self.tangential[1],
            self.spin,
        ]
    }
}

/// A set of contacts on one object: the input every solver prepares once.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// Optional human-readable name (from the grasp file).
    pub name: Option<String>,
    /// The object's surface the contacts lie on, when the grasp file names it (for drawing; no
    /// solver reads it).
    pub shape: Option<crate::random::Shape>,
    contacts: Vec<Contact>,
    frame: WrenchFrame,
}

impl Grasp {
    /// A grasp from its contacts; at least one is required.
    pub fn new(contacts: Vec<Contact>) -> Result<Grasp, GraspError> {
        if contacts.is_empty() {
            return Err(GraspError::NoContacts);
        }
        let frame = WrenchFrame::for_contacts(&contacts);
        if frame.length < MIN_SIZE {
            return Err(GraspError::TooSmall { size: frame.length });
        }
        for (i, c) in contacts.iter().enumerate() {
            if c.mu_spin != 0.0 && !MU_SPIN_RANGE.contains(&(c.mu_spin / frame.length)) {
                return Err(GraspError::OutOfRange {
                    contact: i,
                    field: "mu_spin",
                    value: c.mu_spin,
                    range: "0, or 1e-4 ≤ mu_spin / size ≤ 1e3 (size: the largest contact distance from the centroid, 1 for a single point; a smaller mu_spin is a hard finger to rounding: give 0)",
                });
            }
        }
        Ok(Grasp {
            name: None,
            shape: None,
            contacts,
            frame,
        })
    }

    /// The contacts, in input order.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Number of contacts m.
    pub fn len(&self) -> usize {
        self.contacts.len()
    }

    /// Never true: a grasp has at least one contact.
    pub fn is_empty(&self) -> bool {
        self.contacts.is_empty()
    }

    /// The internal wrench coordinates solvers work in.
    pub fn frame(&self) -> &WrenchFrame {
        &self.frame
    }

    /// The resultant wrench `Σ G_i f_i` (grasp units) of per-contact force components.
    pub fn resultant(&self, forces: &[[f64; 4]]) -> Wrench {
        self.contacts
            .iter()
            .zip(forces)
            .map(|(c, f)| c.map() * nalgebra::Vector4::from(*f))
            .sum()
    }

    /// A [`ContactForce`] record for contact `i` from components `f` (grasp units).
    pub fn contact_force(&self, i: usize, f: [f64; 4]) -> ContactForce {
        let v = self.contacts[i].force_vector(&f);
        ContactForce {
            normal_force: f[0],
            tangential: [f[1], f[2]],
            spin: f[3],
            force: [v.x, v.y, v.z],
        }
    }
}

/// The change of wrench coordinates solvers work in (see the module docs):
/// `w_scaled = T w` with `T = [[I, 0], [−[c]×/L, I/L]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchFrame {
    /// Contact centroid `c`: torques are taken about it.
    pub centroid: Vector3<f64>,
    /// Characteristic length `L` (largest contact distance from `c`; 1 if all contacts coincide).
    pub length: f64,
}

impl WrenchFrame {
    fn for_contacts(contacts: &[Contact]) -> WrenchFrame {
        let centroid =
            contacts.iter().map(|c| c.position).sum::<Vector3<f64>>() / contacts.len() as f64;
        let length = contacts
            .iter()
            .map(|c| (c.position - centroid).norm())
            .fold(0.0, f64::max);
        // All contacts at one point: any length gives the same geometry; keep the file's unit.
        let length = if length > 0.0 && length.is_finite() {
            length
        } else {
            1.0
        };
        WrenchFrame { centroid, length }
    }

    /// Grasp-unit wrench → scaled wrench: `[f; (τ − c×f)/L]`.
    pub fn to_scaled(&self, w: &Wrench) -> Wrench {
        let f = w.fixed_rows::<3>(0).into_owned();
        let tau = w.fixed_rows::<3>(3).into_owned();
        let tau = (tau - self.centroid.cross(&f)) / self.length;
        Wrench::new(f.x, f.y, f.z, tau.x, tau.y, tau.z)
    }

    /// Scaled wrench → grasp units: `[f; L τ_s + c×f]`.
    pub fn to_grasp_units(&self, w: &Wrench) -> Wrench {
        let f = w.fixed_rows::<3>(0).into_owned();
        let tau = w.fixed_rows::<3>(3) * self.length + self.centroid.cross(&f);
        Wrench::new(f.x, f.y, f.z, tau.x, tau.y, tau.z)
    }

    /// A direction `u` dual to scaled wrenches, expressed dual to grasp-unit wrenches: `Tᵀ u`,
    /// so that `(Tᵀu)ᵀ w = uᵀ (T w)`.
    pub fn direction_to_grasp_units(&self, u: &Wrench) -> Wrench {
        let uf = u.fixed_rows::<3>(0).into_owned();
        let ut = u.fixed_rows::<3>(3) / self.length;
        // (−[c]× / L)ᵀ u_τ = [c]× u_τ / L = c × u_τ / L.
        let uf = uf + self.centroid.cross(&ut);
        Wrench::new(uf.x, uf.y, uf.z, ut.x, ut.y, ut.z)
    }

    /// The inverse of [`WrenchFrame::direction_to_grasp_units`]: a direction dual to grasp-unit
    /// wrenches, expressed dual to scaled wrenches (`T⁻ᵀ v`).
    pub fn direction_from_grasp_units(&self, v: &Wrench) -> Wrench {
        let vt = v.fixed_rows::<3>(3).into_owned();
        let uf = v.fixed_rows::<3>(0) - self.centroid.cross(&vt);
        let ut = vt * self.length;
        Wrench::new(uf.x, uf.y, uf.z, ut.x, ut.y, ut.z)
    }

    /// The matrix `T` itself (for tests and for code that transforms many wrenches).
    pub fn matrix(&self) -> nalgebra::Matrix6<f64> {
        let mut t = nalgebra::Matrix6::identity();
        let cx = Matrix3::new(
            0.0,
            -self.centroid.z,
            self.centroid.y,
            self.centroid.z,
            0.0,
            -self.centroid.x,
            -self.centroid.y,
            self.centroid.x,
            0.0,
        );
        t.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(-cx / self.length));
        t.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() / self.length));
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(p: [f64; 3], n: [f64; 3]) -> Contact {
        Contact::new(0, p, n, 0.5, 0.02).unwrap()
    }

    #[test]
    fn normal_is_normalized_and_frame_is_right_handed() {
        let c = contact([1.0, 2.0, 3.0], [0.0, 0.0, -7.0]);
        assert!((c.normal() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-15);
        let (n, o, t) = (c.normal(), c.tangent(), c.bitangent());
        assert!(n.dot(&o).abs() < 1e-15 && (o.norm() - 1.0).abs() < 1e-15);
        assert!((n.cross(&o) - t).norm() < 1e-15);
        assert!((o.cross(&t) - n).norm() < 1e-15);
    }

    #[test]
    fn explicit_tangent_is_projected() {
        let c = Contact::with_tangent(
            0,
            [0.0; 3],
            [0.0, 0.0, 1.0],
            Some([1.0, 0.0, 5.0]),
            0.5,
            0.0,
        )
        .unwrap();
        assert!((c.tangent() - Vector3::x()).norm() < 1e-15);
        let err = Contact::with_tangent(
            3,
            [0.0; 3],
            [0.0, 0.0, 1.0],
            Some([0.0, 0.0, 2.0]),
            0.5,
            0.0,
        )
        .unwrap_err();
        assert_eq!(err, GraspError::DegenerateTangent { contact: 3 });
    }

    #[test]
    fn invalid_contacts_are_rejected_with_their_field() {
        let e = Contact::new(2, [0.0; 3], [0.0, 0.0, 0.0], 0.5, 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "contacts[2].normal is zero: a contact needs a non-zero inward normal"
        );
        let e = Contact::new(1, [f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.0).unwrap_err();
        assert_eq!(
            e,
            GraspError::NotFinite {
                contact: 1,
                field: "position"
            }
        );
        let e = Contact::new(0, [0.0; 3], [1.0, 0.0, 0.0], -0.1, 0.0).unwrap_err();
        assert!(matches!(
            e,
            GraspError::NegativeFriction { field: "mu", .. }
        ));
        let e = Contact::new(0, [0.0; 3], [1.0, 0.0, 0.0], 0.0, 0.1).unwrap_err();
        assert!(matches!(e, GraspError::SpinWithoutFriction { .. }));
        // Huge but finite normals are fine.
        let c = Contact::new(0, [0.0; 3], [1e308, 1e308, 0.0], 0.5, 0.0).unwrap();
        assert!((c.normal().norm() - 1.0).abs() < 1e-15);
        assert_eq!(Grasp::new(vec![]).unwrap_err(), GraspError::NoContacts);
    }

    #[test]
    fn contact_map_matches_cross_products() {
        let c = contact([0.3, -1.0, 2.0], [1.0, 1.0, 0.0]);
        let f = [2.0, 0.3, -0.4, 0.05];
        let w = c.map() * nalgebra::Vector4::from(f);
        let force = c.force_vector(&f);
        let torque = c.position().cross(&force) + c.normal() * f[3];
        assert!((w.fixed_rows::<3>(0) - force).norm() < 1e-14);
        assert!((w.fixed_rows::<3>(3) - torque).norm() < 1e-14);
    }

    #[test]
    fn frame_round_trips_and_preserves_pairings() {
        let g = Grasp::new(vec![
            contact([10.0, 0.0, 5.0], [-1.0, 0.0, 0.0]),
            contact([12.0, 0.0, 5.0], [1.0, 0.0, 0.0]),
        ])
        .unwrap();
        let fr = g.frame();
        assert!((fr.length - 1.0).abs() < 1e-15);
        assert!((fr.centroid - Vector3::new(11.0, 0.0, 5.0)).norm() < 1e-15);
        let w = Wrench::new(1.0, -2.0, 0.5, 3.0, 0.1, -1.0);
        let u = Wrench::new(0.2, 0.7, -0.3, 1.0, 2.0, 0.4);
        assert!((fr.to_grasp_units(&fr.to_scaled(&w)) - w).norm() < 1e-13);
        assert!((fr.matrix() * w - fr.to_scaled(&w)).norm() < 1e-13);
        let lhs = fr.direction_to_grasp_units(&u).dot(&w);
        let rhs = u.dot(&fr.to_scaled(&w));
        assert!((lhs - rhs).abs() < 1e-12);
        let back = fr.direction_from_grasp_units(&fr.direction_to_grasp_units(&u));
        assert!((back - u).norm() < 1e-13);
    }
}
