//! The support oracle of the grasp wrench set `W`, in closed form.
//!
//! `W` is the set of wrenches the grasp can apply with overall magnitude σ ≤ 1 (docs/method.md §2).
//! With `K_i = { f ∈ F_i : ‖f_i‖ ≤ 1 }` the unit force set of contact i,
//!
//! ```text
//!     (4a) sum:  W = conv( ∪_i G_i K_i )          h_W(u) = max_i h_{K_i}(G_iᵀu)
//!     (4b) max:  W = G_1 K_1 ⊕ … ⊕ G_m K_m        h_W(u) = Σ_i h_{K_i}(G_iᵀu)
//! ```
//!
//! and each `h_{K_i}` has a closed form (docs/method.md §3). With `c = G_iᵀu`:
//!
//! * (3a) `ρ = sqrt(μ²(c2² + c3²) + μ_s² c4²)`, `h = max(0, c1 + ρ)`, maximizer
//!   `f = [1, μ²c2/ρ, μ²c3/ρ, μ_s²c4/ρ]` on the cap `f1 = 1` (or `f = 0` when `h = 0`).
//! * (3b) with `x = (f1, f2, f3, μ f4/μ_s)` the set is the circular cone `‖x₂₃₄‖ ≤ μ x1` cut by the
//!   unit ball; with `a = c1`, `c' = (c2, c3, c4 μ_s/μ)`, `b = ‖c'‖`: inside the cone (`b ≤ μa`)
//!   `h = sqrt(a² + b²)`; in the polar cone (`a + μb ≤ 0`) `h = 0`; otherwise on the rim
//!   `h = (a + μb)/sqrt(1 + μ²)`.
//!
//! A [`SupportPoint`] keeps the contact forces that produce it (σ ≤ 1): a non-negative combination
//! `Σ λ_j s_j = d` of support points is balanced exactly by `Σ λ_j f^(j)`, with σ ≤ Σ λ_j. That is
//! how every oracle-based solver recovers forces.
//!
//! Everything here is in the scaled wrench coordinates of [`WrenchFrame`](crate::WrenchFrame):
//! positions `(p − c)/L`, spin components `g4 = f4/L`, `μ_s' = μ_s/L`. One call costs O(m) and
//! does not allocate.

use nalgebra::{Matrix4, Matrix6, Vector4};

use crate::model::{ContactForce, ContactMap, Grasp, Magnitude, Wrench, contact_map};

/// A compact convex set in wrench space holding the origin, known through its support function,
/// whose points carry the per-contact forces that produce them.
///
/// This is the one interface the oracle-based methods (ray shooting, the polytope hierarchy) are
/// written against, as parry's GJK and ray casts are written against any support map. A point of
/// the set is a wrench `w` with forces `f` such that `resultant(f) = w`, `f` inside every cone
/// (`cone_violation(f) = 0`) and `sigma(f) ≤ 1`: those three methods are how a solver checks a
/// point — a warm-start basis, a stored hierarchy vertex, its own answer — without trusting
/// whoever produced it. [`WrenchSet`] is the grasp wrench set; [`crate::polytope::Polytope`] is an
/// explicit polytope, `conv(0, p_1 … p_n)`.
pub trait SupportOracle {
    /// Number of contacts whose forces a point carries.
    fn contact_count(&self) -> usize;
    /// `h(u) = max_{w ∈ W} uᵀw` (≥ 0, since the set holds the origin).
    fn support_value(&self, direction: &Wrench) -> f64;
    /// The maximizer of `uᵀw` with the contact forces that produce it, written into `out`
    /// (which must come from [`SupportPoint::new`] with this oracle's contact count).
    fn support(&self, direction: &Wrench, out: &mut SupportPoint);
    /// The wrench `Σ_i G_i f_i` that per-contact forces produce.
    fn resultant(&self, forces: &[[f64; 4]]) -> Wrench;
    /// The overall magnitude σ of per-contact forces (the set is their σ ≤ 1 image).
    fn sigma(&self, forces: &[[f64; 4]]) -> f64;
    /// The worst cone violation of per-contact forces, in magnitude units (0 when every force is
    /// inside its cone).
    fn cone_violation(&self, forces: &[[f64; 4]]) -> f64;
    /// A 64-bit fingerprint of the set's definition (its grasp, bit for bit, and its magnitude):
    /// points, bases and saved structures carry it so that one made for another set is refused.
    fn fingerprint(&self) -> u64;
    /// The closed-form contact structure behind the set, when there is one: what second-order
    /// methods (the Newton polish) need beyond support points. Sets known only through their
    /// support function return `None` (parry's `Shape::as_support_map` pattern).
    fn as_wrench_set(&self) -> Option<&WrenchSet> {
        None
    }
    /// Records one support value computed outside [`SupportOracle::support_value`] from the set
    /// [`SupportOracle::as_wrench_set`] gives (the Newton polish's fused evaluation), so that a
    /// counting wrapper counts it as the call it replaces. Does nothing by default.
    fn note_support_value(&self) {}
}

/// FNV-1a over 64-bit words: the fingerprint of a set's definition. Not a cryptographic hash: it
/// guards against mistakes (a basis or file for another grasp), not against forgery, which the
/// checks of every point against the oracle do.
pub(crate) fn fnv1a(words: impl IntoIterator<Item = u64>) -> u64 {
    fnv1a_bytes(words.into_iter().flat_map(u64::to_le_bytes))
}

/// One contact's definition as 64-bit words (position, normal, tangent, μ, μ_s): what the wrench
/// set's fingerprint and a saved hierarchy's grasp fingerprints hash.
pub(crate) fn contact_words(c: &crate::model::Contact) -> [u64; 11] {
    let (p, n, o) = (c.position(), c.normal(), c.tangent());
    [
        p.x,
        p.y,
        p.z,
        n.x,
        n.y,
        n.z,
        o.x,
        o.y,
        o.z,
        c.mu(),
        c.mu_spin(),
    ]
    .map(f64::to_bits)
}

/// FNV-1a, 64 bits, over bytes (a set's fingerprint hashes its definition's 64-bit words as
/// their little-endian bytes): also the workbench's fingerprint of a dataset file. Identity, not
/// security.
pub fn fnv1a_bytes(bytes: impl IntoIterator<Item = u8>) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in bytes {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

/// A point of `W` on its boundary in some direction, with the forces that produce it.
#[derive(Debug, Clone, PartialEq)]
pub struct SupportPoint {
    /// The support value `h_W(u)` of the direction that produced this point.
    pub value: f64,
    /// The wrench `s = Σ_i G_i f_i` (scaled coordinates).
    pub wrench: Wrench,
    /// The per-contact forces `[f1, f2, f3, g4]` (scaled spin), with σ(forces) ≤ 1.
    pub forces: Vec<[f64; 4]>,
}

impl SupportPoint {
    /// A zeroed support point for a grasp of `contacts` contacts.
    pub fn new(contacts: usize) -> SupportPoint {
        SupportPoint {
            value: 0.0,
            wrench: Wrench::zeros(),
            forces: vec![[0.0; 4]; contacts],
        }
    }
}

/// Local shape of one contact's support function (see [`ScaledContact::curvature`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Curvature {
    /// `h_{K_i} = 0` around `c`: the contact carries no force.
    Inactive,
    /// `h_{K_i}` is twice differentiable at `c`: value, gradient (the maximizer `f`) and Hessian
    /// in contact coordinates.
    Smooth {
        /// `h_{K_i}(c)`.
        h: f64,
        /// `∇h = f`, the maximizer.
        f: [f64; 4],
        /// `∇²h` with respect to `c`.
        hess: Matrix4<f64>,
    },
    /// `c` is at (or within the tolerance of) a kink of `h_{K_i}`.
    Kink,
}

/// The smooth regions of one contact's support function, each with its own constant curvature
/// diagonal (see [`ScaledContact::curvature_form`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// Frictionless contact: `h = c1`, no curvature.
    Linear = 0,
    /// (3a) the cap's rim: `h = c1 + ‖D c'‖`.
    Cap = 1,
    /// (3b) inside the friction cone, on the unit ball: `h = ‖Ec‖`.
    Ball = 2,
    /// (3b) on the rim where cone and ball meet.
    Rim = 3,
}

/// A curvature in factored form: `∇²h = α (S_region − z zᵀ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CurvatureForm {
    /// `h = 0` around `c`.
    Inactive,
    /// Smooth at `c`.
    Smooth {
        /// `h_{K_i}(c)`.
        h: f64,
        /// The maximizer, `∇h`.
        f: [f64; 4],
        /// The scalar factor α.
        alpha: f64,
        /// Which constant diagonal `S`.
        region: Region,
        /// The rank-one correction vector.
        z: [f64; 4],
    },
    /// At a kink.
    Kink,
}

/// One contact in scaled coordinates, with the constants its support function needs.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaledContact {
    /// Contact map on the scaled position; its spin column is `n`, acting on `g4 = f4/L`.
    pub map: ContactMap,
    /// Tangential friction μ.
    pub mu: f64,
    /// Scaled torsional friction `μ_s/L`.
    pub mu_spin: f64,
    /// The columns of `map` as plain arrays: the oracle's inner loops over them vectorize.
    columns: [[f64; 6]; 4],
    /// The rows of `map` as plain arrays (`rows[r][k] = map[(r, k)]`): `Gᵀu` as four-wide
    /// multiply-adds over them, each entry summed in the order of a dot product over a column.
    rows: [[f64; 4]; 6],
    /// `G S Gᵀ` for each smooth [`Region`]'s curvature diagonal `S`.
    region_images: [Matrix6<f64>; 4],
    /// The same, as packed lower triangles (row-major, entry `(i, j ≤ i)` at `i(i+1)/2 + j`).
    region_packed: [[f64; 21]; 4],
}

impl ScaledContact {
    /// A scaled contact from its map and coefficients.
    pub fn new(map: ContactMap, mu: f64, mu_spin: f64) -> ScaledContact {
        let columns = std::array::from_fn(|k| std::array::from_fn(|r| map[(r, k)]));
        let rows = std::array::from_fn(|r| std::array::from_fn(|k| map[(r, k)]));
        let mut contact = ScaledContact {
            map,
            mu,
            mu_spin,
            columns,
            rows,
            region_images: [Matrix6::zeros(); 4],
            region_packed: [[0.0; 21]; 4],
        };
        for region in [Region::Linear, Region::Cap, Region::Ball, Region::Rim] {
            let s = Matrix4::from_diagonal(&Vector4::from(contact.region_diagonal(region)));
            let image = map * s * map.transpose();
            contact.region_images[region as usize] = image;
            let mut k = 0;
            for i in 0..6 {
                for j in 0..=i {
                    contact.region_packed[region as usize][k] = image[(i, j)];
                    k += 1;
                }
            }
        }
        contact
    }

    /// `c = G_iᵀu`: entry k is `(G_0k u_0 + G_1k u_1) + (G_2k u_2 + G_3k u_3) + (G_4k u_4 + G_5k u_5)`,
    /// computed for the four entries at once over the rows (the same sums, so the same bits, as
    /// a dot product per column in that order; see [`ScaledContact::dual_by_columns`]).
    #[inline]
    fn dual(&self, u: &[f64; 6]) -> Vector4<f64> {
        let g = &self.rows;
        let pair = |a: usize| -> [f64; 4] {
            std::array::from_fn(|k| g[a][k] * u[a] + g[a + 1][k] * u[a + 1])
        };
        let (p0, p1, p2) = (pair(0), pair(2), pair(4));
        Vector4::new(
            (p0[0] + p1[0]) + p2[0],
            (p0[1] + p1[1]) + p2[1],
            (p0[2] + p1[2]) + p2[2],
            (p0[3] + p1[3]) + p2[3],
        )
    }

    /// `c = G_iᵀu` as one dot product per column, the reference [`ScaledContact::dual`] must
    /// reproduce bit for bit.
    #[cfg(test)]
    fn dual_by_columns(&self, u: &[f64; 6]) -> Vector4<f64> {
        let dot = |col: &[f64; 6]| {
            (col[0] * u[0] + col[1] * u[1])
                + (col[2] * u[2] + col[3] * u[3])
                + (col[4] * u[4] + col[5] * u[5])
        };
        Vector4::new(
            dot(&self.columns[0]),
            dot(&self.columns[1]),
            dot(&self.columns[2]),
            dot(&self.columns[3]),
        )
    }

    /// `w += G_i f`.
    #[inline]
    fn add_wrench(&self, f: &[f64; 4], w: &mut [f64; 6]) {
        for r in 0..6 {
            w[r] += (f[0] * self.columns[0][r] + f[1] * self.columns[1][r])
                + (f[2] * self.columns[2][r] + f[3] * self.columns[3][r]);
        }
    }

    /// `h_{K_i}` and its maximizer for `c = G_iᵀu`, for the per-contact magnitude (3a) when
    /// `normal` is true, else (3b).
    #[inline(always)]
    pub fn support(&self, c: &Vector4<f64>, normal: bool) -> (f64, [f64; 4]) {
        let (mu, mus) = (self.mu, self.mu_spin);
        if normal {
            let rho = (mu * mu * (c[1] * c[1] + c[2] * c[2]) + mus * mus * c[3] * c[3]).sqrt();
            let h = c[0] + rho;
            if h <= 0.0 {
                (0.0, [0.0; 4])
            } else if rho > 0.0 {
                let k = 1.0 / rho;
                (
                    h,
                    [
                        1.0,
                        mu * mu * c[1] * k,
                        mu * mu * c[2] * k,
                        mus * mus * c[3] * k,
                    ],
                )
            } else {
                (h, [1.0, 0.0, 0.0, 0.0])
            }
        } else {
            let a = c[0];
            if mu == 0.0 {
                // Frictionless: K is the segment f1 ∈ [0, 1].
                return if a > 0.0 {
                    (a, [1.0, 0.0, 0.0, 0.0])
                } else {
                    (0.0, [0.0; 4])
                };
            }
            // c' = (c2, c3, c4 μ_s/μ); its last entry is 0 for a hard finger.
            let c4 = c[3] * mus / mu;
            let b = (c[1] * c[1] + c[2] * c[2] + c4 * c4).sqrt();
            let x = if b <= mu * a {
                let h = (a * a + b * b).sqrt();
                if h == 0.0 {
                    return (0.0, [0.0; 4]);
                }
                let k = 1.0 / h;
                (h, [a * k, c[1] * k, c[2] * k, c4 * k])
            } else if a + mu * b <= 0.0 {
                return (0.0, [0.0; 4]);
            } else {
                let r = 1.0 / (1.0 + mu * mu).sqrt();
                let k = mu * r / b;
                ((a + mu * b) * r, [r, c[1] * k, c[2] * k, c4 * k])
            };
            // Back from x4 = μ g4/μ_s to g4.
            let (h, mut f) = x;
            f[3] = if mus > 0.0 { f[3] * mus / mu } else { 0.0 };
            (h, f)
        }
    }

    /// Second-order information of `h_{K_i}` at `c = G_iᵀu`, for Newton steps on the dual.
    ///
    /// `h` is smooth away from a few kinks: the boundary `h = 0` of the active region, the
    /// normal direction `ρ = 0` (3a), and the boundaries between the inside-cone, rim and polar
    /// regions (3b). Within `kink` (relative to `‖c‖`) of one of them this returns
    /// [`Curvature::Kink`]; a Newton step there would not be meaningful.
    ///
    /// * (3a) `h = c1 + ρ`, `ρ = ‖D c'‖`, `D = diag(μ, μ, μ_s)`: `∇h = f`,
    ///   `∇²h = [0 0; 0 D²/ρ − (D²c')(D²c')ᵀ/ρ³]`.
    /// * (3b) inside the cone, `h = ‖Ec‖` with `E = diag(1, 1, 1, μ_s/μ)`:
    ///   `∇²h = E (I − x xᵀ) E / h`, `x = Ec/h`; on the rim `h = (a + μ‖y‖)/sqrt(1+μ²)` with
    ///   `y = E'c'`: `∇²h = μ/sqrt(1+μ²) · [0 0; 0 E'(I − ŷŷᵀ)E'/‖y‖]`; in the polar cone `h = 0`.
    pub fn curvature(&self, c: &Vector4<f64>, normal: bool, kink: f64) -> Curvature {
        match self.curvature_form(c, normal, kink, false) {
            CurvatureForm::Inactive => Curvature::Inactive,
            CurvatureForm::Kink => Curvature::Kink,
            CurvatureForm::Smooth {
                h,
                f,
                alpha,
                region,
                z,
            } => {
                let sd = self.region_diagonal(region);
                let mut hess = Matrix4::zeros();
                for i in 0..4 {
                    for j in 0..4 {
                        let diag = if i == j { sd[i] } else { 0.0 };
                        hess[(i, j)] = alpha * (diag - z[i] * z[j]);
                    }
                }
                Curvature::Smooth { h, f, hess }
            }
        }
    }

    /// The rim piece of the support function, unclipped (see [`ScaledContact::curvature_form`]).
    fn rim_piece(&self, c: &Vector4<f64>, normal: bool, tol: f64) -> CurvatureForm {
        let (mu, mus) = (self.mu, self.mu_spin);
        if mu == 0.0 {
            // Frictionless: h = c1 on both sides, linear.
            return CurvatureForm::Smooth {
                h: c[0],
                f: [1.0, 0.0, 0.0, 0.0],
                alpha: 0.0,
                region: Region::Linear,
                z: [0.0; 4],
            };
        }
        if normal {
            let rho = (mu * mu * (c[1] * c[1] + c[2] * c[2]) + mus * mus * c[3] * c[3]).sqrt();
            if rho <= tol {
                return CurvatureForm::Kink;
            }
            let f = [
                1.0,
                mu * mu * c[1] / rho,
                mu * mu * c[2] / rho,
                mus * mus * c[3] / rho,
            ];
            CurvatureForm::Smooth {
                h: c[0] + rho,
                f,
                alpha: 1.0 / rho,
                region: Region::Cap,
                z: [0.0, f[1], f[2], f[3]],
            }
        } else {
            let e4 = mus / mu;
            let y = [c[1], c[2], c[3] * e4];
            let b = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
            if b <= tol {
                return CurvatureForm::Kink;
            }
            let r = 1.0 / (1.0 + mu * mu).sqrt();
            let k = mu * r;
            let f = [r, k * y[0] / b, k * y[1] / b, k * y[2] / b * e4];
            CurvatureForm::Smooth {
                h: (c[0] + mu * b) * r,
                f,
                alpha: k / b,
                region: Region::Rim,
                z: [0.0, y[0] / b, y[1] / b, y[2] / b * e4],
            }
        }
    }

    /// The diagonal `S` of a smooth region's curvature `∇²h = α (S − z zᵀ)`.
    fn region_diagonal(&self, region: Region) -> [f64; 4] {
        let (mu, mus) = (self.mu, self.mu_spin);
        let e4 = if mu > 0.0 { mus / mu } else { 0.0 };
        match region {
            Region::Linear => [0.0; 4],
            Region::Cap => [0.0, mu * mu, mu * mu, mus * mus],
            Region::Ball => [1.0, 1.0, 1.0, e4 * e4],
            Region::Rim => [0.0, 1.0, 1.0, e4 * e4],
        }
    }

    /// The curvature in factored form `∇²h = α (S − z zᵀ)`, `S` constant per region: the form
    /// Newton steps use, since `G S Gᵀ` is precomputed and the wrench-space Hessian is then
    /// `α (G S Gᵀ − (Gz)(Gz)ᵀ)`.
    ///
    /// With `extend`, the value is not clipped at 0: the rim piece (`c1 + ρ` for 3a,
    /// `(a + μb)/sqrt(1+μ²)` for 3b) is evaluated on both sides of the boundary `h = 0`, which is
    /// where a contact below the maximal magnitude of a max magnitude sits.
    #[inline]
    pub fn curvature_form(
        &self,
        c: &Vector4<f64>,
        normal: bool,
        kink: f64,
        extend: bool,
    ) -> CurvatureForm {
        let tol = kink * c.norm();
        if extend {
            return self.rim_piece(c, normal, tol);
        }
        // Each quantity once, by the expressions of `support`: the smooth value `h` is
        // `support(c).0` bit for bit (the Newton polish certifies with it).
        let (mu, mus) = (self.mu, self.mu_spin);
        if normal {
            let rho = (mu * mu * (c[1] * c[1] + c[2] * c[2]) + mus * mus * c[3] * c[3]).sqrt();
            let h = c[0] + rho;
            if h < -tol {
                return CurvatureForm::Inactive;
            }
            if h <= tol {
                return CurvatureForm::Kink;
            }
            let k = 1.0 / rho;
            let f = if rho > 0.0 {
                [
                    1.0,
                    mu * mu * c[1] * k,
                    mu * mu * c[2] * k,
                    mus * mus * c[3] * k,
                ]
            } else {
                [1.0, 0.0, 0.0, 0.0]
            };
            if mu == 0.0 {
                // Frictionless: h = c1 is linear.
                return CurvatureForm::Smooth {
                    h,
                    f,
                    alpha: 0.0,
                    region: Region::Linear,
                    z: [0.0; 4],
                };
            }
            if rho <= tol {
                return CurvatureForm::Kink;
            }
            // ∇²h = D²/ρ − w wᵀ/ρ³ with w = D²c' = ρ f': α = 1/ρ, z = (0, f').
            CurvatureForm::Smooth {
                h,
                f,
                alpha: k,
                region: Region::Cap,
                z: [0.0, f[1], f[2], f[3]],
            }
        } else {
            let a = c[0];
            if mu == 0.0 {
                return if a < -tol {
                    CurvatureForm::Inactive
                } else if a <= tol {
                    CurvatureForm::Kink
                } else {
                    CurvatureForm::Smooth {
                        h: a,
                        f: [1.0, 0.0, 0.0, 0.0],
                        alpha: 0.0,
                        region: Region::Linear,
                        z: [0.0; 4],
                    }
                };
            }
            let e4 = mus / mu;
            let y = [c[1], c[2], c[3] * e4];
            let b = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
            if a + mu * b < -tol {
                return CurvatureForm::Inactive;
            }
            if a + mu * b <= tol || (b - mu * a).abs() <= tol {
                return CurvatureForm::Kink;
            }
            // The value and maximizer are `support`'s own (its `b` rounds differently from this
            // one, which classifies the point and shapes the curvature).
            let (h, f) = self.support(c, normal);
            if b < mu * a {
                // h = ‖Ec‖: ∇²h = (E² − (E²c/h)(E²c/h)ᵀ)/h, and E²c/h = f.
                CurvatureForm::Smooth {
                    h,
                    f,
                    alpha: 1.0 / h,
                    region: Region::Ball,
                    z: f,
                }
            } else {
                if b <= tol {
                    return CurvatureForm::Kink;
                }
                // h = (a + μ‖y‖)/k: ∇²h = (μ/k)(E'² − (E'ŷ)(E'ŷ)ᵀ)/b on the c' block.
                let k = mu / (1.0 + mu * mu).sqrt();
                CurvatureForm::Smooth {
                    h,
                    f,
                    alpha: k / b,
                    region: Region::Rim,
                    z: [0.0, y[0] / b, y[1] / b, y[2] / b * e4],
                }
            }
        }
    }

    /// `α (G S Gᵀ − (Gz)(Gz)ᵀ)`: a factored curvature mapped to wrench space, added to `out`
    /// (scaled by `weight`), with `S`'s image `G S Gᵀ` precomputed.
    pub fn add_wrench_curvature(
        &self,
        alpha: f64,
        region: Region,
        z: &[f64; 4],
        weight: f64,
        out: &mut Matrix6<f64>,
    ) {
        let scale = alpha * weight;
        if scale == 0.0 {
            return;
        }
        let v = self.map * Vector4::from(*z);
        *out += self.region_images[region as usize] * scale;
        out.ger(-scale, &v, &v, 1.0);
    }

    /// As [`ScaledContact::add_wrench_curvature`], into a packed lower triangle (row-major, entry
    /// `(i, j ≤ i)` at `i(i+1)/2 + j`): `out += αw (G S Gᵀ − (Gz)(Gz)ᵀ)` on the 21 entries a
    /// symmetric 6×6 has, with no temporary matrix.
    #[inline]
    pub fn add_wrench_curvature_packed(
        &self,
        alpha: f64,
        region: Region,
        z: &[f64; 4],
        weight: f64,
        out: &mut [f64; 21],
    ) {
        let scale = alpha * weight;
        if scale == 0.0 {
            return;
        }
        // The dense form's arithmetic, operation for operation (nalgebra's gemv and ger), so that
        // the two agree bit for bit: the polish's iterates, and the axis points a hierarchy build
        // starts from, do not depend on which is used.
        let c = &self.columns;
        let v: [f64; 6] = std::array::from_fn(|r| {
            ((z[0] * c[0][r] + z[1] * c[1][r]) + z[2] * c[2][r]) + z[3] * c[3][r]
        });
        let s = &self.region_packed[region as usize];
        let mut k = 0;
        for (i, vi) in v.iter().enumerate() {
            for vj in &v[..=i] {
                out[k] = (out[k] + s[k] * scale) + (-scale * vj) * vi;
                k += 1;
            }
        }
    }

    /// `c = G_iᵀu` (public for second-order methods that work per contact).
    #[inline]
    pub fn dual_of(&self, u: &Wrench) -> Vector4<f64> {
        self.dual(&(*u).into())
    }

    /// The per-contact magnitude ‖f‖ of (3a) or (3b) for scaled components `f`.
    #[inline]
    pub fn magnitude(&self, f: &[f64; 4], normal: bool) -> f64 {
        if normal {
            f[0]
        } else {
            let spin = if self.mu_spin > 0.0 {
                self.mu * f[3] / self.mu_spin
            } else {
                0.0
            };
            (f[0] * f[0] + f[1] * f[1] + f[2] * f[2] + spin * spin).sqrt()
        }
    }
}

/// The grasp wrench set of one grasp and one magnitude: the oracle every solver here uses.
#[derive(Debug, Clone, PartialEq)]
pub struct WrenchSet {
    grasp: Grasp,
    magnitude: Magnitude,
    contacts: Vec<ScaledContact>,
    fingerprint: u64,
}

impl WrenchSet {
    /// The wrench set of `grasp` under `magnitude`, in the grasp's scaled coordinates.
    pub fn new(grasp: &Grasp, magnitude: Magnitude) -> WrenchSet {
        let frame = grasp.frame();
        let contacts = grasp
            .contacts()
            .iter()
            .map(|c| {
                let p = (c.position() - frame.centroid) / frame.length;
                ScaledContact::new(
                    contact_map(&p, &c.normal(), &c.tangent()),
                    c.mu(),
                    c.mu_spin() / frame.length,
                )
            })
            .collect();
        let words = grasp.contacts().iter().flat_map(contact_words);
        let fingerprint = fnv1a(
            [magnitude as u64, grasp.len() as u64]
                .into_iter()
                .chain(words),
        );
        WrenchSet {
            grasp: grasp.clone(),
            magnitude,
            contacts,
            fingerprint,
        }
    }

    /// The grasp this set belongs to.
    pub fn grasp(&self) -> &Grasp {
        &self.grasp
    }

    /// The magnitude σ whose unit ball this set is the image of.
    pub fn magnitude(&self) -> Magnitude {
        self.magnitude
    }

    /// The scaled contacts.
    pub fn contacts(&self) -> &[ScaledContact] {
        &self.contacts
    }

    /// A grasp-unit wrench in this set's scaled coordinates.
    pub fn scale_wrench(&self, w: &Wrench) -> Wrench {
        self.grasp.frame().to_scaled(w)
    }

    /// σ of scaled per-contact forces (no feasibility check: see [`crate::verify()`]).
    pub fn sigma(&self, forces: &[[f64; 4]]) -> f64 {
        let normal = self.magnitude.is_normal();
        let each = self
            .contacts
            .iter()
            .zip(forces)
            .map(|(c, f)| c.magnitude(f, normal));
        if self.magnitude.is_sum() {
            each.sum()
        } else {
            each.fold(0.0, f64::max)
        }
    }

    /// `Σ G_i f_i` in scaled coordinates.
    pub fn resultant(&self, forces: &[[f64; 4]]) -> Wrench {
        let mut w = Wrench::zeros();
        for (c, f) in self.contacts.iter().zip(forces) {
            w += c.map * Vector4::from(*f);
        }
        w
    }

    /// Scaled forces `[f1, f2, f3, g4]` → reported forces in grasp units (`f4 = g4 L`).
    pub fn to_contact_forces(&self, forces: &[[f64; 4]]) -> Vec<ContactForce> {
        let length = self.grasp.frame().length;
        forces
            .iter()
            .enumerate()
            .map(|(i, f)| {
                self.grasp
                    .contact_force(i, [f[0], f[1], f[2], f[3] * length])
            })
            .collect()
    }

    /// As [`WrenchSet::to_contact_forces`], into `out` (cleared first; no allocation once `out`
    /// has room for every contact).
    pub fn write_contact_forces(&self, forces: &[[f64; 4]], out: &mut Vec<ContactForce>) {
        let length = self.grasp.frame().length;
        out.clear();
        out.extend(forces.iter().enumerate().map(|(i, f)| {
            self.grasp
                .contact_force(i, [f[0], f[1], f[2], f[3] * length])
        }));
    }

    /// Grasp-unit forces → scaled components.
    pub fn to_scaled_forces(&self, forces: &[ContactForce]) -> Vec<[f64; 4]> {
        let length = self.grasp.frame().length;
        forces
            .iter()
            .map(|f| {
                let [a, b, c, d] = f.components();
                [a, b, c, d / length]
            })
            .collect()
    }
}

impl SupportOracle for WrenchSet {
    fn contact_count(&self) -> usize {
        self.contacts.len()
    }

    fn resultant(&self, forces: &[[f64; 4]]) -> Wrench {
        WrenchSet::resultant(self, forces)
    }

    fn sigma(&self, forces: &[[f64; 4]]) -> f64 {
        WrenchSet::sigma(self, forces)
    }

    fn cone_violation(&self, forces: &[[f64; 4]]) -> f64 {
        self.contacts
            .iter()
            .zip(forces)
            .map(|(c, f)| c.cone_violation(f))
            .fold(0.0, f64::max)
    }

    fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    fn as_wrench_set(&self) -> Option<&WrenchSet> {
        Some(self)
    }

    fn support_value(&self, u: &Wrench) -> f64 {
        let u: [f64; 6] = (*u).into();
        let normal = self.magnitude.is_normal();
        let each = self
            .contacts
            .iter()
            .map(|c| c.support(&c.dual(&u), normal).0);
        if self.magnitude.is_sum() {
            each.fold(0.0, f64::max)
        } else {
            each.sum()
        }
    }

    fn support(&self, u: &Wrench, out: &mut SupportPoint) {
        debug_assert_eq!(out.forces.len(), self.contacts.len());
        let u: [f64; 6] = (*u).into();
        let normal = self.magnitude.is_normal();
        let mut wrench = [0.0; 6];
        if self.magnitude.is_sum() {
            // conv(∪ G_i K_i): the support point is the best single contact's. Every contact's
            // maximizer is written and all but the best one's cleared afterwards, with the best
            // tracked by selects: which contact wins changes unpredictably from call to call,
            // and a branch on it was mispredicted about once a call.
            let mut best = usize::MAX;
            let mut best_h = 0.0;
            for ((i, c), slot) in self.contacts.iter().enumerate().zip(out.forces.iter_mut()) {
                let (h, f) = c.support(&c.dual(&u), normal);
                *slot = f;
                let better = h > best_h;
                best = if better { i } else { best };
                best_h = if better { h } else { best_h };
            }
            for (i, f) in out.forces.iter_mut().enumerate() {
                let keep = i == best;
                *f = f.map(|x| if keep { x } else { 0.0 });
            }
            out.value = best_h;
            if best != usize::MAX {
                self.contacts[best].add_wrench(&out.forces[best], &mut wrench);
            }
        } else {
            // Minkowski sum: every contact contributes its own maximizer.
            out.value = 0.0;
            for (c, slot) in self.contacts.iter().zip(out.forces.iter_mut()) {
                let (h, f) = c.support(&c.dual(&u), normal);
                out.value += h;
                *slot = f;
                c.add_wrench(&f, &mut wrench);
            }
        }
        out.wrench = Wrench::from(wrench);
    }
}

/// What one direction `u` certifies about the gauge σ*(d) of a wrench `d`, through the exact
/// support value `h = h_W(u)` (docs/method.md §2): the one place the project turns a dual direction
/// into a bound, whichever method found the direction.
///
/// * Lower bound. Every wrench the grasp can apply with magnitude σ is `σ w` with `w ∈ W`, so
///   `uᵀd ≤ σ* h`: when `uᵀd > 0` and `h > 0`, `σ* ≥ uᵀd / h` for *any* `u`. A zero wrench needs
///   no force (`σ* = 0`); a direction with `uᵀd ≤ 0` certifies nothing beyond `σ* ≥ 0`.
/// * Infeasibility, on a stated scale. When `h` is tiny against `uᵀd` the bound says `d` cannot be
///   balanced by any reasonable force. `u` *proves* `d` infeasible when
///   `h ≤ INFEASIBILITY_GAUGE · uᵀd/‖d‖` — the certified bound is at least `‖d‖ /`
///   [`INFEASIBILITY_GAUGE`](DualBound::INFEASIBILITY_GAUGE), forces ten million times the wrench
///   in scaled coordinates (and `h = 0` proves it outright) — and
///   `uᵀd ≥ INFEASIBILITY_COSINE · ‖u‖‖d‖`: `d` is not within rounding of the hyperplane
///   `uᵀw = 0`, so forces that balance `d` to a relative residual below that cosine (which
///   [`crate::verify()`] would pass) cannot exist either.
///
/// Directions and wrenches are in scaled coordinates, so both thresholds mean the same in metres
/// and millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualBound {
    support: f64,
    pairing: f64,
    direction_norm: f64,
    wrench_norm: f64,
}

impl DualBound {
    /// `u` proves infeasibility only if `h_W(u) ≤` this `· uᵀd/‖d‖`.
    pub const INFEASIBILITY_GAUGE: f64 = 1e-7;
    /// `u` proves infeasibility only if `uᵀd ≥` this `· ‖u‖‖d‖`.
    pub const INFEASIBILITY_COSINE: f64 = 1e-6;

    /// From a support value `h = h_W(u)` already computed (by a method that called the oracle).
    pub fn new(support: f64, u: &Wrench, d: &Wrench) -> DualBound {
        DualBound {
            support,
            pairing: u.dot(d),
            direction_norm: u.norm(),
            wrench_norm: d.norm(),
        }
    }

    /// One oracle call: what `u` certifies about `d` on `oracle`.
    pub fn of<O: SupportOracle + ?Sized>(oracle: &O, u: &Wrench, d: &Wrench) -> DualBound {
        DualBound::new(oracle.support_value(u), u, d)
    }

    /// `h_W(u)`.
    pub fn support(&self) -> f64 {
        self.support
    }

    /// The cosine `uᵀd / (‖u‖‖d‖)` (0 when either is zero).
    pub fn cosine(&self) -> f64 {
        let norms = self.direction_norm * self.wrench_norm;
        if norms > 0.0 {
            self.pairing / norms
        } else {
            0.0
        }
    }

    /// The certified lower bound on σ*: `uᵀd / h_W(u)` when both are positive (and the ratio
    /// finite), 0 for the zero wrench, `None` when `u` certifies nothing.
    pub fn lower_bound(&self) -> Option<f64> {
        if self.wrench_norm == 0.0 {
            return Some(0.0);
        }
        let bound = self.pairing / self.support;
        (self.pairing > 0.0 && self.support > 0.0 && bound.is_finite()).then_some(bound)
    }

    /// Whether `u` proves `d` infeasible on the scale stated in the type's docs.
    pub fn proves_infeasible(&self) -> bool {
        self.wrench_norm > 0.0
            && self.pairing >= Self::INFEASIBILITY_COSINE * self.direction_norm * self.wrench_norm
            && self.support >= 0.0
            && self.support <= Self::INFEASIBILITY_GAUGE * self.pairing / self.wrench_norm
    }
}

impl ScaledContact {
    /// How far scaled forces `f = [f1, f2, f3, g4]` are outside this contact's friction cone, in
    /// normal-force units: `max(0, −f1, q − f1)` with `q = sqrt((f2² + f3²)/μ² + g4²/μ_s²)`,
    /// where a component the contact cannot transmit (tangential force without friction, spin
    /// on a hard finger) counts in full instead of being divided by zero.
    pub fn cone_violation(&self, f: &[f64; 4]) -> f64 {
        cone_violation(self.mu, self.mu_spin, f)
    }
}

/// [`ScaledContact::cone_violation`] from the coefficients alone (scaled `mu_spin`).
pub(crate) fn cone_violation(mu: f64, mu_spin: f64, f: &[f64; 4]) -> f64 {
    let mut forbidden = 0.0;
    let mut q2 = 0.0;
    if mu > 0.0 {
        // A plain square root of the sum of squares: `(tangential / μ)²` is formed anyway, so
        // `hypot`'s guard against over- and underflow would buy nothing on this branch.
        let tangential = (f[1] * f[1] + f[2] * f[2]).sqrt();
        q2 += (tangential / mu).powi(2);
    } else {
        forbidden += f[1].hypot(f[2]);
    }
    if mu_spin > 0.0 {
        q2 += (f[3] / mu_spin).powi(2);
    } else {
        forbidden += f[3].abs();
    }
    let excess = q2.sqrt() - f[0];
    forbidden + excess.max(-f[0]).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Contact;

    fn pinch(mu_spin: f64) -> Grasp {
        Grasp::new(vec![
            Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, mu_spin).unwrap(),
            Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, mu_spin).unwrap(),
        ])
        .unwrap()
    }

    #[test]
    fn dual_bound_of_the_lift_is_tight_at_the_right_direction() {
        // Lifting along z under normal-sum needs σ* = 2: u = e_z has h_W(u) = μ = 0.5 and uᵀd = 1.
        let set = WrenchSet::new(&pinch(0.02), Magnitude::NormalSum);
        let d = Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
        let u = Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
        let b = DualBound::of(&set, &u, &d);
        assert!((b.support() - 0.5).abs() < 1e-15);
        assert!((b.lower_bound().unwrap() - 2.0).abs() < 1e-15);
        assert!(!b.proves_infeasible());
        // Any other direction gives a smaller, still valid, bound.
        let v = Wrench::new(0.3, -0.2, 1.0, 0.1, 0.0, 0.4);
        assert!(DualBound::of(&set, &v, &d).lower_bound().unwrap() <= 2.0);
    }

    #[test]
    fn dual_bound_sign_and_zero_wrench_cases() {
        let set = WrenchSet::new(&pinch(0.02), Magnitude::WeightedMax);
        let d = Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
        // A direction pointing away from d certifies nothing.
        let away = DualBound::of(&set, &-d, &d);
        assert_eq!(away.lower_bound(), None);
        assert!(!away.proves_infeasible());
        // The zero wrench needs no force, whatever the direction.
        let zero = DualBound::of(&set, &d, &Wrench::zeros());
        assert_eq!(zero.lower_bound(), Some(0.0));
        assert!(!zero.proves_infeasible());
        // A non-finite support value is no bound.
        assert_eq!(DualBound::new(f64::NAN, &d, &d).lower_bound(), None);
        assert!(!DualBound::new(f64::NAN, &d, &d).proves_infeasible());
    }

    #[test]
    fn dual_bound_proves_the_hard_pinch_cannot_twist() {
        // Hard fingers on the x axis: no torque about x, h_W(e_τx) = 0 exactly.
        let set = WrenchSet::new(&pinch(0.0), Magnitude::NormalSum);
        let d = Wrench::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        let u = Wrench::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        let b = DualBound::of(&set, &u, &d);
        assert_eq!(b.support(), 0.0);
        assert_eq!(
            b.lower_bound(),
            None,
            "no finite bound: the wrench is out of reach"
        );
        assert!(b.proves_infeasible());
        // A direction barely tilted towards d (cosine below the threshold) proves nothing, and
        // a small but clear support value is a large finite bound, not a proof.
        let grazing = Wrench::new(0.0, 0.0, 1.0, 1e-8, 0.0, 0.0);
        assert!(!DualBound::new(0.0, &grazing, &d).proves_infeasible());
        let soft = WrenchSet::new(&pinch(0.02), Magnitude::NormalSum);
        let b = DualBound::of(&soft, &u, &d);
        assert!(!b.proves_infeasible());
        assert!((b.lower_bound().unwrap() - 50.0).abs() < 1e-12);
    }

    /// A sum magnitude's support point is the best single contact's maximizer (the first of
    /// equal values), every other contact's forces zero, bit for bit: the reference written with
    /// a branch on each contact.
    #[test]
    fn the_sum_support_is_the_best_contacts_bit_for_bit() {
        let grasp = Grasp::new(vec![
            Contact::new(0, [-1.0, 0.1, 0.0], [1.0, 0.0, 0.2], 0.5, 0.02).unwrap(),
            Contact::new(1, [1.0, 0.0, 0.3], [-1.0, 0.1, 0.0], 0.8, 0.0).unwrap(),
            Contact::new(2, [0.2, 1.0, -0.3], [0.0, -1.0, 0.1], 0.0, 0.0).unwrap(),
            // The first contact again: equal values, where the first must win.
            Contact::new(3, [-1.0, 0.1, 0.0], [1.0, 0.0, 0.2], 0.5, 0.02).unwrap(),
        ])
        .unwrap();
        let mut zero = 0;
        for magnitude in [Magnitude::NormalSum, Magnitude::WeightedSum] {
            let set = WrenchSet::new(&grasp, magnitude);
            let normal = magnitude.is_normal();
            let mut out = SupportPoint::new(4);
            for k in 0..3000 {
                let t = k as f64 * 0.917;
                let u = Wrench::from_fn(|r, _| (t * (1.0 + r as f64 * 0.53)).sin());
                set.support(&u, &mut out);
                let mut best = (0.0, usize::MAX, [0.0; 4]);
                for (i, c) in set.contacts().iter().enumerate() {
                    let (h, f) = c.support(&c.dual(&(u.into())), normal);
                    if h > best.0 {
                        best = (h, i, f);
                    }
                }
                assert_eq!(out.value.to_bits(), best.0.to_bits());
                zero += usize::from(best.1 == usize::MAX);
                let mut w = [0.0; 6];
                for (i, f) in out.forces.iter().enumerate() {
                    let expected = if i == best.1 { best.2 } else { [0.0; 4] };
                    assert_eq!(f.map(f64::to_bits), expected.map(f64::to_bits), "{u:?}");
                    if i == best.1 {
                        set.contacts()[i].add_wrench(f, &mut w);
                    }
                }
                assert_eq!(
                    out.wrench.map(f64::to_bits),
                    Wrench::from(w).map(f64::to_bits)
                );
            }
        }
        assert!(zero < 100, "most directions have a positive support value");
    }

    /// `Gᵀu` over the rows is the per-column dot product bit for bit, on contacts of every kind
    /// and directions over many scales (the oracle, the polish and stored hierarchies see the
    /// same duals either way).
    #[test]
    fn the_row_dual_is_the_column_dual_bit_for_bit() {
        let grasp = Grasp::new(vec![
            Contact::new(0, [-1.0, 0.1, 0.0], [1.0, 0.0, 0.2], 0.5, 0.02).unwrap(),
            Contact::new(1, [1.0, 0.0, 0.3], [-1.0, 0.1, 0.0], 0.8, 0.0).unwrap(),
            Contact::new(2, [0.2, 3.0, -0.3], [0.0, -1.0, 0.1], 0.0, 0.0).unwrap(),
        ])
        .unwrap();
        let set = WrenchSet::new(&grasp, Magnitude::NormalSum);
        for c in set.contacts() {
            for k in 0..2000 {
                let t = k as f64 * 0.731;
                let scale = 10f64.powi(k % 61 - 30);
                let u: [f64; 6] =
                    std::array::from_fn(|r| (t * (1.0 + r as f64 * 0.37)).sin() * scale);
                let (a, b) = (c.dual(&u), c.dual_by_columns(&u));
                for q in 0..4 {
                    assert_eq!(a[q].to_bits(), b[q].to_bits(), "{u:?}");
                }
            }
        }
    }

    /// The smooth value and maximizer `curvature_form` gives are `support`'s, bit for bit (the
    /// Newton polish certifies with them), and the packed curvature is the dense one, bit for
    /// bit.
    #[test]
    fn the_curvature_form_agrees_with_the_support_function() {
        let grasp = Grasp::new(vec![
            Contact::new(0, [-1.0, 0.1, 0.0], [1.0, 0.0, 0.2], 0.5, 0.02).unwrap(),
            Contact::new(1, [1.0, 0.0, 0.3], [-1.0, 0.1, 0.0], 0.8, 0.0).unwrap(),
        ])
        .unwrap();
        let mut smooth = 0;
        for normal in [true, false] {
            let set = WrenchSet::new(
                &grasp,
                if normal {
                    Magnitude::NormalSum
                } else {
                    Magnitude::WeightedMax
                },
            );
            for c in set.contacts() {
                for k in 0..400 {
                    let t = k as f64 * 0.731;
                    let v = Vector4::new(
                        (t * 1.3).sin(),
                        (t * 2.1).cos() * 0.7,
                        (t * 0.37).sin() * 1.5,
                        (t * 3.3).cos(),
                    );
                    let (h, f) = c.support(&v, normal);
                    let CurvatureForm::Smooth {
                        h: hs,
                        f: fs,
                        alpha,
                        region,
                        z,
                    } = c.curvature_form(&v, normal, 1e-9, false)
                    else {
                        continue;
                    };
                    smooth += 1;
                    assert_eq!(h.to_bits(), hs.to_bits(), "{v:?}");
                    for q in 0..4 {
                        assert_eq!(f[q].to_bits(), fs[q].to_bits(), "{v:?}");
                    }
                    let mut dense = Matrix6::zeros();
                    c.add_wrench_curvature(alpha, region, &z, 0.7, &mut dense);
                    let mut packed = [0.0; 21];
                    c.add_wrench_curvature_packed(alpha, region, &z, 0.7, &mut packed);
                    let mut e = 0;
                    for i in 0..6 {
                        for j in 0..=i {
                            assert_eq!(packed[e].to_bits(), dense[(i, j)].to_bits(), "{v:?}");
                            e += 1;
                        }
                    }
                }
            }
        }
        assert!(
            smooth > 500,
            "the draw reaches the smooth regions ({smooth})"
        );
    }
}
