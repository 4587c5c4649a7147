//! `graspforce._native`: the Python extension over the `grasp-solvers` library.
//!
//! A thin layer: every number comes from the library's public API (the registry
//! [`SolverChoice`](grasp_solvers::SolverChoice) builds every method from its settings table, the
//! prepared methods answer through the in-place tier
//! [`PreparedGrasp::solve_into`](grasp_solvers::PreparedGrasp::solve_into), the hierarchy is built,
//! saved and loaded by [`Hierarchy`](grasp_solvers::Hierarchy)); this crate only converts between
//! numpy arrays and the library's types, maps its errors to Python exceptions with the library's
//! one-line messages, and runs batches on rayon with the GIL released.
//!
//! * [`grasp`] — `Grasp`: contacts from arrays or grasp files.
//! * [`solver`] — `prepare`, `Solver.solve` / `solve_many`, `Result`, `Batch`, `Verification`.
//! * [`hierarchy`] — `Hierarchy.build` / `save` / `load` / `report`.
//! * [`bench`] — the Rust-side timings the benchmark compares the Python calls with.

use grasp_solvers::{GraspError, GraspFileError, Magnitude, SolverError, SolverKind, Status};
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

mod bench;
mod grasp;
mod hierarchy;
mod solver;

/// Every status, in the order of their integer codes in `Batch.status` (`STATUS_NAMES[code]`).
const STATUSES: [Status; 8] = [
    Status::Solved,
    Status::ReducedAccuracy,
    Status::Infeasible,
    Status::IterationLimit,
    Status::Stalled,
    Status::NumericalFailure,
    Status::Approximate,
    Status::Relaxed,
];

/// The integer code of a status: its index in [`STATUSES`]. The match is exhaustive so that a
/// status added to the library fails to compile here instead of getting no code.
fn status_code(status: Status) -> u8 {
    match status {
        Status::Solved => 0,
        Status::ReducedAccuracy => 1,
        Status::Infeasible => 2,
        Status::IterationLimit => 3,
        Status::Stalled => 4,
        Status::NumericalFailure => 5,
        Status::Approximate => 6,
        Status::Relaxed => 7,
    }
}

/// A library error in the caller's input or settings, as Python's `ValueError` with the
/// library's one-line message.
fn solver_error(e: SolverError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn grasp_error(e: GraspError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A grasp file that cannot be read is an `OSError`; one that does not hold a valid grasp a
/// `ValueError`; both with the library's message (which names the file).
fn grasp_file_error(e: GraspFileError) -> PyErr {
    match e {
        GraspFileError::Read { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn parse_magnitude(name: &str) -> PyResult<Magnitude> {
    name.parse::<Magnitude>().map_err(PyValueError::new_err)
}

fn parse_method(name: &str) -> PyResult<SolverKind> {
    name.parse::<SolverKind>().map_err(PyValueError::new_err)
}

/// A Python value of a settings table as JSON (what [`grasp_solvers::SolverChoice::with_settings`]
/// reads): `None`, booleans, integers, floats and strings (enum settings such as the locator).
fn to_json(key: &str, value: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if value.is_none() {
        return Ok(Value::Null);
    }
    // `bool` first: Python's booleans are also integers.
    if value.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        if let Ok(n) = value.extract::<u64>() {
            return Ok(Value::from(n));
        }
        return Ok(Value::from(value.extract::<i64>()?));
    }
    if value.is_instance_of::<PyFloat>() {
        let x: f64 = value.extract()?;
        // JSON has no NaN or infinity; say so rather than let serde_json turn them into null.
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| {
                PyValueError::new_err(format!("setting {key} must be finite, got {x}"))
            });
    }
    if value.is_instance_of::<PyString>() {
        return Ok(Value::String(value.extract()?));
    }
    // numpy scalars and other number-likes.
    if let Ok(x) = value.extract::<f64>() {
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| {
                PyValueError::new_err(format!("setting {key} must be finite, got {x}"))
            });
    }
    Err(PyTypeError::new_err(format!(
        "setting {key} must be a number, a bool, a string or None, got {}",
        value.get_type().name()?
    )))
}

/// A settings table from keyword arguments.
fn settings_table(
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<serde_json::Map<String, serde_json::Value>> {
    let mut table = serde_json::Map::new();
    if let Some(settings) = settings {
        for (k, v) in settings.iter() {
            let key: String = k.extract()?;
            let value = to_json(&key, &v)?;
            table.insert(key, value);
        }
    }
    Ok(table)
}

/// A JSON value (a settings table, a build report) as plain Python objects.
fn from_json<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(from_json(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, from_json(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

/// Certified minimum contact forces for multifingered grasps.
///
/// The native half of the `graspforce` package; import `graspforce`, which re-exports every
/// name documented here.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<grasp::PyGrasp>()?;
    m.add_class::<solver::PySolver>()?;
    m.add_class::<solver::PySolution>()?;
    m.add_class::<solver::PyBatch>()?;
    m.add_class::<solver::PyVerification>()?;
    m.add_class::<hierarchy::PyHierarchy>()?;
    m.add_function(wrap_pyfunction!(solver::prepare, m)?)?;
    m.add_function(wrap_pyfunction!(solver::default_settings, m)?)?;
    m.add_function(wrap_pyfunction!(bench::rust_solve_loop, m)?)?;
    m.add_function(wrap_pyfunction!(bench::rust_batch, m)?)?;
    let methods: Vec<&str> = SolverKind::ALL.iter().map(|k| k.name()).collect();
    m.add("METHODS", PyTuple::new(py, methods)?)?;
    let magnitudes: Vec<&str> = Magnitude::ALL.iter().map(|k| k.name()).collect();
    m.add("MAGNITUDES", PyTuple::new(py, magnitudes)?)?;
    let statuses: Vec<&str> = STATUSES.iter().map(|s| s.name()).collect();
    m.add("STATUS_NAMES", PyTuple::new(py, statuses)?)?;
    debug_assert!(
        STATUSES
            .iter()
            .enumerate()
            .all(|(i, s)| status_code(*s) as usize == i)
    );
    Ok(())
}
