//! The random draws every generator shares: a number uniform in an interval, a direction uniform
//! on the unit sphere of R³ and of R⁶. [`crate::random`], [`crate::stress`], the hierarchy's
//! probes and the workbench's datasets draw through these, so one seed means the same stream of
//! directions everywhere.
//!
//! Directions on the 5-sphere are normalized Gaussian vectors (Box–Muller), uniform by the
//! rotation invariance of the Gaussian; on the 2-sphere, `z` uniform in [−1, 1] and the azimuth
//! uniform in [0, 2π) (Archimedes' hat-box theorem).

use std::f64::consts::PI;

use nalgebra::Vector3;
use rand::{Rng, RngExt};

use crate::model::Wrench;

/// Uniform in `[lo, hi]`.
pub fn uniform<R: Rng + ?Sized>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// A standard normal draw (Box–Muller; `1 − U` keeps the logarithm's argument in (0, 1]).
fn gaussian<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

/// A direction uniform on the unit sphere of R³.
pub fn unit_vector3<R: Rng + ?Sized>(rng: &mut R) -> Vector3<f64> {
    let z = uniform(rng, -1.0, 1.0);
    let phi = uniform(rng, 0.0, 2.0 * PI);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A direction uniform on the unit sphere of R⁶ (Gaussian components, normalized).
pub fn unit_wrench<R: Rng + ?Sized>(rng: &mut R) -> Wrench {
    loop {
        let w = Wrench::from_fn(|_, _| gaussian(rng));
        let n = w.norm();
        if n > 1e-12 {
            return w / n;
        }
    }
}
