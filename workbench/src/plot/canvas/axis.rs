//! Axes: the fitted range, linear or logarithmic, and the ticks and their labels — plain
//! arithmetic, no plotters, so that it is tested on its own.

/// A linear or logarithmic axis over `[min, max]` (data units; positive for a log axis).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// What is on the axis, with its unit: `query time (µs)`.
    pub label: String,
    /// Logarithmic (base 10).
    pub log: bool,
    /// Smallest value shown.
    pub min: f64,
    /// Largest value shown.
    pub max: f64,
    /// Labelled ticks at these values (data units) instead of the automatic ones: for an axis
    /// of a few discrete settings (4, 8, 16, 32 generators).
    pub marks: Option<Vec<f64>>,
}

/// How an axis chooses its scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScaleChoice {
    /// Logarithmic when the positive data span more than two decades.
    Auto,
    /// Always linear.
    Linear,
    /// Always logarithmic (non-positive values are left out).
    Log,
}

impl Axis {
    /// An axis holding every finite value of `values` (non-positive ones too on a linear axis),
    /// with a little room at both ends.
    pub fn fit(label: &str, values: impl IntoIterator<Item = f64>, scale: ScaleChoice) -> Axis {
        let values: Vec<f64> = values.into_iter().filter(|v| v.is_finite()).collect();
        let positive: Vec<f64> = values.iter().copied().filter(|v| *v > 0.0).collect();
        let (pmin, pmax) = min_max(&positive);
        let log = match scale {
            ScaleChoice::Log => true,
            ScaleChoice::Linear => false,
            ScaleChoice::Auto => {
                positive.len() == values.len() && !positive.is_empty() && pmax / pmin > 100.0
            }
        };
        if log {
            let (lo, hi) = if positive.is_empty() {
                (1.0, 10.0)
            } else {
                (pmin, pmax)
            };
            // A tenth of a decade of room, and at least a factor 2 of range.
            let (mut a, mut b) = (lo.log10() - 0.06, hi.log10() + 0.06);
            if b - a < 0.3 {
                let mid = 0.5 * (a + b);
                a = mid - 0.15;
                b = mid + 0.15;
            }
            Axis {
                label: label.into(),
                log: true,
                min: 10f64.powf(a),
                max: 10f64.powf(b),
                marks: None,
            }
        } else {
            let (lo, hi) = if values.is_empty() {
                (0.0, 1.0)
            } else {
                min_max(&values)
            };
            // Quantities that start at zero (counts, times) keep zero in view.
            let lo = if lo >= 0.0 && lo <= 0.35 * hi {
                0.0
            } else {
                lo
            };
            let span = if hi > lo { hi - lo } else { hi.abs().max(1.0) };
            Axis {
                label: label.into(),
                log: false,
                min: if lo == 0.0 { 0.0 } else { lo - 0.04 * span },
                max: hi + 0.04 * span,
                marks: None,
            }
        }
    }

    /// This axis with its labelled ticks at `marks` (the ones inside its range).
    pub fn marked(mut self, marks: impl IntoIterator<Item = f64>) -> Axis {
        let mut m: Vec<f64> = marks
            .into_iter()
            .filter(|v| *v >= self.min && *v <= self.max && self.to_draw(*v).is_some())
            .collect();
        m.sort_by(f64::total_cmp);
        m.dedup();
        self.marks = Some(m);
        self
    }

    /// This axis with the range widened to hold `[lo, hi]`.
    pub fn including(mut self, lo: f64, hi: f64) -> Axis {
        self.min = self.min.min(lo);
        self.max = self.max.max(hi);
        self
    }

    /// A data value in drawing coordinates (log10 on a log axis); `None` off a log axis's domain.
    pub fn to_draw(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        if self.log {
            (v > 0.0).then(|| v.log10())
        } else {
            Some(v)
        }
    }

    /// The drawing range.
    pub(super) fn draw_range(&self) -> (f64, f64) {
        if self.log {
            (self.min.log10(), self.max.log10())
        } else {
            (self.min, self.max)
        }
    }

    /// Labelled ticks and light grid lines, in drawing coordinates.
    pub fn ticks(&self) -> (Vec<f64>, Vec<f64>) {
        let (a, b) = self.draw_range();
        if let Some(marks) = &self.marks {
            let bold: Vec<f64> = marks.iter().filter_map(|v| self.to_draw(*v)).collect();
            return (bold, Vec::new());
        }
        if self.log {
            log_ticks(a, b)
        } else {
            let step = nice_step((b - a) / 5.0);
            let mut bold = Vec::new();
            let mut light = Vec::new();
            let first = (a / step).ceil() as i64;
            let last = (b / step).floor() as i64;
            for k in first..=last {
                bold.push(k as f64 * step);
            }
            let half = step / 2.0;
            let first = (a / half).ceil() as i64;
            let last = (b / half).floor() as i64;
            for k in first..=last {
                if k % 2 != 0 {
                    light.push(k as f64 * half);
                }
            }
            (bold, light)
        }
    }

    /// The text of a tick at drawing coordinate `t`.
    pub fn tick_label(&self, t: f64) -> String {
        if self.marks.is_some() {
            return plain(if self.log { 10f64.powf(t) } else { t });
        }
        if self.log {
            let v = 10f64.powf(t);
            let (lo, hi) = (self.min, self.max);
            // Plain numbers where every tick is a readable decimal, powers of ten otherwise.
            if lo >= 1e-3 && hi <= 2e5 {
                plain(v)
            } else {
                let e = t.round();
                if (t - e).abs() < 1e-9 {
                    format!("10{}", superscript(e as i64))
                } else {
                    let mantissa = v / 10f64.powf(t.floor());
                    format!("{:.0}·10{}", mantissa, superscript(t.floor() as i64))
                }
            }
        } else {
            plain(t)
        }
    }
}

pub(super) fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

/// 1, 2 or 5 × a power of ten, near `raw`.
pub fn nice_step(raw: f64) -> f64 {
    if !(raw > 0.0) || !raw.is_finite() {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let n = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    n * p
}

/// Ticks of a log axis over `[a, b]` (log10 units): powers of ten, every other or third one over
/// long spans; 2 and 5 between them over spans under two decades; 2…9 as light lines.
pub(super) fn log_ticks(a: f64, b: f64) -> (Vec<f64>, Vec<f64>) {
    let span = b - a;
    let every = if span > 14.0 {
        3
    } else if span > 7.0 {
        2
    } else {
        1
    };
    let mut bold = Vec::new();
    let mut light = Vec::new();
    let first = a.floor() as i64;
    let last = b.ceil() as i64;
    for e in first..=last {
        let t = e as f64;
        if t >= a - 1e-9 && t <= b + 1e-9 {
            if e.rem_euclid(every) == 0 {
                bold.push(t);
            } else {
                light.push(t);
            }
        }
        for m in 2..10 {
            let u = t + (m as f64).log10();
            if u < a || u > b {
                continue;
            }
            if span < 2.0 && (m == 2 || m == 5) {
                bold.push(u);
            } else if every == 1 {
                light.push(u);
            }
        }
    }
    bold.sort_by(f64::total_cmp);
    if bold.len() < 2 {
        // Less than a decade without a 2 or 5 inside: label the ends' neighbours too.
        for m in [1.0f64, 2.0, 3.0, 5.0] {
            let base = a.floor();
            for t in [base + m.log10(), base + 1.0 + m.log10()] {
                if t >= a && t <= b && !bold.iter().any(|x| (x - t).abs() < 1e-9) {
                    bold.push(t);
                }
            }
        }
        bold.sort_by(f64::total_cmp);
    }
    (bold, light)
}

/// A number as a tick label: no trailing zeros, no exponent for everyday magnitudes.
pub fn plain(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-4..1e6).contains(&a) {
        let e = a.log10().floor() as i64;
        let m = v / 10f64.powi(e as i32);
        if (m - m.round()).abs() < 1e-6 {
            return format!("{}·10{}", m.round(), superscript(e));
        }
        return format!("{m:.1}·10{}", superscript(e));
    }
    let digits = if a >= 100.0 {
        0
    } else {
        // Enough decimals for two significant digits.
        (1 - a.log10().floor() as i64).clamp(0, 6) as usize
    };
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// `-6` as `⁻⁶`.
pub fn superscript(e: i64) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).expect("a digit") as usize]);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_axis_only_where_the_data_span_decades() {
        let a = Axis::fit("t", [1.0, 3.0, 50.0], ScaleChoice::Auto);
        assert!(!a.log, "{a:?}");
        let a = Axis::fit("t", [1.0, 3.0, 500.0], ScaleChoice::Auto);
        assert!(a.log && a.min < 1.0 && a.max > 500.0, "{a:?}");
        // A zero cannot go on a log axis: the scale stays linear.
        let a = Axis::fit("t", [0.0, 1e-6, 1.0], ScaleChoice::Auto);
        assert!(!a.log, "{a:?}");
    }

    #[test]
    fn log_ticks_are_powers_of_ten_labelled_readably() {
        let a = Axis::fit("gap", [1e-9, 1.0], ScaleChoice::Log);
        let (bold, _) = a.ticks();
        let labels: Vec<String> = bold.iter().map(|t| a.tick_label(*t)).collect();
        // Nine decades: every other power is labelled (the others are light grid lines).
        assert_eq!(labels, ["10⁻⁸", "10⁻⁶", "10⁻⁴", "10⁻²", "10⁰"], "{a:?}");
        let a = Axis::fit("µs", [0.5, 400.0], ScaleChoice::Log);
        let (bold, _) = a.ticks();
        let labels: Vec<String> = bold.iter().map(|t| a.tick_label(*t)).collect();
        assert_eq!(labels, ["1", "10", "100"], "{a:?}");
        // Under two decades, 2 and 5 are labelled too.
        let a = Axis::fit("µs", [1.5, 40.0], ScaleChoice::Log);
        let (bold, _) = a.ticks();
        let labels: Vec<String> = bold.iter().map(|t| a.tick_label(*t)).collect();
        assert_eq!(labels, ["2", "5", "10", "20"], "{a:?}");
    }

    #[test]
    fn linear_ticks_are_round_numbers() {
        let a = Axis::fit("k", [0.0, 37.0], ScaleChoice::Auto);
        let (bold, _) = a.ticks();
        let labels: Vec<String> = bold.iter().map(|t| a.tick_label(*t)).collect();
        assert_eq!(labels, ["0", "10", "20", "30"], "{a:?}");
        assert_eq!(plain(0.25), "0.25");
        assert_eq!(plain(1e-7), "1·10⁻⁷");
        assert_eq!(plain(2500.0), "2500");
    }
}
