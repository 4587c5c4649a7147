//! Seeded ill-conditioned grasps: the inputs on which the solvers' statuses must still be backed by
//! their certificates.
//!
//! [`crate::random`] draws well-conditioned force-closure grasps for benchmarks. This module draws
//! the opposite on purpose, in labelled [`Family`]s, and keeps every draw whether or not it is force
//! closure — a grasp that is not gives infeasible wrenches, which must be reported `infeasible`
//! with a checked certificate (or not at all), never answered with wrong forces:
//!
//! * [`Family::Clustered`] — contacts within a ball of radius `r = ρ D` around a point at distance
//!   `D` from the world origin, `ρ` log-uniform in 1e-6 … 1e-2 (a small object far from the
//!   frame's origin); half the draws have 20–100 contacts.
//! * [`Family::Offset`] — an ordinary grasp moved `D` away from the origin, `D` up to 1000× its
//!   size.
//! * [`Family::Planar`] — all contacts in one plane (normals tilted out of it by at most 0.3 rad).
//! * [`Family::Collinear`] — all contacts on one line: hard fingers cannot twist about it.
//! * [`Family::BoxFace`] — all contacts on one face of a box, pushing into it: nothing can pull the
//!   object off the face.
//! * [`Family::FrictionlessMix`] — 30–70% frictionless contacts among hard and soft ones.
//! * [`Family::Millimetre`] — an ordinary grasp in millimetres (positions, `μ_s` and torques).
//! * [`Family::PressedFromAbove`] — 3–5 fingertips on the upper cap of a sphere (polar angle at
//!   most 35°) pushing into it: the object pressed onto a table from above, never force closure.
//! * [`Family::HeldFromBelow`] — 3–5 contacts on the lower cap of a sphere (a cup on a palm,
//!   the classic grasping-force setting): never force closure; every odd wrench is the support
//!   against gravity (an upward force through the centre) with a small random disturbance.
//!
//! Every family mixes soft, hard and frictionless contacts, `μ ∈ [0.1, 1]`, and `μ_s` a length
//! proportional to the grasp's size. A draw's required wrenches alternate between two kinds, each
//! with a magnitude log-uniform over four decades (1e-2 … 1e2), so that no tolerance can hide
//! behind a unit-sized wrench: even ones are uniform in direction in the grasp's scaled wrench
//! space ([`WrenchFrame`](crate::WrenchFrame)), odd ones uniform in direction in grasp units about
//! the world origin, as a user would type them — far from the origin those are mostly torque about
//! the contacts and need very large forces.
//!
//! [`translated`] and [`translate_wrench`] move a grasp and its wrench rigidly, which changes no
//! σ*: the translation-invariance test uses them.
//!
//! The generator is ChaCha8 (fixed across rand versions): a seed names the same draws everywhere.

use std::f64::consts::PI;
use std::fmt;

use nalgebra::{Rotation3, Unit, Vector3};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::model::{Contact, Grasp, Wrench};
use crate::sampling::{uniform, unit_vector3, unit_wrench};

/// A labelled kind of ill-conditioned grasp (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Family {
    /// Contacts clustered at 1e-6 … 1e-2 of their distance from the world origin.
    Clustered,
    /// An ordinary grasp offset from the origin by up to 1000× its size.
    Offset,
    /// All contacts in one plane.
    Planar,
    /// All contacts on one line.
    Collinear,
    /// All contacts on one face of a box.
    BoxFace,
    /// Many frictionless contacts among hard and soft ones.
    FrictionlessMix,
    /// An ordinary grasp in millimetres.
    Millimetre,
    /// Fingertips on the upper cap of a sphere, pushing down.
    PressedFromAbove,
    /// Contacts on the lower cap of a sphere, holding it up against gravity.
    HeldFromBelow,
}

impl Family {
    /// Every family, in the order of the module docs.
    pub const ALL: [Family; 9] = [
        Family::Clustered,
        Family::Offset,
        Family::Planar,
        Family::Collinear,
        Family::BoxFace,
        Family::FrictionlessMix,
        Family::Millimetre,
        Family::PressedFromAbove,
        Family::HeldFromBelow,
    ];

    /// The family's label.
    pub fn name(self) -> &'static str {
        match self {
            Family::Clustered => "clustered",
            Family::Offset => "offset",
            Family::Planar => "planar",
            Family::Collinear => "collinear",
            Family::BoxFace => "box-face",
            Family::FrictionlessMix => "frictionless-mix",
            Family::Millimetre => "millimetre",
            Family::PressedFromAbove => "pressed-from-above",
            Family::HeldFromBelow => "held-from-below",
        }
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One drawn grasp with the wrenches to ask of it.
#[derive(Debug, Clone, PartialEq)]
pub struct StressCase {
    /// The family it was drawn from.
    pub family: Family,
    /// `family #index` plus the draw's defining parameters (e.g. `clustered #3 ρ=2.1e-5 D=37`).
    pub label: String,
    /// The grasp (world frame, force closure or not).
    pub grasp: Grasp,
    /// Its size: the largest contact distance from the contact centroid, in grasp units.
    pub size: f64,
    /// The contact centroid's distance from the world origin, in grasp units.
    pub distance: f64,
    /// Required wrenches, grasp units, torques about the world origin.
    pub wrenches: Vec<Wrench>,
}

/// `per_family` draws of every family, `wrenches` wrenches each, from one seed.
pub fn cases(seed: u64, per_family: usize, wrenches: usize) -> Vec<StressCase> {
    Family::ALL
        .iter()
        .enumerate()
        .flat_map(|(j, &family)| {
            // One stream per family: adding a family or changing one leaves the others' draws.
            let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(31).wrapping_add(j as u64));
            (0..per_family)
                .map(|index| draw(family, index, wrenches, &mut rng))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// One draw of `family` (named `family #index`) with `wrenches` required wrenches.
pub fn draw<R: Rng + ?Sized>(
    family: Family,
    index: usize,
    wrenches: usize,
    rng: &mut R,
) -> StressCase {
    let mix = ContactMix::for_family(family);
    let (local, scale, distance, detail) = match family {
        Family::Clustered => {
            let ratio = log_uniform(rng, 1e-6, 1e-2);
            let distance = log_uniform(rng, 0.1, 1e3);
            let m = if rng.random::<bool>() {
                rng.random_range(20..=100)
            } else {
                rng.random_range(3..=8)
            };
            let local = on_sphere(rng, m, 0.2);
            (
                local,
                ratio * distance,
                distance,
                format!("ρ={ratio:.1e} D={distance:.3}"),
            )
        }
        Family::Offset => {
            let scale = log_uniform(rng, 1e-2, 10.0);
            let times = log_uniform(rng, 1.0, 1e3);
            let m = rng.random_range(3..=8);
            (
                on_sphere(rng, m, 0.2),
                scale,
                times * scale,
                format!("size={scale:.3} offset={times:.1}×"),
            )
        }
        Family::Planar => {
            let m = rng.random_range(3..=8);
            let local = (0..m)
                .map(|_| {
                    // On the rim of the unit disc z = 0 (or inside it), normals towards the
                    // centre, tilted out of the plane by up to 0.3 rad.
                    let phi = uniform(rng, 0.0, 2.0 * PI);
                    let r = uniform(rng, 0.3, 1.0);
                    let p = Vector3::new(r * phi.cos(), r * phi.sin(), 0.0);
                    let tilt = uniform(rng, -0.3, 0.3);
                    let n =
                        Vector3::new(-phi.cos() * tilt.cos(), -phi.sin() * tilt.cos(), tilt.sin());
                    (p, n)
                })
                .collect();
            (local, log_uniform(rng, 1e-2, 10.0), 0.0, String::new())
        }
        Family::Collinear => {
            let m = rng.random_range(2..=6);
            let local = (0..m)
                .map(|k| {
                    let x = uniform(rng, -1.0, 1.0);
                    // Pinch-like normals along the line, or across it.
                    let n = if rng.random::<bool>() {
                        Vector3::new(if k % 2 == 0 { 1.0 } else { -1.0 }, 0.0, 0.0)
                    } else {
                        let phi = uniform(rng, 0.0, 2.0 * PI);
                        Vector3::new(0.0, phi.cos(), phi.sin())
                    };
                    (Vector3::new(x, 0.0, 0.0), n)
                })
                .collect();
            (local, log_uniform(rng, 1e-2, 10.0), 0.0, String::new())
        }
        Family::BoxFace => {
            let m = rng.random_range(3..=8);
            let local = (0..m)
                .map(|_| {
                    let p = Vector3::new(uniform(rng, -1.0, 1.0), uniform(rng, -0.6, 0.6), 0.4);
                    (p, Vector3::new(0.0, 0.0, -1.0))
                })
                .collect();
            (local, log_uniform(rng, 1e-2, 10.0), 0.0, String::new())
        }
        Family::FrictionlessMix => {
            let m = rng.random_range(4..=8);
            (
                on_sphere(rng, m, 0.3),
                log_uniform(rng, 1e-2, 10.0),
                0.0,
                String::new(),
            )
        }
        Family::Millimetre => {
            let m = rng.random_range(3..=8);
            let radius = uniform(rng, 20.0, 100.0);
            (
                on_sphere(rng, m, 0.2),
                radius,
                0.0,
                format!("radius={radius:.1}mm"),
            )
        }
        Family::PressedFromAbove | Family::HeldFromBelow => {
            let m = rng.random_range(3..=5);
            let side = if family == Family::PressedFromAbove {
                1.0
            } else {
                -1.0
            };
            (
                on_cap(rng, m, side, 0.1),
                log_uniform(rng, 1e-2, 10.0),
                0.0,
                String::new(),
            )
        }
    };
    // A random rigid placement: rotation, scale, then the centre at `distance` from the origin.
    let rotation = random_rotation(rng);
    let centre = unit_vector3(rng) * distance;
    let contacts: Vec<Contact> = local
        .iter()
        .enumerate()
        .map(|(i, (p, n))| {
            let (mu, mu_spin) = mix.draw(rng);
            Contact::new(
                i,
                (centre + rotation * p * scale).into(),
                (rotation * n).into(),
                mu,
                mu_spin * scale,
            )
            .expect("drawn contacts are valid")
        })
        .collect();
    let grasp = Grasp::new(contacts).expect("at least two contacts");
    let frame = *grasp.frame();
    let wrenches = (0..wrenches)
        .map(|k| {
            let magnitude = log_uniform(rng, 1e-2, 1e2);
            let direction = unit_wrench(rng) * magnitude;
            if family == Family::HeldFromBelow && k % 2 == 1 {
                // Support against gravity: an upward force through the sphere's centre, and a
                // disturbance of 10% of it in scaled coordinates.
                let up = rotation * Vector3::z() * magnitude;
                let torque = centre.cross(&up);
                let support = Wrench::new(up.x, up.y, up.z, torque.x, torque.y, torque.z);
                return support + frame.to_grasp_units(&(direction * 0.1));
            }
            if k % 2 == 0 {
                frame.to_grasp_units(&direction)
            } else {
                direction
            }
        })
        .collect();
    let label = if detail.is_empty() {
        format!("{family} #{index}")
    } else {
        format!("{family} #{index} {detail}")
    };
    StressCase {
        family,
        label,
        size: frame.length,
        distance: frame.centroid.norm(),
        grasp,
        wrenches,
    }
}

/// The grasp moved rigidly by `offset` (contact frames kept).
pub fn translated(grasp: &Grasp, offset: [f64; 3]) -> Grasp {
    let offset = Vector3::from(offset);
    let contacts = grasp
        .contacts()
        .iter()
        .enumerate()
        .map(|(i, c)| {
            Contact::with_tangent(
                i,
                (c.position() + offset).into(),
                c.normal().into(),
                Some(c.tangent().into()),
                c.mu(),
                c.mu_spin(),
            )
            .expect("a translated contact is valid")
        })
        .collect();
    Grasp::new(contacts).expect("same number of contacts")
}

/// The same wrench (torque about the world origin) after the grasp moved by `offset`:
/// `τ' = τ + offset × f`.
pub fn translate_wrench(w: &Wrench, offset: [f64; 3]) -> Wrench {
    let f = w.fixed_rows::<3>(0).into_owned();
    let tau = w.fixed_rows::<3>(3) + Vector3::from(offset).cross(&f);
    Wrench::new(f.x, f.y, f.z, tau.x, tau.y, tau.z)
}

/// How a family's contacts are drawn: probabilities of frictionless and hard contacts.
struct ContactMix {
    frictionless: f64,
    hard: f64,
}

impl ContactMix {
    fn for_family(family: Family) -> ContactMix {
        match family {
            Family::FrictionlessMix => ContactMix {
                frictionless: 0.5,
                hard: 0.25,
            },
            _ => ContactMix {
                frictionless: 0.1,
                hard: 0.4,
            },
        }
    }

    /// `(μ, μ_s)` with `μ_s` for a grasp of unit size.
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> (f64, f64) {
        let kind = rng.random::<f64>();
        if kind < self.frictionless {
            return (0.0, 0.0);
        }
        let mu = uniform(rng, 0.1, 1.0);
        let mu_spin = if kind < self.frictionless + self.hard {
            0.0
        } else {
            log_uniform(rng, 1e-3, 5e-2)
        };
        (mu, mu_spin)
    }
}

/// `m` points on the unit sphere with inward normals tilted by up to `noise` rad.
fn on_sphere<R: Rng + ?Sized>(
    rng: &mut R,
    m: usize,
    noise: f64,
) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    (0..m)
        .map(|_| {
            let p = unit_vector3(rng);
            let axis = unit_vector3(rng).cross(&p);
            let n = if axis.norm() > 1e-9 {
                let tilt = uniform(rng, 0.0, noise);
                Rotation3::from_axis_angle(&Unit::new_normalize(axis), tilt) * -p
            } else {
                -p
            };
            (p, n)
        })
        .collect()
}

/// `m` points on the cap of the unit sphere around `side · e_z` (polar angle at most 35°: with μ ≤ 1 and
/// the tilt, every force the contacts can apply has a component along `−side · e_z`), with
/// inward normals tilted by up to `noise` rad.
fn on_cap<R: Rng + ?Sized>(
    rng: &mut R,
    m: usize,
    side: f64,
    noise: f64,
) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    (0..m)
        .map(|_| {
            let z = uniform(rng, 0.82, 1.0);
            let phi = uniform(rng, 0.0, 2.0 * PI);
            let r = (1.0 - z * z).sqrt();
            let p = Vector3::new(r * phi.cos(), r * phi.sin(), side * z);
            let axis = unit_vector3(rng).cross(&p);
            let n = if axis.norm() > 1e-9 {
                Rotation3::from_axis_angle(&Unit::new_normalize(axis), uniform(rng, 0.0, noise))
                    * -p
            } else {
                -p
            };
            (p, n)
        })
        .collect()
}

fn random_rotation<R: Rng + ?Sized>(rng: &mut R) -> Rotation3<f64> {
    let axis = Unit::new_normalize(unit_vector3(rng));
    Rotation3::from_axis_angle(&axis, uniform(rng, 0.0, 2.0 * PI))
}

fn log_uniform<R: Rng + ?Sized>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    (uniform(rng, lo.ln(), hi.ln())).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::force_closure;

    fn family_cases(family: Family, count: usize) -> Vec<StressCase> {
        cases(11, count, 3)
            .into_iter()
            .filter(|c| c.family == family)
            .collect()
    }

    #[test]
    fn same_seed_same_draws_and_every_family_labelled() {
        let a = cases(3, 4, 2);
        assert_eq!(a, cases(3, 4, 2));
        assert_ne!(a, cases(4, 4, 2));
        assert_eq!(a.len(), 4 * Family::ALL.len());
        for family in Family::ALL {
            let of: Vec<_> = a.iter().filter(|c| c.family == family).collect();
            assert_eq!(of.len(), 4, "{family}");
            for (k, c) in of.iter().enumerate() {
                assert!(
                    c.label.starts_with(&format!("{family} #{k}")),
                    "{}",
                    c.label
                );
                assert_eq!(c.wrenches.len(), 2);
            }
        }
    }

    #[test]
    fn clustered_contacts_sit_at_their_stated_ratio() {
        let all = family_cases(Family::Clustered, 60);
        let ratios: Vec<f64> = all.iter().map(|c| c.size / c.distance).collect();
        assert!(
            ratios.iter().all(|r| (5e-7..=1.1e-2).contains(r)),
            "{ratios:?}"
        );
        assert!(ratios.iter().any(|r| *r < 1e-5) && ratios.iter().any(|r| *r > 1e-3));
        assert!(
            all.iter().any(|c| c.grasp.len() >= 20),
            "some draws have many contacts"
        );
    }

    #[test]
    fn offsets_reach_a_thousand_sizes() {
        let all = family_cases(Family::Offset, 60);
        let times: Vec<f64> = all.iter().map(|c| c.distance / c.size).collect();
        assert!(times.iter().all(|t| (0.5..=1.1e3).contains(t)), "{times:?}");
        assert!(times.iter().any(|t| *t > 300.0));
    }

    #[test]
    fn planar_collinear_and_box_face_geometry() {
        for c in family_cases(Family::Planar, 10) {
            let p: Vec<Vector3<f64>> = c.grasp.contacts().iter().map(|k| k.position()).collect();
            let normal = (p[1] - p[0]).cross(&(p[2] - p[0])).normalize();
            for x in &p {
                assert!(
                    normal.dot(&(x - p[0])).abs() <= 1e-12 * c.size,
                    "{}",
                    c.label
                );
            }
        }
        for c in family_cases(Family::Collinear, 10) {
            let p: Vec<Vector3<f64>> = c.grasp.contacts().iter().map(|k| k.position()).collect();
            let dir = (p[1] - p[0]).normalize();
            for x in &p {
                let off = (x - p[0]) - dir * dir.dot(&(x - p[0]));
                assert!(off.norm() <= 1e-12 * c.size, "{}", c.label);
            }
        }
        for c in family_cases(Family::BoxFace, 10) {
            let n0 = c.grasp.contacts()[0].normal();
            assert!(
                c.grasp
                    .contacts()
                    .iter()
                    .all(|k| (k.normal() - n0).norm() < 1e-12)
            );
        }
    }

    #[test]
    fn pressed_and_held_grasps_push_one_way_and_are_never_force_closure() {
        for (family, side) in [
            (Family::PressedFromAbove, 1.0),
            (Family::HeldFromBelow, -1.0),
        ] {
            for c in family_cases(family, 8) {
                assert!(
                    !force_closure(&c.grasp).unwrap().force_closure,
                    "{}",
                    c.label
                );
                // The contacts all on one cap: their mean position is off the centre along
                // ±z of the draw's rotation, and every normal points back across the centre.
                let centroid: Vector3<f64> = c
                    .grasp
                    .contacts()
                    .iter()
                    .map(|k| k.position())
                    .sum::<Vector3<f64>>()
                    / c.grasp.len() as f64;
                let axis = centroid.normalize();
                for k in c.grasp.contacts() {
                    // Within 2 × 35° + the tilt of the centroid's direction.
                    assert!(k.position().normalize().dot(&axis) > 0.2, "{}", c.label);
                    assert!(k.normal().dot(&axis) < -0.2, "{} {side}", c.label);
                }
            }
        }
    }

    #[test]
    fn frictionless_and_millimetre_draws() {
        let mix = family_cases(Family::FrictionlessMix, 20);
        let contacts = || mix.iter().flat_map(|c| c.grasp.contacts());
        let frictionless = contacts().filter(|k| k.is_frictionless()).count();
        let total = contacts().count();
        assert!(3 * frictionless >= total, "{frictionless} of {total}");
        assert!(contacts().any(|k| !k.is_hard()));
        for c in family_cases(Family::Millimetre, 10) {
            assert!((20.0..=110.0).contains(&c.size), "{}", c.label);
            // μ_s is a length in millimetres too.
            for k in c.grasp.contacts().iter().filter(|k| !k.is_hard()) {
                assert!(k.mu_spin() >= 1e-3 * 20.0 * 0.99, "{}", k.mu_spin());
            }
        }
    }

    #[test]
    fn not_every_draw_is_force_closure() {
        // The point of the families: some grasps cannot balance every wrench.
        let mut closure = 0;
        let mut not = 0;
        for c in cases(5, 6, 0) {
            if c.grasp.len() > 12 {
                continue;
            }
            match force_closure(&c.grasp).unwrap().force_closure {
                true => closure += 1,
                false => not += 1,
            }
        }
        assert!(closure > 0 && not > 0, "{closure} closure, {not} not");
        // A box face is never force closure: nothing pulls the object off it.
        for c in family_cases(Family::BoxFace, 5) {
            assert!(
                !force_closure(&c.grasp).unwrap().force_closure,
                "{}",
                c.label
            );
        }
    }

    #[test]
    fn translation_moves_torques_about_the_new_origin() {
        let c = &cases(2, 1, 1)[0];
        let offset = [3.0, -2.0, 7.5];
        let moved = translated(&c.grasp, offset);
        let forces = vec![[1.0, 0.2, -0.1, 0.01]; c.grasp.len()];
        let before = c.grasp.resultant(&forces);
        let after = moved.resultant(&forces);
        assert!((translate_wrench(&before, offset) - after).norm() <= 1e-12 * after.norm());
        // Positions far from the origin are rounded to their own magnitude.
        let rounding = 1e-12 * (c.distance + c.size);
        assert!((moved.frame().length - c.grasp.frame().length).abs() <= rounding);
    }
}
