//! `Grasp`: the library's [`Grasp`] built from numpy arrays or read from a grasp file.

use std::path::PathBuf;
use std::sync::Arc;

use grasp_solvers::{Contact, Grasp};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::{grasp_error, grasp_file_error};

/// Any array-like as a float64 numpy array (a copy only where numpy needs one): the grasp is
/// read once, so its inputs may be lists, other dtypes or strided views.
fn float_array<'py>(
    py: Python<'py>,
    name: &str,
    value: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let np = py.import("numpy")?;
    let array = np
        .call_method1("asarray", (value, np.getattr("float64")?))
        .map_err(|e| PyValueError::new_err(format!("{name} must be numbers: {e}")))?;
    Ok(array.cast_into::<PyArrayDyn<f64>>()?)
}

/// Rows of `width` numbers from an `(m, width)` array.
fn rows<const W: usize>(
    py: Python<'_>,
    name: &str,
    value: &Bound<'_, PyAny>,
) -> PyResult<Vec<[f64; W]>> {
    let array = float_array(py, name, value)?;
    let shape = array.shape().to_vec();
    if shape.len() != 2 || shape[1] != W {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (m, {W}), got {shape:?}"
        )));
    }
    let view = array.readonly();
    let view = view.as_array();
    Ok(view
        .rows()
        .into_iter()
        .map(|r| std::array::from_fn(|k| r[[k]]))
        .collect())
}

/// One number per contact from a scalar or an `(m,)` array.
fn per_contact(
    py: Python<'_>,
    name: &str,
    value: &Bound<'_, PyAny>,
    m: usize,
) -> PyResult<Vec<f64>> {
    let array = float_array(py, name, value)?;
    let shape = array.shape().to_vec();
    let view = array.readonly();
    let view = view.as_array();
    match shape.as_slice() {
        [] => Ok(vec![view[[].as_slice()]; m]),
        [n] if *n == m => Ok(view.iter().copied().collect()),
        _ => Err(PyValueError::new_err(format!(
            "{name} must be a number or have shape ({m},) (one per contact), got {shape:?}"
        ))),
    }
}

/// Contacts on one object: positions, inward normals and friction coefficients.
///
/// ``Grasp(positions, normals, mu, mu_spin=0.0, tangents=None, name=None)``
///
/// * ``positions`` — ``(m, 3)`` contact points in the object frame;
/// * ``normals`` — ``(m, 3)`` inward directions the fingers push along (normalized here);
/// * ``mu`` — tangential friction coefficient, ``(m,)`` or one number for all contacts;
/// * ``mu_spin`` — torsional friction coefficient (a length, in the positions' units), ``(m,)``
///   or one number; ``0`` is a hard finger;
/// * ``tangents`` — optional ``(m, 3)`` first tangent directions (reported tangential forces are
///   along them).
///
/// An invalid grasp (a zero normal, a negative or non-finite coefficient, spin friction without
/// tangential friction, no contacts) raises ``ValueError`` with the library's message, which
/// names the contact: ``contacts[2].mu is negative (-0.1); friction coefficients must be ≥ 0``.
#[pyclass(frozen, name = "Grasp", module = "graspforce")]
pub struct PyGrasp {
    pub(crate) inner: Arc<Grasp>,
}

impl PyGrasp {
    fn vectors(&self, py: Python<'_>, f: impl Fn(&Contact) -> [f64; 3]) -> Py<PyArray2<f64>> {
        let m = self.inner.len();
        let flat: Vec<f64> = self.inner.contacts().iter().flat_map(&f).collect();
        Array2::from_shape_vec((m, 3), flat)
            .expect("m rows of 3")
            .into_pyarray(py)
            .unbind()
    }

    fn numbers(&self, py: Python<'_>, f: impl Fn(&Contact) -> f64) -> Py<PyArray1<f64>> {
        let v: Vec<f64> = self.inner.contacts().iter().map(f).collect();
        v.into_pyarray(py).unbind()
    }
}

#[pymethods]
impl PyGrasp {
    #[new]
    #[pyo3(signature = (positions, normals, mu, mu_spin = None, tangents = None, name = None))]
    fn new(
        py: Python<'_>,
        positions: &Bound<'_, PyAny>,
        normals: &Bound<'_, PyAny>,
        mu: &Bound<'_, PyAny>,
        mu_spin: Option<&Bound<'_, PyAny>>,
        tangents: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
    ) -> PyResult<PyGrasp> {
        let positions = rows::<3>(py, "positions", positions)?;
        let normals = rows::<3>(py, "normals", normals)?;
        let m = positions.len();
        if normals.len() != m {
            return Err(PyValueError::new_err(format!(
                "normals has {} rows, positions has {m}: one of each per contact",
                normals.len()
            )));
        }
        let mu = per_contact(py, "mu", mu, m)?;
        let mu_spin = match mu_spin {
            Some(v) => per_contact(py, "mu_spin", v, m)?,
            None => vec![0.0; m],
        };
        let tangents = match tangents {
            Some(t) => {
                let t = rows::<3>(py, "tangents", t)?;
                if t.len() != m {
                    return Err(PyValueError::new_err(format!(
                        "tangents has {} rows, positions has {m}: one of each per contact",
                        t.len()
                    )));
                }
                t.into_iter().map(Some).collect()
            }
            None => vec![None; m],
        };
        let contacts = (0..m)
            .map(|i| {
                Contact::with_tangent(i, positions[i], normals[i], tangents[i], mu[i], mu_spin[i])
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(grasp_error)?;
        let mut grasp = Grasp::new(contacts).map_err(grasp_error)?;
        grasp.name = name;
        Ok(PyGrasp {
            inner: Arc::new(grasp),
        })
    }

    /// Reads a grasp file (the project's JSON format). ``OSError`` if it cannot be read,
    /// ``ValueError`` (naming the file, the contact and the field) if it is not a valid grasp.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<PyGrasp> {
        let grasp = Grasp::load(&path).map_err(grasp_file_error)?;
        Ok(PyGrasp {
            inner: Arc::new(grasp),
        })
    }

    /// Parses a grasp from the JSON text of a grasp file.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<PyGrasp> {
        let grasp = Grasp::from_json(text).map_err(grasp_file_error)?;
        Ok(PyGrasp {
            inner: Arc::new(grasp),
        })
    }

    /// The grasp as the JSON text of a grasp file (unit normals, tangents included), which
    /// ``Grasp.from_json`` reads back into an equal grasp.
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// ``(m, 3)`` contact positions.
    #[getter]
    fn positions(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.vectors(py, |c| c.position().into())
    }

    /// ``(m, 3)`` inward unit normals.
    #[getter]
    fn normals(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.vectors(py, |c| c.normal().into())
    }

    /// ``(m, 3)`` first unit tangents ``o`` (the second is ``normal × o``).
    #[getter]
    fn tangents(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.vectors(py, |c| c.tangent().into())
    }

    /// ``(m,)`` tangential friction coefficients.
    #[getter]
    fn mu(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.numbers(py, |c| c.mu())
    }

    /// ``(m,)`` torsional friction coefficients (lengths; 0 for hard fingers).
    #[getter]
    fn mu_spin(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.numbers(py, |c| c.mu_spin())
    }

    /// The grasp's name (from the file), or ``None``.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// Equal contacts (positions, normals, tangents, coefficients); the name is not compared.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyGrasp>()
            .is_ok_and(|o| o.get().inner.contacts() == self.inner.contacts())
    }

    fn __repr__(&self) -> String {
        match &self.inner.name {
            Some(n) => format!("Grasp(name={n:?}, contacts={})", self.inner.len()),
            None => format!("Grasp(contacts={})", self.inner.len()),
        }
    }
}
