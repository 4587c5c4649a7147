//! `prepare`, `Solver`, `Solution`, `Batch` and `Verification`: the registry's methods from
//! Python.
//!
//! A [`PySolver`] holds one prepared method per use: one answering `solve`, one answering
//! `solve(..., warm=True)` (the registry's warm-started variant of the same method, which starts
//! from its previous answer), and a free list of prepared copies for `solve_many`'s worker
//! threads, kept across calls so that a batch allocates only its output arrays. Each copy is
//! behind its own mutex, so several Python threads may use one solver at once; the GIL is held by
//! `solve` (one call is shorter than releasing and re-taking it) and released by `solve_many`.

use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use grasp_solvers::{
    CommonSettings, ContactForce, ForceDistributor, Grasp, Hierarchy, HierarchyMethod,
    HierarchyPrepared, HierarchySettings, Magnitude, PreparedGrasp, Solution, SolverChoice,
    SolverError, SolverKind, Status, SupportOracle, Wrench, WrenchSet, verify,
};
use numpy::ndarray::{Array1, Array2};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

use crate::grasp::PyGrasp;
use crate::hierarchy::PyHierarchy;
use crate::{from_json, parse_magnitude, parse_method, settings_table, solver_error, status_code};

/// A prepared method that may move to a worker thread.
pub(crate) type Prepared = Box<dyn PreparedGrasp + Send>;

/// A prepared method with the solution it writes into.
pub(crate) struct Slot {
    pub(crate) prepared: Prepared,
    pub(crate) out: Solution,
}

impl Slot {
    fn new(prepared: Prepared) -> Slot {
        Slot {
            prepared,
            out: Solution::with_status(Status::NumericalFailure),
        }
    }
}

/// One prepared copy per worker thread of a batch, each behind its own (uncontended) mutex.
pub(crate) type Workers = Vec<Mutex<Slot>>;

/// Locks a mutex whose holder may have panicked (a panic in a solver reaches Python as
/// `PanicException`; the solver's scratch stays usable, every solve overwrites it).
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// How to prepare more copies of one solver: for the hierarchy, another query state over the
/// same shared structure; for every other method, the registry's choice prepared again.
pub(crate) enum Source {
    Hierarchy {
        hierarchy: Arc<Hierarchy>,
        settings: HierarchySettings,
    },
    Method {
        choice: SolverChoice,
        grasp: Arc<Grasp>,
        magnitude: Magnitude,
    },
}

impl Source {
    /// The registry's description of the method.
    pub(crate) fn choice(&self) -> SolverChoice {
        match self {
            Source::Hierarchy { settings, .. } => SolverChoice::Hierarchy(*settings),
            Source::Method { choice, .. } => *choice,
        }
    }

    /// Another prepared copy; `warm` asks for the registry's warm-started variant, `None` when
    /// the method has none.
    pub(crate) fn prepare(&self, warm: bool) -> Result<Option<Prepared>, SolverError> {
        let choice = if warm {
            match self.choice().warm_started() {
                Some(c) => c,
                None => return Ok(None),
            }
        } else {
            self.choice()
        };
        Ok(Some(match (self, choice) {
            (Source::Hierarchy { hierarchy, .. }, SolverChoice::Hierarchy(s)) => {
                Box::new(HierarchyPrepared::new(Arc::clone(hierarchy), s)?)
            }
            (
                Source::Method {
                    grasp, magnitude, ..
                },
                choice,
            ) => choice.prepare(grasp, *magnitude)?,
            (Source::Hierarchy { .. }, _) => unreachable!("a hierarchy's choice is a hierarchy"),
        }))
    }
}

/// A grasp prepared for one method and magnitude: answers wrenches.
///
/// Made by ``graspforce.prepare``. ``solve(wrench)`` answers one wrench, ``solve(wrench,
/// warm=True)`` answers the next wrench of a trajectory starting from the previous warm answer,
/// ``solve_many(wrenches)`` answers an ``(n, 6)`` array on worker threads with the GIL released.
/// A solver may be shared by several Python threads (``solve`` holds the GIL for its one call;
/// threads sharing ``warm=True`` share one trajectory, which changes only its speed).
#[pyclass(frozen, name = "Solver", module = "graspforce")]
pub struct PySolver {
    pub(crate) source: Source,
    pub(crate) set: WrenchSet,
    grasp: Py<PyGrasp>,
    hierarchy: PyOnceLock<Py<PyHierarchy>>,
    pub(crate) cold: Mutex<Slot>,
    warm: Mutex<Option<Slot>>,
    /// Sets of prepared copies for `solve_many`'s workers, one set taken for a call and given
    /// back after it (several when several Python threads run batches at once).
    pub(crate) spare: Mutex<Vec<Workers>>,
}

/// A wrench from a float64 array of 6 (C-contiguous) or any sequence of 6 numbers.
pub(crate) fn read_wrench(value: &Bound<'_, PyAny>) -> PyResult<Wrench> {
    if let Ok(array) = value.cast::<PyArray1<f64>>() {
        let array = array.readonly();
        let w = array.as_slice().map_err(|_| not_contiguous("wrench"))?;
        if w.len() != 6 {
            return Err(PyValueError::new_err(format!(
                "wrench must have shape (6,), got ({},)",
                w.len()
            )));
        }
        return Ok(Wrench::from_column_slice(w));
    }
    if let Ok(array) = value.cast::<PyUntypedArray>() {
        check_dtype("wrench", array)?;
        return Err(PyValueError::new_err(format!(
            "wrench must have shape (6,), got {:?}",
            array.shape()
        )));
    }
    let w: [f64; 6] = value.extract().map_err(|_| {
        PyTypeError::new_err(
            "wrench must be 6 numbers (a float64 array of shape (6,) or a sequence)",
        )
    })?;
    Ok(Wrench::from(w))
}

fn not_contiguous(name: &str) -> PyErr {
    PyValueError::new_err(format!(
        "{name} must be C-contiguous (it is a strided view); pass numpy.ascontiguousarray({name})"
    ))
}

fn check_dtype(name: &str, array: &Bound<'_, PyUntypedArray>) -> PyResult<()> {
    let dtype = array.dtype();
    if !dtype.is_equiv_to(&numpy::dtype::<f64>(array.py())) {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a float64 array, got dtype {}; pass numpy.asarray({name}, dtype=float)",
            dtype
        )));
    }
    Ok(())
}

/// An `(n, 6)` float64 C-contiguous array (numpy arrays are read in place; a list of wrenches is
/// converted once).
pub(crate) fn read_wrenches<'py>(
    value: &Bound<'py, PyAny>,
) -> PyResult<numpy::PyReadonlyArray2<'py, f64>> {
    let py = value.py();
    let array = match value.cast::<PyUntypedArray>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let np = py.import("numpy")?;
            np.call_method1("asarray", (value, np.getattr("float64")?))
                .map_err(|e| PyTypeError::new_err(format!("wrenches must be numbers: {e}")))?
                .cast_into::<PyUntypedArray>()?
        }
    };
    check_dtype("wrenches", &array)?;
    let shape = array.shape();
    if shape.len() != 2 || shape[1] != 6 {
        return Err(PyValueError::new_err(format!(
            "wrenches must have shape (n, 6), got {shape:?}"
        )));
    }
    if !array.is_c_contiguous() {
        return Err(not_contiguous("wrenches"));
    }
    Ok(array.cast_into::<PyArray2<f64>>()?.readonly())
}

/// The library's error for a non-finite wrench, naming the row.
fn check_rows(ws: &[f64]) -> PyResult<()> {
    for (j, row) in ws.chunks_exact(6).enumerate() {
        if !row.iter().all(|x| x.is_finite()) {
            let w: [f64; 6] = row.try_into().expect("rows of 6");
            return Err(PyValueError::new_err(format!(
                "wrenches[{j}]: {}",
                SolverError::InvalidWrench(w)
            )));
        }
    }
    Ok(())
}

/// The output arrays of a batch, as mutable slices that the workers split among themselves.
struct Rows<'a> {
    m: usize,
    status: &'a mut [u8],
    sigma: &'a mut [f64],
    lower: &'a mut [f64],
    upper: &'a mut [f64],
    iterations: &'a mut [i64],
    time_s: &'a mut [f64],
    certificate: &'a mut [f64],
    forces: &'a mut [f64],
    tangential: &'a mut [f64],
    spins: &'a mut [f64],
    normal_forces: &'a mut [f64],
}

impl<'a> Rows<'a> {
    fn len(&self) -> usize {
        self.status.len()
    }

    /// Rows `..k` and `k..`.
    fn split_at(self, k: usize) -> (Rows<'a>, Rows<'a>) {
        let m = self.m;
        let (status, status2) = self.status.split_at_mut(k);
        let (sigma, sigma2) = self.sigma.split_at_mut(k);
        let (lower, lower2) = self.lower.split_at_mut(k);
        let (upper, upper2) = self.upper.split_at_mut(k);
        let (iterations, iterations2) = self.iterations.split_at_mut(k);
        let (time_s, time_s2) = self.time_s.split_at_mut(k);
        let (certificate, certificate2) = self.certificate.split_at_mut(6 * k);
        let (forces, forces2) = self.forces.split_at_mut(3 * m * k);
        let (tangential, tangential2) = self.tangential.split_at_mut(2 * m * k);
        let (spins, spins2) = self.spins.split_at_mut(m * k);
        let (normal_forces, normal_forces2) = self.normal_forces.split_at_mut(m * k);
        (
            Rows {
                m,
                status,
                sigma,
                lower,
                upper,
                iterations,
                time_s,
                certificate,
                forces,
                tangential,
                spins,
                normal_forces,
            },
            Rows {
                m,
                status: status2,
                sigma: sigma2,
                lower: lower2,
                upper: upper2,
                iterations: iterations2,
                time_s: time_s2,
                certificate: certificate2,
                forces: forces2,
                tangential: tangential2,
                spins: spins2,
                normal_forces: normal_forces2,
            },
        )
    }

    /// Writes one answer into row `j` (NaN where the solver reported nothing).
    fn write(&mut self, j: usize, out: &Solution) {
        let m = self.m;
        self.status[j] = status_code(out.status);
        self.sigma[j] = out.sigma.unwrap_or(f64::NAN);
        self.lower[j] = out.lower_bound.unwrap_or(f64::NAN);
        self.upper[j] = out.upper_bound.unwrap_or(f64::NAN);
        self.iterations[j] = out.iterations as i64;
        self.time_s[j] = out.time_us * 1e-6;
        self.certificate[6 * j..6 * j + 6]
            .copy_from_slice(&out.certificate.unwrap_or([f64::NAN; 6]));
        let has_forces = out.contacts.len() == m;
        for i in 0..m {
            let k = j * m + i;
            let c = if has_forces {
                out.contacts[i]
            } else {
                ContactForce {
                    normal_force: f64::NAN,
                    tangential: [f64::NAN; 2],
                    spin: f64::NAN,
                    force: [f64::NAN; 3],
                }
            };
            self.forces[3 * k..3 * k + 3].copy_from_slice(&c.force);
            self.tangential[2 * k..2 * k + 2].copy_from_slice(&c.tangential);
            self.spins[k] = c.spin;
            self.normal_forces[k] = c.normal_force;
        }
    }
}

/// Rows per task: enough to amortize a task's cost, few enough to balance two cores.
const CHUNK: usize = 64;

/// Answers `ws` (6 numbers per row) into `rows`, splitting in halves down to [`CHUNK`] rows, each
/// chunk on the current rayon thread's own prepared copy. Returns the first error with its row.
fn solve_rows(
    ws: &[f64],
    mut rows: Rows<'_>,
    offset: usize,
    workers: &[Mutex<Slot>],
) -> Result<(), (usize, SolverError)> {
    let n = rows.len();
    if n > CHUNK && workers.len() > 1 {
        let k = n / 2;
        let (ws1, ws2) = ws.split_at(6 * k);
        let (r1, r2) = rows.split_at(k);
        let (a, b) = rayon::join(
            || solve_rows(ws1, r1, offset, workers),
            || solve_rows(ws2, r2, offset + k, workers),
        );
        return a.and(b);
    }
    let index = rayon::current_thread_index().unwrap_or(0) % workers.len();
    let mut slot = lock(&workers[index]);
    let Slot { prepared, out } = &mut *slot;
    for j in 0..n {
        let w = Wrench::from_column_slice(&ws[6 * j..6 * j + 6]);
        prepared.solve_into(&w, out).map_err(|e| (offset + j, e))?;
        rows.write(j, out);
    }
    Ok(())
}

/// The rayon pool of `threads` threads (the global pool when that is its size), built once per
/// size and kept.
pub(crate) fn pool(threads: usize) -> Result<Option<Arc<rayon::ThreadPool>>, String> {
    static POOLS: OnceLock<Mutex<Vec<Arc<rayon::ThreadPool>>>> = OnceLock::new();
    if threads == rayon::current_num_threads() {
        return Ok(None);
    }
    let mut pools = lock(POOLS.get_or_init(Default::default));
    if let Some(p) = pools.iter().find(|p| p.current_num_threads() == threads) {
        return Ok(Some(Arc::clone(p)));
    }
    let p = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("graspforce-{i}"))
            .build()
            .map_err(|e| e.to_string())?,
    );
    pools.push(Arc::clone(&p));
    Ok(Some(p))
}

impl PySolver {
    fn new(grasp: Py<PyGrasp>, source: Source, first: Prepared) -> PySolver {
        let set = first.wrench_set().clone();
        PySolver {
            source,
            set,
            grasp,
            hierarchy: PyOnceLock::new(),
            cold: Mutex::new(Slot::new(first)),
            warm: Mutex::new(None),
            spare: Mutex::new(Vec::new()),
        }
    }

    /// A set of `k` prepared copies for one batch: a kept set of that size when one is free
    /// (so that a batch in steady state allocates nothing but its output arrays), else a new one
    /// (called with the GIL released: preparing a method can take milliseconds).
    pub(crate) fn take_workers(&self, k: usize) -> Result<Workers, SolverError> {
        {
            let mut spare = lock(&self.spare);
            if let Some(i) = spare.iter().position(|set| set.len() == k) {
                return Ok(spare.swap_remove(i));
            }
        }
        (0..k)
            .map(|_| {
                let p = self
                    .source
                    .prepare(false)?
                    .expect("a cold preparation always exists");
                Ok(Mutex::new(Slot::new(p)))
            })
            .collect()
    }

    /// Keeps a set of workers for the next batch.
    pub(crate) fn give_back(&self, workers: Workers) {
        lock(&self.spare).push(workers);
    }
}

#[pymethods]
impl PySolver {
    /// Minimum-σ contact forces balancing ``wrench`` (6 numbers ``[fx, fy, fz, τx, τy, τz]`` in
    /// the grasp's units: the resultant the contacts must apply). Returns a ``Solution``.
    ///
    /// ``warm=True`` answers from the previous warm answer (a trajectory: ray shooting restarts
    /// from the last basis, the hierarchy's walk from the last facet); the answers are the same
    /// to the tolerance, only faster when consecutive wrenches are close. Methods without a warm
    /// start (``socp``, ``lp-inner``, ``lp-outer``; see ``Solver.warm_start``) solve cold.
    ///
    /// Infeasible wrenches and iteration limits are statuses of the solution, not exceptions; a
    /// wrench with a NaN or infinite component raises ``ValueError``.
    #[pyo3(signature = (wrench, warm = false))]
    fn solve(slf: &Bound<'_, Self>, wrench: &Bound<'_, PyAny>, warm: bool) -> PyResult<PySolution> {
        let w = read_wrench(wrench)?;
        let this = slf.get();
        let solved = |slot: &mut Slot| -> PyResult<PySolution> {
            slot.prepared
                .solve_into(&w, &mut slot.out)
                .map_err(solver_error)?;
            Ok(PySolution::new(&slot.out, &w, slf.clone().unbind()))
        };
        if warm && this.source.choice().warm_started().is_some() {
            let mut guard = lock(&this.warm);
            if guard.is_none() {
                let p = this
                    .source
                    .prepare(true)
                    .map_err(solver_error)?
                    .expect("has a warm start");
                *guard = Some(Slot::new(p));
            }
            return solved(guard.as_mut().expect("set above"));
        }
        solved(&mut lock(&this.cold))
    }

    /// Answers every row of ``wrenches`` (an ``(n, 6)`` C-contiguous float64 array, read in
    /// place) on ``threads`` worker threads (default: rayon's pool, one per core) with the GIL
    /// released. Returns a ``Batch`` of arrays; row ``j`` equals ``solve(wrenches[j])``.
    ///
    /// A row with a NaN or infinite component raises ``ValueError`` naming the row before any is
    /// solved; a strided view raises ``ValueError`` (pass ``numpy.ascontiguousarray``); another
    /// dtype raises ``TypeError``.
    #[pyo3(signature = (wrenches, threads = None))]
    fn solve_many(
        slf: &Bound<'_, Self>,
        wrenches: &Bound<'_, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<PyBatch> {
        let py = slf.py();
        let this = slf.get();
        let input = read_wrenches(wrenches)?;
        let ws = input.as_slice().map_err(|_| not_contiguous("wrenches"))?;
        check_rows(ws)?;
        let n = ws.len() / 6;
        let m = this.set.contact_count();
        if threads == Some(0) {
            return Err(PyValueError::new_err("threads must be at least 1"));
        }
        let threads = threads.unwrap_or_else(rayon::current_num_threads);
        let pool = pool(threads).map_err(PyValueError::new_err)?;
        let batch = PyBatch::zeros(py, n, m);
        {
            let mut status = batch.status.bind(py).readwrite();
            let mut sigma = batch.sigma.bind(py).readwrite();
            let mut lower = batch.lower.bind(py).readwrite();
            let mut upper = batch.upper.bind(py).readwrite();
            let mut iterations = batch.iterations.bind(py).readwrite();
            let mut time_s = batch.time_s.bind(py).readwrite();
            let mut certificate = batch.certificate.bind(py).readwrite();
            let mut forces = batch.forces.bind(py).readwrite();
            let mut tangential = batch.tangential.bind(py).readwrite();
            let mut spins = batch.spins.bind(py).readwrite();
            let mut normal_forces = batch.normal_forces.bind(py).readwrite();
            let rows = Rows {
                m,
                status: status.as_slice_mut()?,
                sigma: sigma.as_slice_mut()?,
                lower: lower.as_slice_mut()?,
                upper: upper.as_slice_mut()?,
                iterations: iterations.as_slice_mut()?,
                time_s: time_s.as_slice_mut()?,
                certificate: certificate.as_slice_mut()?,
                forces: forces.as_slice_mut()?,
                tangential: tangential.as_slice_mut()?,
                spins: spins.as_slice_mut()?,
                normal_forces: normal_forces.as_slice_mut()?,
            };
            let result = py.detach(|| -> Result<(), (Option<usize>, SolverError)> {
                let k = threads.min(n.div_ceil(CHUNK)).max(1);
                // A preparation that fails names no row.
                let workers = this
                    .take_workers(if k == 1 { 1 } else { threads })
                    .map_err(|e| (None, e))?;
                let result = match (&pool, k) {
                    (_, 1) => solve_rows(ws, rows, 0, &workers[..1]),
                    (Some(p), _) => p.install(|| solve_rows(ws, rows, 0, &workers)),
                    // `join` from outside any pool runs on rayon's global pool.
                    (None, _) => solve_rows(ws, rows, 0, &workers),
                };
                this.give_back(workers);
                result.map_err(|(j, e)| (Some(j), e))
            });
            result.map_err(|(row, e)| match row {
                Some(j) => PyValueError::new_err(format!("wrenches[{j}]: {e}")),
                None => solver_error(e),
            })?;
        }
        Ok(batch)
    }

    /// Forgets the previous warm answer: the next ``solve(..., warm=True)`` starts cold.
    fn reset_warm(&self) {
        *lock(&self.warm) = None;
    }

    /// Whether ``solve(..., warm=True)`` starts from the previous answer for this method.
    #[getter]
    fn warm_start(&self) -> bool {
        self.source.choice().warm_started().is_some()
    }

    /// The method's command-line name (``graspforce.METHODS``).
    #[getter]
    fn method(&self) -> &'static str {
        self.source.choice().kind().name()
    }

    /// The magnitude σ minimized (``graspforce.MAGNITUDES``).
    #[getter]
    fn magnitude(&self) -> &'static str {
        self.set.magnitude().name()
    }

    /// Every setting of the method, defaults included, keyed as ``prepare`` takes them.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.source.choice().settings_json())
    }

    /// The grasp this solver was prepared for.
    #[getter]
    fn grasp(&self, py: Python<'_>) -> Py<PyGrasp> {
        self.grasp.clone_ref(py)
    }

    /// The hierarchy queried (method ``hierarchy``), or ``None``.
    #[getter]
    fn hierarchy(&self, py: Python<'_>) -> PyResult<Option<Py<PyHierarchy>>> {
        let Source::Hierarchy { hierarchy, .. } = &self.source else {
            return Ok(None);
        };
        let h = self.hierarchy.get_or_try_init(py, || {
            Py::new(py, PyHierarchy::from_arc(Arc::clone(hierarchy)))
        })?;
        Ok(Some(h.clone_ref(py)))
    }

    /// Number of contacts m.
    #[getter]
    fn contact_count(&self) -> usize {
        self.set.contact_count()
    }

    fn __repr__(&self) -> String {
        format!(
            "Solver(method={:?}, magnitude={:?}, contacts={})",
            self.method(),
            self.magnitude(),
            self.set.contact_count()
        )
    }
}

/// The answer of one solve, in the grasp's units.
///
/// ``status`` (``"solved"``: σ within the accuracy of σ*; ``"approximate"``: feasible forces with
/// certified bounds further apart; ``"relaxed"``: σ a certified lower bound, forces outside the
/// cones; ``"reduced-accuracy"``, ``"infeasible"``, ``"iteration-limit"``, ``"stalled"``,
/// ``"numerical-failure"``; the README's status table); ``sigma`` of the forces; certified bounds ``lower`` ≤
/// σ* ≤ ``upper`` (``None`` where the method certifies none); the per-contact ``forces`` ``(m,
/// 3)`` (object frame), ``normal_forces`` ``(m,)``, ``tangential`` ``(m, 2)`` and ``spins``
/// ``(m,)`` (``None`` when no forces were found); for an infeasible wrench, ``certificate``: a
/// unit direction ``u`` (dual to grasp-unit wrenches) with ``h_W(u) ≈ 0 < uᵀd``; ``iterations``, ``oracle_calls``, ``time_s``.
/// ``verify()`` recomputes residual, cone violation and σ from the forces alone.
#[pyclass(frozen, name = "Solution", module = "graspforce")]
pub struct PySolution {
    status: Status,
    sigma: Option<f64>,
    lower: Option<f64>,
    upper: Option<f64>,
    iterations: usize,
    oracle_calls: usize,
    facets_visited: usize,
    time_us: f64,
    certificate: Option<[f64; 6]>,
    closest_contact: Option<(usize, f64)>,
    accuracy: Option<f64>,
    located_gap: Option<f64>,
    wrench: [f64; 6],
    contacts: Vec<ContactForce>,
    solver: Py<PySolver>,
    forces: PyOnceLock<Py<PyArray2<f64>>>,
}

impl PySolution {
    fn new(out: &Solution, w: &Wrench, solver: Py<PySolver>) -> PySolution {
        PySolution {
            status: out.status,
            sigma: out.sigma,
            lower: out.lower_bound,
            upper: out.upper_bound,
            iterations: out.iterations,
            oracle_calls: out.oracle_calls,
            facets_visited: out.facets_visited,
            time_us: out.time_us,
            certificate: out.certificate,
            closest_contact: out.closest_contact.map(|c| (c.contact, c.reach)),
            accuracy: out.accuracy,
            located_gap: out.located_gap,
            wrench: [w[0], w[1], w[2], w[3], w[4], w[5]],
            contacts: out.contacts.clone(),
            solver,
            forces: PyOnceLock::new(),
        }
    }

    fn per_contact(
        &self,
        py: Python<'_>,
        f: impl Fn(&ContactForce) -> f64,
    ) -> Option<Py<PyArray1<f64>>> {
        if self.contacts.is_empty() {
            return None;
        }
        let v: Array1<f64> = self.contacts.iter().map(f).collect();
        Some(v.into_pyarray(py).unbind())
    }
}

#[pymethods]
impl PySolution {
    /// How the solve ended (``graspforce.STATUS_NAMES``).
    #[getter]
    fn status(&self) -> &'static str {
        self.status.name()
    }

    /// The status's index in ``graspforce.STATUS_NAMES`` (as in ``Batch.status``).
    #[getter]
    fn status_code(&self) -> u8 {
        status_code(self.status)
    }

    /// ``status == "solved"``: σ within the accuracy of σ* (``approximate``, ``relaxed`` and
    /// ``reduced-accuracy`` answers are not).
    #[getter]
    fn solved(&self) -> bool {
        self.status.is_solved()
    }

    /// σ of the returned forces (``None`` when none were returned).
    #[getter]
    fn sigma(&self) -> Option<f64> {
        self.sigma
    }

    /// A certified lower bound on the optimal σ* (``None`` where the method certifies none).
    #[getter]
    fn lower(&self) -> Option<f64> {
        self.lower
    }

    /// A certified upper bound on σ* (``None`` where the method certifies none).
    #[getter]
    fn upper(&self) -> Option<f64> {
        self.upper
    }

    /// ``upper / lower − 1`` where both bounds are certified.
    #[getter]
    fn gap(&self) -> Option<f64> {
        match (self.lower, self.upper) {
            (Some(lo), Some(up)) if lo > 0.0 => Some(up / lo - 1.0),
            _ => None,
        }
    }

    /// ``(m, 3)`` contact force vectors in the object frame (``None`` when no forces were
    /// found). The same array is returned on every access.
    #[getter]
    fn forces(&self, py: Python<'_>) -> Option<Py<PyArray2<f64>>> {
        if self.contacts.is_empty() {
            return None;
        }
        let a = self.forces.get_or_init(py, || {
            let flat: Vec<f64> = self.contacts.iter().flat_map(|c| c.force).collect();
            Array2::from_shape_vec((self.contacts.len(), 3), flat)
                .expect("m rows of 3")
                .into_pyarray(py)
                .unbind()
        });
        Some(a.clone_ref(py))
    }

    /// ``(m,)`` normal forces ``f1``.
    #[getter]
    fn normal_forces(&self, py: Python<'_>) -> Option<Py<PyArray1<f64>>> {
        self.per_contact(py, |c| c.normal_force)
    }

    /// ``(m,)`` spin moments ``f4`` about the normals (0 for hard fingers).
    #[getter]
    fn spins(&self, py: Python<'_>) -> Option<Py<PyArray1<f64>>> {
        self.per_contact(py, |c| c.spin)
    }

    /// ``(m, 2)`` tangential forces ``[f2, f3]`` along each contact's tangents.
    #[getter]
    fn tangential(&self, py: Python<'_>) -> Option<Py<PyArray2<f64>>> {
        if self.contacts.is_empty() {
            return None;
        }
        let flat: Vec<f64> = self.contacts.iter().flat_map(|c| c.tangential).collect();
        Some(
            Array2::from_shape_vec((self.contacts.len(), 2), flat)
                .expect("m rows of 2")
                .into_pyarray(py)
                .unbind(),
        )
    }

    /// For an infeasible wrench: ``(6,)`` unit direction ``u`` (dual to grasp-unit wrenches) with
    /// ``h_W(u) ≈ 0 < uᵀd``; else ``None``.
    #[getter]
    fn certificate(&self, py: Python<'_>) -> Option<Py<PyArray1<f64>>> {
        self.certificate
            .map(|u| PyArray1::from_slice(py, &u).unbind())
    }

    /// For an infeasible wrench: ``(contact index, reach)`` of the contact closest to pushing along
    /// the certificate (its largest ``uᵀw`` at unit normal force, ≤ 0 up to rounding); else ``None``.
    #[getter]
    fn closest_contact(&self) -> Option<(usize, f64)> {
        self.closest_contact
    }

    /// The relative accuracy ``solved`` was judged against (requested tolerance, or the method's
    /// stated accuracy).
    #[getter]
    fn accuracy(&self) -> Option<f64> {
        self.accuracy
    }

    /// The wrench answered.
    #[getter]
    fn wrench(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        PyArray1::from_slice(py, &self.wrench).unbind()
    }

    /// Iterations of the method (interior-point steps, pivots, facets visited…).
    #[getter]
    fn iterations(&self) -> usize {
        self.iterations
    }

    /// Support-oracle calls (0 for methods that do not use the oracle).
    #[getter]
    fn oracle_calls(&self) -> usize {
        self.oracle_calls
    }

    /// Facets of the hierarchy examined (0 for other methods).
    #[getter]
    fn facets_visited(&self) -> usize {
        self.facets_visited
    }

    /// The certified relative gap of the hierarchy's located facet before refinement, or ``None``.
    #[getter]
    fn located_gap(&self) -> Option<f64> {
        self.located_gap
    }

    /// Wall time of the solve in seconds, as the library measured it.
    #[getter]
    fn time_s(&self) -> f64 {
        self.time_us * 1e-6
    }

    /// Recomputes equilibrium residual, worst cone violation and σ from the forces alone (the
    /// library's ``verify``), in the solver's scaled coordinates; both relative to the wrench and
    /// to σ. A solution without forces verifies as infinite residual.
    fn verify(&self, py: Python<'_>) -> PyVerification {
        let solver = self.solver.bind(py).get();
        let v = verify(&solver.set, &Wrench::from(self.wrench), &self.contacts);
        PyVerification {
            residual: v.residual,
            cone_violation: v.cone_violation,
            sigma: v.sigma,
        }
    }

    fn __repr__(&self) -> String {
        let opt = |x: Option<f64>| x.map_or("None".to_string(), |v| format!("{v:.6}"));
        format!(
            "Solution(status={:?}, sigma={}, lower={}, upper={}, iterations={}, time_s={:.3e})",
            self.status.name(),
            opt(self.sigma),
            opt(self.lower),
            opt(self.upper),
            self.iterations,
            self.time_us * 1e-6
        )
    }
}

/// What ``Solution.verify()`` recomputed from the forces: ``residual`` ``‖ΣG_i f_i − d‖/‖d‖``,
/// worst ``cone_violation`` relative to σ, and ``sigma``.
#[pyclass(frozen, name = "Verification", module = "graspforce")]
pub struct PyVerification {
    /// Equilibrium residual relative to the wrench (scaled coordinates).
    #[pyo3(get)]
    residual: f64,
    /// Worst friction-cone violation relative to σ.
    #[pyo3(get)]
    cone_violation: f64,
    /// σ of the forces.
    #[pyo3(get)]
    sigma: f64,
}

#[pymethods]
impl PyVerification {
    /// Whether residual and cone violation are both within ``tolerance``.
    fn passes(&self, tolerance: f64) -> bool {
        self.residual <= tolerance && self.cone_violation <= tolerance
    }

    fn __repr__(&self) -> String {
        format!(
            "Verification(residual={:.3e}, cone_violation={:.3e}, sigma={:.6})",
            self.residual, self.cone_violation, self.sigma
        )
    }
}

/// The answers of ``Solver.solve_many`` for ``n`` wrenches, as arrays (row ``j`` answers
/// wrench ``j``; NaN where a solver reported nothing, e.g. the forces of an infeasible wrench):
///
/// ``status`` ``(n,)`` uint8 codes into ``graspforce.STATUS_NAMES``; ``sigma``, ``lower``,
/// ``upper``, ``time_s`` ``(n,)``; ``iterations`` ``(n,)`` int64; ``certificate`` ``(n, 6)``;
/// ``forces`` ``(n, m, 3)``; ``tangential`` ``(n, m, 2)``; ``spins``, ``normal_forces`` ``(n, m)``.
#[pyclass(frozen, name = "Batch", module = "graspforce")]
pub struct PyBatch {
    /// (n,) status codes, indices into ``graspforce.STATUS_NAMES``.
    #[pyo3(get)]
    status: Py<PyArray1<u8>>,
    /// (n,) σ of the forces (NaN where none were returned).
    #[pyo3(get)]
    sigma: Py<PyArray1<f64>>,
    /// (n,) certified lower bounds on σ* (NaN where none).
    #[pyo3(get)]
    lower: Py<PyArray1<f64>>,
    /// (n,) certified upper bounds on σ* (NaN where none).
    #[pyo3(get)]
    upper: Py<PyArray1<f64>>,
    /// (n,) iterations of the method.
    #[pyo3(get)]
    iterations: Py<PyArray1<i64>>,
    /// (n,) wall time of each solve, seconds.
    #[pyo3(get)]
    time_s: Py<PyArray1<f64>>,
    /// (n, 6) infeasibility directions (NaN rows for feasible wrenches).
    #[pyo3(get)]
    certificate: Py<PyArray2<f64>>,
    /// (n, m, 3) object-frame contact forces.
    #[pyo3(get)]
    forces: Py<PyArray3<f64>>,
    /// (n, m, 2) tangential components along each contact's tangents.
    #[pyo3(get)]
    tangential: Py<PyArray3<f64>>,
    /// (n, m) spin moments about the normals.
    #[pyo3(get)]
    spins: Py<PyArray2<f64>>,
    /// (n, m) normal forces.
    #[pyo3(get)]
    normal_forces: Py<PyArray2<f64>>,
}

impl PyBatch {
    fn zeros(py: Python<'_>, n: usize, m: usize) -> PyBatch {
        PyBatch {
            status: PyArray1::zeros(py, n, false).unbind(),
            sigma: PyArray1::zeros(py, n, false).unbind(),
            lower: PyArray1::zeros(py, n, false).unbind(),
            upper: PyArray1::zeros(py, n, false).unbind(),
            iterations: PyArray1::zeros(py, n, false).unbind(),
            time_s: PyArray1::zeros(py, n, false).unbind(),
            certificate: PyArray2::zeros(py, [n, 6], false).unbind(),
            forces: PyArray3::zeros(py, [n, m, 3], false).unbind(),
            tangential: PyArray3::zeros(py, [n, m, 2], false).unbind(),
            spins: PyArray2::zeros(py, [n, m], false).unbind(),
            normal_forces: PyArray2::zeros(py, [n, m], false).unbind(),
        }
    }
}

#[pymethods]
impl PyBatch {
    /// Number of wrenches answered.
    fn __len__(&self, py: Python<'_>) -> usize {
        self.status.bind(py).len()
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let status = self.status.bind(py).readonly();
        let status = status.as_slice().unwrap_or(&[]);
        let solved = status
            .iter()
            .filter(|&&code| crate::STATUSES[code as usize].is_solved())
            .count();
        format!("Batch(n={}, solved={solved})", status.len())
    }
}

/// ``prepare(grasp, magnitude=None, method="hierarchy", tolerance=None, hierarchy=None,
/// **settings)`` → ``Solver``
///
/// Prepares ``grasp`` for ``method`` (any of ``graspforce.METHODS``) minimizing ``magnitude``
/// (any of ``graspforce.MAGNITUDES``; default ``"normal-sum"``, or the given hierarchy's).
/// ``tolerance`` is the method's accuracy (the certified relative gap of the oracle-based methods,
/// clarabel's tolerances for ``socp`` and the LPs; ``None`` keeps the method's default).
/// ``settings`` are the method's own settings by name, exactly as in a sweep file's settings
/// table (``graspforce.default_settings(method)`` lists them with their defaults): an unknown
/// name or a value out of range raises ``ValueError`` with the library's message.
///
/// ``method="hierarchy"`` builds the polytope hierarchy here (0.1–1 s for four contacts at the
/// default ε, the GIL released); pass a built or loaded ``Hierarchy`` as ``hierarchy=`` to share
/// one, in which case ``settings`` set its query (tolerance, locator, refinement) and the build
/// settings it was made with stay.
#[pyfunction]
#[pyo3(signature = (grasp, magnitude = None, method = None, tolerance = None, hierarchy = None, **settings))]
pub fn prepare(
    py: Python<'_>,
    grasp: &Bound<'_, PyGrasp>,
    magnitude: Option<&str>,
    method: Option<&str>,
    tolerance: Option<f64>,
    hierarchy: Option<&Bound<'_, PyHierarchy>>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<PySolver> {
    let mut table = settings_table(settings)?;
    if let Some(t) = tolerance {
        table.insert(
            "tolerance".into(),
            crate::to_json("tolerance", &t.into_pyobject(py)?.into_any())?,
        );
    }
    let kind = parse_method(method.unwrap_or(SolverKind::Hierarchy.name()))?;
    let g: Arc<Grasp> = Arc::clone(&grasp.get().inner);
    if let Some(h) = hierarchy {
        let h = Arc::clone(&h.get().inner);
        if kind != SolverKind::Hierarchy {
            return Err(PyValueError::new_err(format!(
                "hierarchy= is for method 'hierarchy', not '{kind}'"
            )));
        }
        let built_for = h.wrench_set().magnitude();
        if let Some(mag) = magnitude
            && parse_magnitude(mag)? != built_for
        {
            return Err(PyValueError::new_err(format!(
                "the hierarchy was built for magnitude {built_for}, not {mag}"
            )));
        }
        if h.wrench_set().grasp().contacts() != g.contacts() {
            return Err(PyValueError::new_err(
                "the hierarchy was built for another grasp (its contacts differ from this grasp's)",
            ));
        }
        // Its own settings, with the query settings given here.
        let mut merged = match SolverChoice::Hierarchy(*h.settings()).settings_json() {
            serde_json::Value::Object(map) => map,
            _ => unreachable!("settings are a table"),
        };
        merged.extend(table);
        let SolverChoice::Hierarchy(s) =
            SolverChoice::with_settings(kind, serde_json::Value::Object(merged))
                .map_err(solver_error)?
        else {
            unreachable!("a hierarchy's settings make a hierarchy")
        };
        let first: Prepared =
            Box::new(HierarchyPrepared::new(Arc::clone(&h), s).map_err(solver_error)?);
        let source = Source::Hierarchy {
            hierarchy: h,
            settings: s,
        };
        return Ok(PySolver::new(grasp.clone().unbind(), source, first));
    }
    let magnitude = parse_magnitude(magnitude.unwrap_or(Magnitude::NormalSum.name()))?;
    let choice = SolverChoice::with_settings(kind, serde_json::Value::Object(table))
        .map_err(solver_error)?;
    let (source, first) = py
        .detach(|| -> Result<(Source, Prepared), SolverError> {
            if let SolverChoice::Hierarchy(s) = choice {
                let prepared = HierarchyMethod::new(s).prepare(&g, magnitude)?;
                let source = Source::Hierarchy {
                    hierarchy: Arc::clone(prepared.hierarchy()),
                    settings: s,
                };
                return Ok((source, Box::new(prepared)));
            }
            let first = choice.prepare(&g, magnitude)?;
            Ok((
                Source::Method {
                    choice,
                    grasp: g,
                    magnitude,
                },
                first,
            ))
        })
        .map_err(solver_error)?;
    Ok(PySolver::new(grasp.clone().unbind(), source, first))
}

/// Every setting of ``method`` with its default, keyed as ``prepare`` takes them.
#[pyfunction]
pub fn default_settings<'py>(py: Python<'py>, method: &str) -> PyResult<Bound<'py, PyAny>> {
    let kind = parse_method(method)?;
    let choice = SolverChoice::new(kind, &CommonSettings::default()).map_err(solver_error)?;
    from_json(py, &choice.settings_json())
}
