//! What a solve shows while it runs: the [`Progress`] after each iteration, the [`Observer`]s
//! that watch it (none, `()`, costs nothing; [`TraceRecorder`] keeps one [`TraceRow`] per
//! iteration), and [`Counted`], the oracle wrapper that counts support calls so that no call site
//! has to.

use std::cell::Cell;
use std::time::Instant;

use crate::model::Wrench;
use crate::oracle::{SupportOracle, SupportPoint, WrenchSet};
use crate::solution::TraceRow;

/// The state after one iteration, as an [`Observer`] sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Iterations so far.
    pub iterations: usize,
    /// Oracle calls so far.
    pub oracle_calls: usize,
    /// Best certified lower bound so far (0 while none).
    pub lower_bound: f64,
    /// The current basis' upper bound `Σ λ_j` (`None` while artificial columns carry weight or
    /// the basis cone does not hold `d`).
    pub upper_bound: Option<f64>,
}

/// Sees every iteration of a solve: traces, logs, convergence curves.
pub trait Observer {
    /// Called after each iteration (and once at the end).
    fn observe(&mut self, progress: &Progress);
}

/// No observer: costs nothing.
impl Observer for () {
    #[inline]
    fn observe(&mut self, _: &Progress) {}
}

/// An observer that records a [`TraceRow`] per iteration, timed from its creation.
#[derive(Debug)]
pub struct TraceRecorder<'a> {
    rows: &'a mut Vec<TraceRow>,
    start: Instant,
}

impl<'a> TraceRecorder<'a> {
    /// Records into `rows` (cleared first), timing from now.
    pub fn new(rows: &'a mut Vec<TraceRow>) -> TraceRecorder<'a> {
        rows.clear();
        TraceRecorder {
            rows,
            start: Instant::now(),
        }
    }
}

impl Observer for TraceRecorder<'_> {
    fn observe(&mut self, p: &Progress) {
        self.rows.push(TraceRow {
            iteration: p.iterations,
            oracle_calls: p.oracle_calls,
            lower_bound: p.lower_bound,
            upper_bound: p.upper_bound,
            gap: p
                .upper_bound
                .filter(|_| p.lower_bound > 0.0)
                .map(|u| u / p.lower_bound - 1.0),
            time_us: self.start.elapsed().as_secs_f64() * 1e6,
        });
    }
}

/// An oracle that counts its calls (support points and support values alike).
pub struct Counted<'a, O: ?Sized> {
    oracle: &'a O,
    calls: Cell<usize>,
}

impl<'a, O: SupportOracle + ?Sized> Counted<'a, O> {
    /// Wraps `oracle` with a zero count.
    pub fn new(oracle: &'a O) -> Counted<'a, O> {
        Counted {
            oracle,
            calls: Cell::new(0),
        }
    }

    /// Calls so far.
    pub fn calls(&self) -> usize {
        self.calls.get()
    }
}

impl<O: SupportOracle + ?Sized> SupportOracle for Counted<'_, O> {
    fn contact_count(&self) -> usize {
        self.oracle.contact_count()
    }
    fn support_value(&self, u: &Wrench) -> f64 {
        self.calls.set(self.calls.get() + 1);
        self.oracle.support_value(u)
    }
    fn support(&self, u: &Wrench, out: &mut SupportPoint) {
        self.calls.set(self.calls.get() + 1);
        self.oracle.support(u, out)
    }
    fn resultant(&self, forces: &[[f64; 4]]) -> Wrench {
        self.oracle.resultant(forces)
    }
    fn sigma(&self, forces: &[[f64; 4]]) -> f64 {
        self.oracle.sigma(forces)
    }
    fn cone_violation(&self, forces: &[[f64; 4]]) -> f64 {
        self.oracle.cone_violation(forces)
    }
    fn fingerprint(&self) -> u64 {
        self.oracle.fingerprint()
    }
    fn as_wrench_set(&self) -> Option<&WrenchSet> {
        self.oracle.as_wrench_set()
    }
    fn note_support_value(&self) {
        self.calls.set(self.calls.get() + 1);
        self.oracle.note_support_value()
    }
}
