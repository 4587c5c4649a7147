//! The order statistics the figures draw (the results folder itself is read by [`crate::results::Results`]): medians
//! with p10 and p90 (nearest rank, [`crate::stats`]) of a set of samples, and of step-indexed
//! sequences (convergence traces, build traces) aligned on their step.
//!
//! A sequence that ended before step k contributes its last value at k ([`by_step`]): a solve that
//! stopped has that answer for any larger budget, and a build that reached its target is the
//! hierarchy any larger insertion budget gives. Missing values before a sequence's first one
//! (no certified gap yet) count as +∞, so a median is drawn only once half of the samples have a
//! value.

use crate::stats::quantile;

use super::canvas::Point;

/// p10, median and p90 of `values` (NaNs left out); `None` when there are none.
pub fn spread(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64, f64)> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return None;
    }
    Some((
        quantile(&mut v, 0.1),
        quantile(&mut v, 0.5),
        quantile(&mut v, 0.9),
    ))
}

/// A point at `x` with the median of `values` and their p10–p90 range.
pub fn point(x: f64, values: impl IntoIterator<Item = f64>) -> Option<Point> {
    let v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
    let n = v.len();
    let (lo, mid, hi) = spread(v)?;
    Some(Point {
        x,
        y: mid,
        y_range: Some((lo, hi)),
        x_range: None,
        n,
    })
}

/// A point at the medians of `xs` and of `ys`, with both p10–p90 ranges.
pub fn point2(xs: &[f64], ys: &[f64]) -> Option<Point> {
    let (xlo, xmid, xhi) = spread(xs.iter().copied())?;
    let mut p = point(xmid, ys.iter().copied())?;
    p.x_range = Some((xlo, xhi));
    Some(p)
}

/// Medians and p10–p90 of step-indexed sequences, at each integer x from `from` to the largest x
/// of any sequence: each sequence `[(x, y)]` (x increasing) contributes at `k` the `y` of its
/// last point with `x ≤ k`, or +∞ before its first point. Points whose median is not finite are
/// left out.
pub fn by_step(sequences: &[Vec<(f64, f64)>], from: usize) -> Vec<Point> {
    let last = sequences
        .iter()
        .filter_map(|s| s.last().map(|p| p.0))
        .fold(f64::NEG_INFINITY, f64::max);
    if !last.is_finite() || last < from as f64 {
        return Vec::new();
    }
    let mut cursor = vec![0usize; sequences.len()];
    let mut out = Vec::new();
    let mut values = Vec::with_capacity(sequences.len());
    for k in from..=last as usize {
        let kf = k as f64;
        values.clear();
        for (s, c) in sequences.iter().zip(cursor.iter_mut()) {
            while *c < s.len() && s[*c].0 <= kf {
                *c += 1;
            }
            values.push(if *c == 0 { f64::INFINITY } else { s[*c - 1].1 });
        }
        if let Some(p) = point(kf, values.iter().copied())
            && p.y.is_finite()
        {
            out.push(p);
        }
    }
    out
}

/// Medians of `(x, y)` along step-indexed sequences `[(k, x, y)]` (k increasing), at each integer
/// k from `from` to the largest: each sequence contributes its last entry with step ≤ k, as in
/// [`by_step`]; one without an entry yet is left out of x and counts +∞ in y. Each point is at
/// the median x and the median y, without ranges; points whose median y is not finite are left
/// out.
pub fn by_step_pairs(sequences: &[Vec<(f64, f64, f64)>], from: usize) -> Vec<Point> {
    let last = sequences
        .iter()
        .filter_map(|s| s.last().map(|p| p.0))
        .fold(f64::NEG_INFINITY, f64::max);
    if !last.is_finite() || last < from as f64 {
        return Vec::new();
    }
    let mut cursor = vec![0usize; sequences.len()];
    let mut out = Vec::new();
    for k in from..=last as usize {
        let kf = k as f64;
        let mut xs = Vec::with_capacity(sequences.len());
        let mut ys = Vec::with_capacity(sequences.len());
        for (s, c) in sequences.iter().zip(cursor.iter_mut()) {
            while *c < s.len() && s[*c].0 <= kf {
                *c += 1;
            }
            if *c == 0 {
                ys.push(f64::INFINITY);
            } else {
                xs.push(s[*c - 1].1);
                ys.push(s[*c - 1].2);
            }
        }
        let (Some((_, x, _)), Some((_, y, _))) = (spread(xs), spread(ys)) else {
            continue;
        };
        if y.is_finite() {
            out.push(Point {
                n: sequences.len(),
                ..Point::at(x, y)
            });
        }
    }
    out
}

/// The rows' values of `f` where present.
pub fn values<'a, T: 'a>(
    items: impl IntoIterator<Item = &'a T>,
    f: impl Fn(&T) -> Option<f64>,
) -> Vec<f64> {
    items.into_iter().filter_map(f).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_nearest_rank() {
        let (lo, mid, hi) = spread((1..=10).map(f64::from)).unwrap();
        assert_eq!((lo, mid, hi), (1.0, 5.0, 9.0));
        assert!(spread([f64::NAN]).is_none());
    }

    #[test]
    fn by_step_carries_finished_sequences_forward() {
        // Three traces: one finishes at step 2, one has no value until step 2, one runs to 4.
        let seqs = vec![
            vec![(1.0, 1.0), (2.0, 0.1)],
            vec![(2.0, 0.5), (3.0, 0.05)],
            vec![(1.0, 2.0), (2.0, 1.0), (3.0, 0.5), (4.0, 0.01)],
        ];
        let p = by_step(&seqs, 1);
        // k = 1: values 1, ∞, 2 → median 2, p90 ∞.
        assert_eq!(p[0].x, 1.0);
        assert_eq!(p[0].y, 2.0);
        assert_eq!(p[0].y_range.unwrap().1, f64::INFINITY);
        // k = 4: 0.1 (carried), 0.05 (carried), 0.01.
        let last = p.last().unwrap();
        assert_eq!((last.x, last.y), (4.0, 0.05));
        assert_eq!(last.y_range, Some((0.01, 0.1)));
        assert_eq!(last.n, 3);
    }

    #[test]
    fn by_step_pairs_moves_along_both_medians() {
        // Two solves: (k, time, error).
        let seqs = vec![
            vec![(1.0, 1.0, 0.5), (2.0, 2.0, 0.1)],
            vec![(1.0, 3.0, 0.4), (2.0, 4.0, 0.2), (3.0, 5.0, 0.01)],
        ];
        let p = by_step_pairs(&seqs, 1);
        assert_eq!(p.len(), 3);
        // Nearest-rank median of two values is the smaller.
        assert_eq!((p[0].x, p[0].y), (1.0, 0.4));
        // k = 3: the first solve carried at (2, 0.1).
        assert_eq!((p[2].x, p[2].y), (2.0, 0.01));
    }
}
