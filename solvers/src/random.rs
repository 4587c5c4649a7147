//! Seeded random force-closure grasps and wrench directions: the inputs every test and benchmark
//! draws from.
//!
//! Three shapes draw grasps that are never force closure, kept as drawn (issue 18): contacts on
//! the upper cap of a sphere ([`Shape::PressedFromAbove`], an object pressed onto a table), on its
//! lower cap ([`Shape::HeldFromBelow`], held up against gravity) and on its equator
//! ([`Shape::Planar`], normals in one plane).
//!
//! A [`GraspSampler`] puts contacts on a sphere, a box or a cylinder with inward normals (optionally
//! tilted by a random angle), draws μ and μ_s from ranges, makes some contacts hard fingers or
//! frictionless, and keeps drawing until the grasp is force closure, as decided (with a
//! certificate) by [`crate::closure`]. Grasps whose [closure margin](crate::closure::ClosureTest)
//! is below `min_margin` are rejected too, so that benchmarks are not dominated by nearly
//! degenerate draws.
//!
//! The generator is ChaCha8, whose stream is fixed across rand versions: a seed names the same
//! grasps on every machine.

use std::f64::consts::PI;

use nalgebra::{Unit, UnitQuaternion, Vector3};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::closure::force_closure;
use crate::model::{Contact, Grasp, Wrench};
use crate::sampling::uniform;
pub use crate::sampling::{unit_vector3, unit_wrench};

/// The object surface contacts are placed on (centred at the origin).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Shape {
    /// A sphere of the given radius.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// An axis-aligned box with the given half extents.
    Box {
        /// Half extents along x, y, z.
        half_extents: [f64; 3],
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half of the height.
        half_height: f64,
    },
    /// An axis-aligned ellipsoid `(x/a)² + (y/b)² + (z/c)² = 1`.
    Ellipsoid {
        /// Semi-axes `a, b, c` along x, y, z.
        semi_axes: [f64; 3],
    },
    /// The cap of a sphere within 35° of `+z`, inward normals: every contact pushes down (with
    /// μ ≤ 1), so no draw is force closure and none is rejected for it.
    PressedFromAbove {
        /// Radius.
        radius: f64,
    },
    /// The cap of a sphere within 35° of `−z`: every contact pushes up, as a palm holding an
    /// object against gravity; never force closure.
    HeldFromBelow {
        /// Radius.
        radius: f64,
    },
    /// The equator `z = 0` of a sphere, inward normals in that plane: a planar grasp, kept
    /// whether or not it is force closure (soft fingers can make it so, hard fingers with small μ
    /// mostly do not).
    Planar {
        /// Radius.
        radius: f64,
    },
}

impl Shape {
    /// Checks that every dimension is finite and positive.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |name: &str, x: f64| {
            if x > 0.0 && x.is_finite() {
                Ok(())
            } else {
                Err(format!("shape {name} must be finite and positive, got {x}"))
            }
        };
        match *self {
            Shape::Sphere { radius } => positive("radius", radius),
            Shape::Box { half_extents } => half_extents
                .iter()
                .try_for_each(|&h| positive("half_extents", h)),
            Shape::Cylinder {
                radius,
                half_height,
            } => positive("radius", radius).and(positive("half_height", half_height)),
            Shape::Ellipsoid { semi_axes } => {
                semi_axes.iter().try_for_each(|&a| positive("semi_axes", a))
            }
            Shape::PressedFromAbove { radius }
            | Shape::HeldFromBelow { radius }
            | Shape::Planar { radius } => positive("radius", radius),
        }
    }

    /// Whether the sampler keeps only force-closure draws of this shape (the closed surfaces);
    /// the caps and the equator keep every draw.
    pub fn requires_closure(&self) -> bool {
        !matches!(
            self,
            Shape::PressedFromAbove { .. } | Shape::HeldFromBelow { .. } | Shape::Planar { .. }
        )
    }

    /// A point on the surface, uniform by area, with its inward unit normal.
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> (Vector3<f64>, Vector3<f64>) {
        match *self {
            Shape::Sphere { radius } => {
                let n = unit_vector3(rng);
                (n * radius, -n)
            }
            Shape::Box { half_extents: h } => {
                let areas = [h[1] * h[2], h[0] * h[2], h[0] * h[1]];
                let total: f64 = areas.iter().sum();
                let mut pick = uniform(rng, 0.0, total);
                let mut axis = 2;
                for (k, a) in areas.iter().enumerate() {
                    if pick < *a {
                        axis = k;
                        break;
                    }
                    pick -= a;
                }
                let sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
                let mut p = Vector3::zeros();
                for k in 0..3 {
                    p[k] = if k == axis {
                        sign * h[k]
                    } else {
                        uniform(rng, -h[k], h[k])
                    };
                }
                let mut n = Vector3::zeros();
                n[axis] = -sign;
                (p, n)
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                let side = 2.0 * PI * radius * 2.0 * half_height;
                let caps = 2.0 * PI * radius * radius;
                if uniform(rng, 0.0, side + caps) < side {
                    let phi = uniform(rng, 0.0, 2.0 * PI);
                    let z = uniform(rng, -half_height, half_height);
                    let radial = Vector3::new(phi.cos(), phi.sin(), 0.0);
                    (radial * radius + Vector3::z() * z, -radial)
                } else {
                    let sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
                    let r = radius * rng.random::<f64>().sqrt();
                    let phi = uniform(rng, 0.0, 2.0 * PI);
                    let p = Vector3::new(r * phi.cos(), r * phi.sin(), sign * half_height);
                    (p, Vector3::z() * -sign)
                }
            }
            Shape::Ellipsoid {
                semi_axes: [a, b, c],
            } => {
                // The map x = diag(a, b, c) u of the unit sphere stretches area by
                // abc·‖(u₁/a, u₂/b, u₃/c)‖; accepting a uniform u with probability proportional
                // to that stretch makes x uniform by area (its largest value is abc / min(a, b, c)).
                let smallest = a.min(b).min(c);
                loop {
                    let u = unit_vector3(rng);
                    let gradient = Vector3::new(u.x / a, u.y / b, u.z / c);
                    if rng.random::<f64>() * (1.0 / smallest) <= gradient.norm() {
                        let p = Vector3::new(a * u.x, b * u.y, c * u.z);
                        // The outward normal is the gradient of the implicit equation at p.
                        return (p, -gradient.normalize());
                    }
                }
            }
            Shape::PressedFromAbove { radius } | Shape::HeldFromBelow { radius } => {
                // Uniform by area on the cap: z uniform in [cos 35°, 1].
                let side = if matches!(self, Shape::PressedFromAbove { .. }) {
                    1.0
                } else {
                    -1.0
                };
                let z = uniform(rng, 35f64.to_radians().cos(), 1.0);
                let phi = uniform(rng, 0.0, 2.0 * PI);
                let r = (1.0 - z * z).sqrt();
                let n = Vector3::new(r * phi.cos(), r * phi.sin(), side * z);
                (n * radius, -n)
            }
            Shape::Planar { radius } => {
                let phi = uniform(rng, 0.0, 2.0 * PI);
                let n = Vector3::new(phi.cos(), phi.sin(), 0.0);
                (n * radius, -n)
            }
        }
    }
}

/// How to draw random grasps. `Default` is the benchmark's standard draw: 4 soft contacts on the
/// unit sphere, μ ∈ [0.4, 0.8], μ_s ∈ [0.01, 0.05].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspSampler {
    /// The surface contacts lie on.
    pub shape: Shape,
    /// Number of contacts.
    pub contacts: usize,
    /// Range of the tangential friction coefficient μ.
    pub mu: [f64; 2],
    /// Range of the torsional coefficient μ_s (a length, in the shape's units).
    pub mu_spin: [f64; 2],
    /// Probability that a contact is a hard finger (μ_s = 0).
    pub hard_fraction: f64,
    /// Probability that a contact is frictionless (μ = μ_s = 0).
    pub frictionless_fraction: f64,
    /// Largest tilt of a normal away from the surface normal, in radians.
    pub normal_noise: f64,
    /// Reject force-closure grasps whose closure margin is below this.
    pub min_margin: f64,
    /// Give up after this many draws.
    pub max_draws: usize,
}

impl Default for GraspSampler {
    fn default() -> Self {
        GraspSampler {
            shape: Shape::Sphere { radius: 1.0 },
            contacts: 4,
            mu: [0.4, 0.8],
            mu_spin: [0.01, 0.05],
            hard_fraction: 0.0,
            frictionless_fraction: 0.0,
            normal_noise: 0.0,
            min_margin: 1e-3,
            max_draws: 10_000,
        }
    }
}

/// A force-closure grasp with the bookkeeping of how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledGrasp {
    /// The grasp.
    pub grasp: Grasp,
    /// Its closure margin (see [`ClosureTest`](crate::closure::ClosureTest)).
    pub margin: f64,
    /// Draws rejected before this one (not force closure, or margin too small).
    pub rejected: usize,
}

impl GraspSampler {
    /// Checks the ranges; errors start with the field name (`mu: …`).
    pub fn validate(&self) -> Result<(), String> {
        let ordered = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[0] <= r[1];
        if self.contacts == 0 {
            return Err("contacts: a grasp needs at least one contact".into());
        }
        if !ordered(self.mu) || self.mu[0] < 0.0 {
            return Err(format!("mu: range {:?} must be 0 ≤ lo ≤ hi", self.mu));
        }
        let accepted = crate::model::MU_RANGE;
        if self.mu != [0.0, 0.0]
            && !(accepted.contains(&self.mu[0]) && accepted.contains(&self.mu[1]))
        {
            return Err(format!(
                "mu: range {:?} must be [0, 0] or within {:?} … {:?} (frictionless contacts come from frictionless_fraction)",
                self.mu,
                accepted.start(),
                accepted.end()
            ));
        }
        if !ordered(self.mu_spin) || self.mu_spin[0] < 0.0 {
            return Err(format!(
                "mu_spin: range {:?} must be 0 ≤ lo ≤ hi",
                self.mu_spin
            ));
        }
        for (name, p) in [
            ("hard_fraction", self.hard_fraction),
            ("frictionless_fraction", self.frictionless_fraction),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("{name}: must be in [0, 1], got {p}"));
            }
        }
        if !(self.normal_noise >= 0.0 && self.normal_noise < PI / 2.0) {
            return Err(format!(
                "normal_noise: must be in [0, π/2) radians, got {}",
                self.normal_noise
            ));
        }
        if !(self.min_margin >= 0.0 && self.min_margin.is_finite()) {
            return Err(format!(
                "min_margin: must be ≥ 0 and finite, got {}",
                self.min_margin
            ));
        }
        if self.max_draws == 0 {
            return Err("max_draws: must be at least 1".into());
        }
        self.shape.validate().map_err(|e| format!("shape: {e}"))
    }

    /// One grasp, force closure or not; an error when the settings are out of range.
    pub fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Result<Grasp, String> {
        self.validate()?;
        self.draw_valid(rng)
    }

    /// [`GraspSampler::draw`] for validated settings.
    /// A draw outside the model's accepted ranges (`model::MU_SPIN_RANGE` is relative to the
    /// drawn grasp's size) is an error naming the field, never a panic.
    fn draw_valid<R: Rng + ?Sized>(&self, rng: &mut R) -> Result<Grasp, String> {
        let contacts = (0..self.contacts)
            .map(|i| {
                let (p, mut n) = self.shape.sample(rng);
                if self.normal_noise > 0.0 {
                    // Tilt about a random axis orthogonal to n, by an angle uniform in [0, noise].
                    let axis = unit_vector3(rng);
                    let axis = axis - n * n.dot(&axis);
                    if axis.norm() > 1e-9 {
                        let tilt = uniform(rng, 0.0, self.normal_noise);
                        n = UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), tilt) * n;
                    }
                }
                let kind = rng.random::<f64>();
                let (mu, mu_spin) = if kind < self.frictionless_fraction {
                    (0.0, 0.0)
                } else {
                    let mu = uniform(rng, self.mu[0], self.mu[1]);
                    let hard = kind < self.frictionless_fraction + self.hard_fraction;
                    let mu_spin = uniform(rng, self.mu_spin[0], self.mu_spin[1]);
                    // A zero μ drawn from the range cannot carry spin friction.
                    (mu, if hard || mu == 0.0 { 0.0 } else { mu_spin })
                };
                Contact::new(i, p.into(), n.into(), mu, mu_spin)
            })
            .collect::<Result<Vec<_>, _>>()
            .and_then(Grasp::new);
        contacts.map_err(|e| format!("a drawn grasp is invalid: {e}"))
    }

    /// Draws until a force-closure grasp with margin ≥ `min_margin` comes up; for a shape that
    /// does not [require closure](Shape::requires_closure), the first draw (margin 0).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Result<SampledGrasp, String> {
        self.validate()?;
        for rejected in 0..self.max_draws {
            let grasp = self.draw_valid(rng)?;
            if !self.shape.requires_closure() {
                return Ok(SampledGrasp {
                    grasp,
                    margin: 0.0,
                    rejected,
                });
            }
            let test = force_closure(&grasp).map_err(|e| e.to_string())?;
            if test.force_closure && test.margin >= self.min_margin {
                return Ok(SampledGrasp {
                    grasp,
                    margin: test.margin,
                    rejected,
                });
            }
        }
        Err(format!(
            "no force-closure grasp with margin ≥ {} in {} draws of {} contacts",
            self.min_margin, self.max_draws, self.contacts
        ))
    }

    /// `count` grasps from one seed.
    pub fn sample_many(&self, seed: u64, count: usize) -> Result<Vec<SampledGrasp>, String> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..count).map(|_| self.sample(&mut rng)).collect()
    }
}

/// `count` required wrenches whose scaled form is uniform on the unit sphere of the grasp's
/// scaled wrench space (docs/method.md §9), returned in grasp units.
pub fn wrench_directions<R: Rng + ?Sized>(grasp: &Grasp, count: usize, rng: &mut R) -> Vec<Wrench> {
    let frame = grasp.frame();
    (0..count)
        .map(|_| frame.to_grasp_units(&unit_wrench(rng)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_grasps() {
        let s = GraspSampler::default();
        let a = s.sample_many(7, 3).unwrap();
        let b = s.sample_many(7, 3).unwrap();
        assert_eq!(a, b);
        let c = s.sample_many(8, 3).unwrap();
        assert_ne!(a[0].grasp, c[0].grasp);
    }

    #[test]
    fn contacts_lie_on_the_surface_with_inward_normals() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for shape in [
            Shape::Sphere { radius: 2.0 },
            Shape::Box {
                half_extents: [1.0, 0.5, 0.2],
            },
            Shape::Cylinder {
                radius: 0.5,
                half_height: 1.5,
            },
            Shape::Ellipsoid {
                semi_axes: [1.0, 0.5, 0.25],
            },
            Shape::PressedFromAbove { radius: 2.0 },
            Shape::HeldFromBelow { radius: 2.0 },
            Shape::Planar { radius: 2.0 },
        ] {
            for _ in 0..200 {
                let (p, n) = shape.sample(&mut rng);
                assert!((n.norm() - 1.0).abs() < 1e-12);
                // Inward: moving along n from the surface point goes inside.
                let inside = p + n * 1e-3;
                // The caps lie within 35° of ±z, the equator in z = 0.
                let cap = 35f64.to_radians().cos() - 1e-12;
                let on_surface = match shape {
                    Shape::Sphere { radius } => (p.norm() - radius).abs() < 1e-12,
                    Shape::PressedFromAbove { radius } => {
                        (p.norm() - radius).abs() < 1e-12 && p.z / radius >= cap
                    }
                    Shape::HeldFromBelow { radius } => {
                        (p.norm() - radius).abs() < 1e-12 && -p.z / radius >= cap
                    }
                    Shape::Planar { radius } => {
                        (p.norm() - radius).abs() < 1e-12 && p.z.abs() < 1e-12
                    }
                    Shape::Box { half_extents: h } => {
                        (0..3).any(|k| (p[k].abs() - h[k]).abs() < 1e-12)
                            && (0..3).all(|k| p[k].abs() <= h[k] + 1e-12)
                    }
                    Shape::Cylinder {
                        radius,
                        half_height,
                    } => {
                        let r = p.xy().norm();
                        ((r - radius).abs() < 1e-12 && p.z.abs() <= half_height + 1e-12)
                            || ((p.z.abs() - half_height).abs() < 1e-12 && r <= radius + 1e-12)
                    }
                    Shape::Ellipsoid {
                        semi_axes: [a, b, c],
                    } => {
                        ((p.x / a).powi(2) + (p.y / b).powi(2) + (p.z / c).powi(2) - 1.0).abs()
                            < 1e-12
                    }
                };
                assert!(on_surface, "{shape:?} {p}");
                let strictly_inside = match shape {
                    Shape::Sphere { radius }
                    | Shape::PressedFromAbove { radius }
                    | Shape::HeldFromBelow { radius }
                    | Shape::Planar { radius } => inside.norm() < radius,
                    Shape::Box { half_extents: h } => (0..3).all(|k| inside[k].abs() <= h[k]),
                    Shape::Cylinder {
                        radius,
                        half_height,
                    } => inside.xy().norm() <= radius && inside.z.abs() <= half_height,
                    Shape::Ellipsoid {
                        semi_axes: [a, b, c],
                    } => {
                        (inside.x / a).powi(2) + (inside.y / b).powi(2) + (inside.z / c).powi(2)
                            < 1.0
                    }
                };
                assert!(strictly_inside, "{shape:?} {p} {n}");
            }
        }
    }

    #[test]
    fn bad_settings_are_errors_not_panics() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let cases = [
            GraspSampler {
                shape: Shape::Sphere { radius: f64::NAN },
                ..Default::default()
            },
            GraspSampler {
                shape: Shape::Box {
                    half_extents: [1.0, 0.0, 1.0],
                },
                ..Default::default()
            },
            GraspSampler {
                mu: [0.8, 0.4],
                ..Default::default()
            },
            GraspSampler {
                mu_spin: [-0.1, 0.1],
                ..Default::default()
            },
            GraspSampler {
                hard_fraction: 1.5,
                ..Default::default()
            },
            GraspSampler {
                contacts: 0,
                ..Default::default()
            },
            GraspSampler {
                max_draws: 0,
                ..Default::default()
            },
            GraspSampler {
                min_margin: f64::INFINITY,
                ..Default::default()
            },
        ];
        for sampler in cases {
            let err = sampler.draw(&mut rng).unwrap_err();
            assert_eq!(sampler.sample(&mut rng).unwrap_err(), err);
            assert_eq!(sampler.sample_many(1, 2).unwrap_err(), err);
        }
    }

    #[test]
    fn directions_are_unit_in_scaled_space() {
        // μ_s scaled with the radius, as the model's accepted range is relative to the size.
        let g = GraspSampler {
            shape: Shape::Sphere { radius: 250.0 },
            mu_spin: [2.5, 12.5],
            ..Default::default()
        }
        .sample_many(3, 1)
        .unwrap()
        .remove(0)
        .grasp;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for w in wrench_directions(&g, 50, &mut rng) {
            assert!((g.frame().to_scaled(&w).norm() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn ellipsoid_normals_are_perpendicular_to_the_surface() {
        // Along a tangent direction t at p, the implicit function (x/a)²+… stays 1 to second
        // order, so its gradient — the normal — is orthogonal to every tangent: check the
        // normal against a finite difference of two nearby surface points.
        let shape = Shape::Ellipsoid {
            semi_axes: [2.0, 1.0, 0.5],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let (p, n) = shape.sample(&mut rng);
            let [a, b, c] = [2.0, 1.0, 0.5];
            let u = Vector3::new(p.x / a, p.y / b, p.z / c);
            let t = u.cross(&Vector3::new(0.3, -0.2, 0.9)).normalize() * 1e-6;
            let q = Vector3::new(
                a * (u + t).normalize().x,
                b * (u + t).normalize().y,
                c * (u + t).normalize().z,
            );
            let chord = (q - p).normalize();
            assert!(n.dot(&chord).abs() < 1e-4, "{p} {n} {chord}");
        }
    }

    #[test]
    fn ellipsoid_points_are_uniform_by_area() {
        // A flat spheroid (c ≪ a = b) parametrized by s = z/c ∈ [−1, 1] and the angle φ:
        // x = (a√(1−s²) cos φ, a√(1−s²) sin φ, c s), with area element a·√(a²s² + c²(1 − s²))
        // ds dφ. Compare the fraction of sampled points with |s| > 1/2 against that element
        // integrated numerically (a sampler uniform on the sphere instead would put 1/2 there).
        let [a, c] = [1.0_f64, 0.2_f64];
        let shape = Shape::Ellipsoid {
            semi_axes: [a, a, c],
        };
        let density = |s: f64| (a * a * s * s + c * c * (1.0 - s * s)).sqrt();
        let integrate = |lo: f64, hi: f64| {
            let n = 20_000;
            (0..n)
                .map(|k| {
                    density(lo + (hi - lo) * (k as f64 + 0.5) / n as f64) * (hi - lo) / n as f64
                })
                .sum::<f64>()
        };
        let expected = integrate(0.5, 1.0) / integrate(0.0, 1.0);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let n = 40_000;
        let hits = (0..n)
            .filter(|_| (shape.sample(&mut rng).0.z / c).abs() > 0.5)
            .count();
        let fraction = hits as f64 / n as f64;
        // Binomial standard error ≈ 0.0025: a 4σ band.
        assert!(
            (fraction - expected).abs() < 0.01,
            "{fraction} vs {expected}"
        );
    }

    #[test]
    fn bad_shape_dimensions_are_errors() {
        let s = GraspSampler {
            shape: Shape::Ellipsoid {
                semi_axes: [1.0, 0.0, 1.0],
            },
            ..Default::default()
        };
        assert!(s.validate().unwrap_err().contains("shape semi_axes"));
    }

    /// Benchmarks and committed results name their grasps by seed: the draws of the shapes that
    /// existed before the ellipsoid must stay bit-identical.
    #[test]
    fn existing_shapes_draw_the_same_grasps_for_the_same_seed() {
        let expected = [
            (
                [
                    0.6386415825714153,
                    0.0028617235545554775,
                    0.7694990185497155,
                ],
                0.7908330921796711,
                0.021145895786667757,
                0,
            ),
            (
                [-0.7492613896487297, 0.06451097268818817, -0.4],
                0.6314085651801369,
                0.0,
                9,
            ),
            (
                [-0.4307766148909344, 0.25383362279869, 0.9582118505839836],
                0.0,
                0.0,
                0,
            ),
        ];
        let shapes = [
            Shape::Sphere { radius: 1.0 },
            Shape::Box {
                half_extents: [1.0, 0.6, 0.4],
            },
            Shape::Cylinder {
                radius: 0.5,
                half_height: 1.0,
            },
        ];
        for (shape, (position, mu, mu_spin, rejected)) in shapes.into_iter().zip(expected) {
            let sampler = GraspSampler {
                shape,
                normal_noise: 0.2,
                hard_fraction: 0.3,
                frictionless_fraction: 0.1,
                ..Default::default()
            };
            let g = sampler.sample_many(11, 2).unwrap();
            let c = &g[1].grasp.contacts()[2];
            let p: [f64; 3] = c.position().into();
            assert_eq!(
                (p, c.mu(), c.mu_spin(), g[1].rejected),
                (position, mu, mu_spin, rejected),
                "{shape:?}"
            );
        }
    }
}
