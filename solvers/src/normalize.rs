//! Wrench normalization: the one place a caller's wrench is brought to unit scale before any
//! method works on it, and its answer brought back.
//!
//! σ*, the forces and the certified bounds are positively homogeneous in the wrench
//! (`σ*(t d) = t σ*(d)` for `t > 0`), and a certificate direction does not depend on `t` at all.
//! So every method solves `d' = 2⁻ᵏ d`, with `k` chosen so that the largest component of the
//! *scaled* wrench (`WrenchFrame`: forces, torques about the centroid over `L`) lies in `[1, 2)`,
//! and the answer is multiplied by `2ᵏ`. Powers of two make both steps exact, and no norm of the
//! caller's wrench is ever squared: a wrench of 1e-200 or 1e200 is solved exactly as the unit
//! wrench of its direction is (issue 16: the squared norm of a wrench below 1e-162 underflowed to
//! `σ = 0`, above 1e154 overflowed to NaN). The grasp-unit wrench is divided first by its own
//! largest component, so that the frame change cannot overflow either.
//!
//! The accepted range is stated, not implied: a non-zero wrench whose scaled largest component is
//! outside [`WRENCH_RANGE`] is an error, since its forces would leave the normal range of `f64`
//! (subnormal forces lose the digits `verify` checks; forces near `f64::MAX` overflow σ). Every
//! answer then passes `Solution::seal`, which makes a `solved` status with a NaN or infinite σ,
//! bound or force impossible, a `solved` status outside its accuracy impossible (it becomes
//! `approximate`), and gives every infeasibility certificate unit length.

use crate::model::Wrench;
use crate::oracle::WrenchSet;
use crate::solution::{Solution, SolverError, check_wrench};

/// The accepted magnitudes of a non-zero wrench's largest scaled component (forces, and torques
/// about the contact centroid divided by the grasp's size `L`), and of that component times `L`
/// (the scale of spin moments and torques in grasp units).
pub const WRENCH_RANGE: std::ops::RangeInclusive<f64> = 1e-280..=1e280;

/// `x · 2ᵉ`, exact whenever the result is a normal number (in steps of at most `2⁹⁰⁰`, since `2ᵉ`
/// alone overflows for `|e| > 1023`; a step never takes a normal `x` through the subnormals
/// unless the result is one).
pub(crate) fn times_pow2(mut x: f64, mut e: i32) -> f64 {
    const STEP: i32 = 900;
    while e > STEP {
        x *= 2f64.powi(STEP);
        e -= STEP;
    }
    while e < -STEP {
        x *= 2f64.powi(-STEP);
        e += STEP;
    }
    x * 2f64.powi(e)
}

/// The exponent `k` with `2ᵏ ≤ x < 2ᵏ⁺¹` (up to one for rounding of the logarithm), for a
/// positive finite `x`.
fn exponent(x: f64) -> i32 {
    x.log2().floor() as i32
}

fn largest(w: &Wrench) -> f64 {
    w.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// A wrench brought to unit scale, and how to bring its answer back.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Normalized {
    /// `2⁻ᵏ w` in grasp units; its scaled image has its largest component in about `[1, 2)`.
    pub wrench: Wrench,
    exponent: i32,
}

impl Normalized {
    /// Checks `wrench` (finite, within [`WRENCH_RANGE`] for `set`) and normalizes it. The zero
    /// wrench is kept as it is.
    pub fn new(set: &WrenchSet, wrench: &Wrench) -> Result<Normalized, SolverError> {
        check_wrench(wrench)?;
        let first = largest(wrench);
        if first == 0.0 {
            return Ok(Normalized {
                wrench: *wrench,
                exponent: 0,
            });
        }
        let k1 = -exponent(first);
        let w1 = wrench.map(|x| times_pow2(x, k1));
        let scaled = largest(&set.scale_wrench(&w1));
        let length = set.grasp().frame().length;
        // Far inside the range no logarithm is needed: with `|k1| ≤ 700` (a factor of at most
        // 5.3e210), `scaled` within 1e±50 and `L` within 1e±10, the magnitude `scaled · 2^-k1`
        // and its product with `L` lie within 1e±271, nine orders inside WRENCH_RANGE — far more
        // than the rounding of the logarithms below, so both tests agree there.
        let well_inside =
            k1.abs() <= 700 && (1e-50..=1e50).contains(&scaled) && (1e-10..=1e10).contains(&length);
        if !well_inside {
            // The true scaled magnitude is `scaled · 2^-k1`, compared in logarithms so that it
            // cannot overflow here either.
            let log = scaled.log10() - f64::from(k1) * std::f64::consts::LOG10_2;
            let (lo, hi) = (WRENCH_RANGE.start().log10(), WRENCH_RANGE.end().log10());
            // Forces are reported in grasp units, where spin moments (and torques) are `L` times
            // their scaled values: those must be in range too.
            let length = length.log10();
            let in_range = |x: f64| (lo..=hi).contains(&x);
            if !(scaled > 0.0 && scaled.is_finite() && in_range(log) && in_range(log + length)) {
                return Err(SolverError::WrenchOutOfRange {
                    wrench: (*wrench).into(),
                    magnitude: log,
                });
            }
        }
        let k2 = -exponent(scaled);
        Ok(Normalized {
            wrench: w1.map(|x| times_pow2(x, k2)),
            exponent: -(k1 + k2),
        })
    }

    /// Brings the answer for [`Normalized::wrench`] back to the caller's wrench (σ, bounds and
    /// forces times `2ᵏ`; certificates are directions and stay), then seals it
    /// ([`Solution::seal`]: `solved` only within `accuracy`, the method's requested tolerance
    /// or stated accuracy; certificates of unit length with their closest contact, on `set`).
    pub fn restore(&self, set: &WrenchSet, accuracy: f64, out: &mut Solution) {
        let e = self.exponent;
        if e != 0 {
            let scale = |x: &mut f64| *x = times_pow2(*x, e);
            for x in [&mut out.sigma, &mut out.lower_bound, &mut out.upper_bound]
                .into_iter()
                .flatten()
            {
                scale(x);
            }
            for c in &mut out.contacts {
                scale(&mut c.normal_force);
                c.tangential.iter_mut().for_each(scale);
                scale(&mut c.spin);
                c.force.iter_mut().for_each(scale);
            }
        }
        out.seal(set, accuracy);
    }

    /// A value of the normalized problem (a trace's bound) in the caller's scale.
    pub fn restore_value(&self, x: f64) -> f64 {
        times_pow2(x, self.exponent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powers_of_two_scale_exactly_across_the_whole_range() {
        assert_eq!(times_pow2(3.0, 1074 + 1), f64::INFINITY);
        assert_eq!(times_pow2(1.0, -1074), 5e-324);
        assert_eq!(times_pow2(times_pow2(0.7, -1000), 1000), 0.7);
        assert_eq!(times_pow2(times_pow2(0.7, 1000), -1000), 0.7);
        assert_eq!(times_pow2(times_pow2(5e-324, 2000), -2000), 5e-324);
        assert_eq!(times_pow2(f64::MAX, -2000).log2().round(), 1024.0 - 2000.0);
        for x in [5e-324, 1e-310, 1e-200, 1.0, 1e200, f64::MAX] {
            let k = exponent(x);
            let m = times_pow2(x, -k);
            assert!(
                (1.0..2.0 + 1e-15).contains(&m) || (0.5..1.0).contains(&m),
                "{x}: {m}"
            );
        }
    }

    #[test]
    fn a_solved_answer_with_a_non_finite_number_is_sealed_as_a_failure() {
        use crate::model::ContactForce;
        use crate::solution::Status;
        let force = ContactForce {
            normal_force: 1.0,
            tangential: [0.0; 2],
            spin: 0.0,
            force: [1.0, 0.0, 0.0],
        };
        let grasp = crate::model::Grasp::new(vec![
            crate::model::Contact::new(0, [0.0; 3], [0.0, 0.0, 1.0], 0.5, 0.0).unwrap(),
        ])
        .unwrap();
        let set = WrenchSet::new(&grasp, crate::model::Magnitude::NormalSum);
        for (sigma, lower, upper, normal_force) in [
            (f64::NAN, 1.0, 1.0, 1.0),
            (f64::INFINITY, 1.0, f64::INFINITY, 1.0),
            (1.0, f64::NAN, 1.0, 1.0),
            (1.0, 1.0, 1.0, f64::INFINITY),
        ] {
            let mut out = Solution::with_status(Status::Solved);
            out.sigma = Some(sigma);
            out.lower_bound = Some(lower);
            out.upper_bound = Some(upper);
            out.contacts = vec![ContactForce {
                normal_force,
                ..force
            }];
            Normalized {
                wrench: Wrench::zeros(),
                exponent: 3,
            }
            .restore(&set, 1e-6, &mut out);
            let finite = |x: Option<f64>| x.is_none_or(f64::is_finite);
            assert!(finite(out.sigma) && finite(out.lower_bound) && finite(out.upper_bound));
            let bad = !sigma.is_finite() || !normal_force.is_finite();
            assert_eq!(out.status == Status::NumericalFailure, bad, "{out:?}");
        }
    }
}
