//! The Rust calls the Python API wraps, timed from Rust, for `bench/bench.py` to compare the
//! Python calls with in the same process and run (private: `graspforce._native._rust_*`).
//!
//! * [`rust_solve_loop`] — `PreparedGrasp::solve_into` over the wrenches, one after another, on
//!   the solver's own prepared method (the call `Solver.solve` makes).
//! * [`rust_batch`] — a batch as a Rust program writes it with rayon: chunks of wrenches into a
//!   `Vec<Solution>` the caller owns, each chunk on its thread's prepared copy (copies prepared
//!   before the clock starts, as `solve_many`'s are kept across calls).

use std::time::Instant;

use grasp_solvers::{Solution, Status, Wrench};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::solver::{PySolver, Slot, lock, pool, read_wrenches};
use crate::solver_error;

fn wrench_rows(wrenches: &Bound<'_, PyAny>) -> PyResult<Vec<Wrench>> {
    let input = read_wrenches(wrenches)?;
    let ws = input.as_slice()?;
    Ok(ws.chunks_exact(6).map(Wrench::from_column_slice).collect())
}

/// Seconds per `solve_into` call, the mean over the wrenches, once per repeat.
#[pyfunction]
#[pyo3(name = "_rust_solve_loop")]
pub fn rust_solve_loop(
    py: Python<'_>,
    solver: &Bound<'_, PySolver>,
    wrenches: &Bound<'_, PyAny>,
    repeats: usize,
) -> PyResult<Vec<f64>> {
    let ws = wrench_rows(wrenches)?;
    if ws.is_empty() {
        return Err(PyValueError::new_err("no wrenches"));
    }
    let this = solver.get();
    py.detach(|| {
        let mut slot = lock(&this.cold);
        let Slot { prepared, out } = &mut *slot;
        let mut per_call = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let start = Instant::now();
            for w in &ws {
                prepared.solve_into(std::hint::black_box(w), out)?;
                std::hint::black_box(&*out);
            }
            per_call.push(start.elapsed().as_secs_f64() / ws.len() as f64);
        }
        Ok(per_call)
    })
    .map_err(solver_error)
}

/// Seconds of one batch of `wrenches` on `threads` threads, once per repeat (the output
/// `Vec<Solution>` is allocated before the first and reused, so from the second repeat on the
/// batch allocates nothing, as a Rust control loop's would).
#[pyfunction]
#[pyo3(name = "_rust_batch")]
pub fn rust_batch(
    py: Python<'_>,
    solver: &Bound<'_, PySolver>,
    wrenches: &Bound<'_, PyAny>,
    threads: usize,
    repeats: usize,
) -> PyResult<Vec<f64>> {
    let ws = wrench_rows(wrenches)?;
    let this = solver.get();
    if threads == 0 {
        return Err(PyValueError::new_err("threads must be at least 1"));
    }
    // The same pool `solve_many` runs on (its threads already started).
    let pool = pool(threads).map_err(PyValueError::new_err)?;
    py.detach(|| {
        let workers = this.take_workers(threads)?;
        let mut out: Vec<Solution> =
            vec![Solution::with_status(Status::NumericalFailure); ws.len()];
        let mut seconds = Vec::with_capacity(repeats);
        let mut result = Ok(());
        for _ in 0..repeats {
            let start = Instant::now();
            let mut run = || {
                out.par_chunks_mut(64)
                    .zip(ws.par_chunks(64))
                    .try_for_each(|(answers, chunk)| {
                        let index = rayon::current_thread_index().unwrap_or(0) % workers.len();
                        let mut slot = lock(&workers[index]);
                        for (a, w) in answers.iter_mut().zip(chunk) {
                            slot.prepared.solve_into(w, a)?;
                        }
                        Ok(())
                    })
            };
            result = match &pool {
                Some(p) => p.install(&mut run),
                None => run(),
            };
            seconds.push(start.elapsed().as_secs_f64());
            std::hint::black_box(&out);
        }
        this.give_back(workers);
        result.map(|()| seconds)
    })
    .map_err(solver_error)
}
