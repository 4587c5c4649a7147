//! `Hierarchy`: the polytope hierarchy of one grasp and magnitude, built here or loaded from a
//! file written by `save` (or by the workbench), shared by the solvers prepared with it.

use std::path::PathBuf;
use std::sync::Arc;

use grasp_solvers::{
    ForceDistributor, Hierarchy, HierarchyMethod, SolverChoice, SolverKind, SupportOracle,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::grasp::PyGrasp;
use crate::{from_json, parse_magnitude, settings_table, solver_error};

/// The polytope hierarchy of one grasp under one magnitude (the seed paper's method): a polytope
/// inside the grasp wrench set, built offline, located and certified per query.
///
/// ``Hierarchy.build(grasp, magnitude="normal-sum", epsilon=None, **settings)`` builds it (the
/// grasp must be force closure, else ``ValueError``); ``save(path)`` writes it;
/// ``Hierarchy.load(path, grasp, magnitude)`` reads it back, refusing (``ValueError``) a file built
/// for another grasp or magnitude, or a damaged one. ``prepare(grasp, hierarchy=h)`` queries it.
#[pyclass(frozen, name = "Hierarchy", module = "graspforce")]
pub struct PyHierarchy {
    pub(crate) inner: Arc<Hierarchy>,
}

impl PyHierarchy {
    pub(crate) fn from_arc(inner: Arc<Hierarchy>) -> PyHierarchy {
        PyHierarchy { inner }
    }
}

#[pymethods]
impl PyHierarchy {
    /// Builds the hierarchy of ``grasp`` under ``magnitude`` until its worst certified facet gap
    /// is below ``epsilon`` (``None``: the magnitude's default) or a budget (``max_facets``,
    /// ``max_memory_bytes``, ``max_build_seconds``) runs out; ``settings`` are the hierarchy's
    /// settings by name (``graspforce.default_settings("hierarchy")``). The GIL is released
    /// during the build.
    #[staticmethod]
    #[pyo3(signature = (grasp, magnitude = "normal-sum", epsilon = None, **settings))]
    fn build(
        py: Python<'_>,
        grasp: &Bound<'_, PyGrasp>,
        magnitude: &str,
        epsilon: Option<f64>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyHierarchy> {
        let magnitude = parse_magnitude(magnitude)?;
        let mut table = settings_table(settings)?;
        if let Some(e) = epsilon {
            let e = serde_json::Number::from_f64(e)
                .ok_or_else(|| PyValueError::new_err(format!("epsilon must be finite, got {e}")))?;
            table.insert("epsilon".into(), serde_json::Value::Number(e));
        }
        let SolverChoice::Hierarchy(s) =
            SolverChoice::with_settings(SolverKind::Hierarchy, serde_json::Value::Object(table))
                .map_err(solver_error)?
        else {
            unreachable!("hierarchy settings make a hierarchy")
        };
        let grasp = Arc::clone(&grasp.get().inner);
        let prepared = py
            .detach(|| HierarchyMethod::new(s).prepare(&grasp, magnitude))
            .map_err(solver_error)?;
        Ok(PyHierarchy {
            inner: Arc::clone(prepared.hierarchy()),
        })
    }

    /// Writes the hierarchy to ``path`` (a versioned binary file with a checksum and the grasp's
    /// fingerprint).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let h = Arc::clone(&self.inner);
        py.detach(|| h.save(&path))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Reads a hierarchy saved for ``grasp`` under ``magnitude``. A file built for another grasp
    /// or magnitude, a truncated or altered file, or one that is not a hierarchy file raises
    /// ``ValueError`` with the library's one-line message; so does a file that cannot be read.
    #[staticmethod]
    #[pyo3(signature = (path, grasp, magnitude = "normal-sum"))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        grasp: &Bound<'_, PyGrasp>,
        magnitude: &str,
    ) -> PyResult<PyHierarchy> {
        let magnitude = parse_magnitude(magnitude)?;
        let grasp = Arc::clone(&grasp.get().inner);
        let h = py
            .detach(|| Hierarchy::load(&path, &grasp, magnitude))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyHierarchy { inner: Arc::new(h) })
    }

    /// What the build did, as a dict: ``stop`` (why it stopped: ``target``, ``facets``,
    /// ``memory``, ``time``), ``facets`` (live facets), ``vertices``, ``worst_gap`` (the ε
    /// reached), ``epsilon`` (the ε asked for), ``build_ms``, ``memory_bytes``, ``oracle_calls``,
    /// ``insertions``, ``facets_created``, ``refused``, ``skipped``, and ``trace`` (per insertion,
    /// when built with ``trace=True``).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut value = serde_json::to_value(self.inner.report())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        if let serde_json::Value::Object(map) = &mut value {
            let eps = self
                .inner
                .settings()
                .epsilon_for(self.inner.wrench_set().magnitude());
            map.insert("epsilon".into(), serde_json::json!(eps));
        }
        from_json(py, &value)
    }

    /// Live facets of the final polytope.
    #[getter]
    fn facets(&self) -> usize {
        self.inner.leaf_count()
    }

    /// Bytes held by the structure's tables.
    #[getter]
    fn memory_bytes(&self) -> usize {
        self.inner.memory_bytes()
    }

    /// The magnitude it was built for.
    #[getter]
    fn magnitude(&self) -> &'static str {
        self.inner.wrench_set().magnitude().name()
    }

    /// The grasp it was built for.
    #[getter]
    fn grasp(&self) -> PyGrasp {
        PyGrasp {
            inner: Arc::new(self.inner.wrench_set().grasp().clone()),
        }
    }

    /// The settings it was built with (and queried with by default).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(
            py,
            &SolverChoice::Hierarchy(*self.inner.settings()).settings_json(),
        )
    }

    fn __repr__(&self) -> String {
        let r = self.inner.report();
        format!(
            "Hierarchy(magnitude={:?}, contacts={}, facets={}, worst_gap={:.4}, memory_bytes={})",
            self.magnitude(),
            self.inner.wrench_set().contact_count(),
            self.inner.leaf_count(),
            r.worst_gap,
            self.inner.memory_bytes()
        )
    }
}
