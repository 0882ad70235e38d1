//! `egosphere.Dome`: the geodesic dome, its nodes as NumPy arrays and nearest-node lookup,
//! vectorised over arrays of directions.

use std::sync::Arc;

use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use ses_core::{Dome, Metric, NodeId};

use crate::errors::UsageError;

/// A geodesic dome of frequency N: `10 N^2 + 2` nodes on the unit sphere around the robot,
/// azimuth and elevation in degrees in the SES frame.
#[pyclass(frozen, module = "egosphere", name = "Dome")]
pub struct PyDome {
    pub(crate) dome: Arc<Dome>,
}

pub(crate) fn metric(name: &str) -> PyResult<Metric> {
    match name {
        "sphere" => Ok(Metric::Sphere),
        "azel" => Ok(Metric::AzEl),
        other => Err(UsageError::new_err(format!("metric `{other}`: expected \"sphere\" or \"azel\""))),
    }
}

impl PyDome {
    fn node_id(&self, node: u32) -> PyResult<NodeId> {
        self.dome.node_id(node).map_err(|e| UsageError::new_err(e.to_string()))
    }
}

#[pymethods]
impl PyDome {
    /// A dome of frequency `frequency` (1 to 1024; the seed's is 14, 1962 nodes).
    #[new]
    fn new(frequency: u32) -> PyResult<Self> {
        let dome = Dome::new(frequency).map_err(|e| UsageError::new_err(format!("frequency: {e}")))?;
        Ok(Self { dome: Arc::new(dome) })
    }

    /// The subdivision frequency N.
    #[getter]
    fn frequency(&self) -> u32 {
        self.dome.frequency().get()
    }

    /// The number of nodes, `10 N^2 + 2`.
    #[getter]
    fn node_count(&self) -> usize {
        self.dome.node_count()
    }

    fn __len__(&self) -> usize {
        self.dome.node_count()
    }

    fn __repr__(&self) -> String {
        format!("Dome(frequency={}, nodes={})", self.dome.frequency().get(), self.dome.node_count())
    }

    /// The node nearest a direction: for numbers, one node id; for arrays (or lists) of
    /// azimuths and elevations, an int64 array of node ids.
    #[pyo3(signature = (az, el, metric = "sphere"))]
    fn nearest<'py>(
        &self,
        py: Python<'py>,
        az: &Bound<'py, PyAny>,
        el: &Bound<'py, PyAny>,
        metric: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let metric = self::metric(metric)?;
        if let (Ok(az), Ok(el)) = (az.extract::<f64>(), el.extract::<f64>()) {
            let node = self.dome.nearest_az_el(az, el, metric).map_err(|e| UsageError::new_err(e.to_string()))?;
            return Ok(node.get().into_pyobject(py)?.into_any());
        }
        let az: PyArrayLike1<'py, f64, AllowTypeChange> = az.extract()?;
        let el: PyArrayLike1<'py, f64, AllowTypeChange> = el.extract()?;
        if az.len() != el.len() {
            return Err(UsageError::new_err(format!(
                "az has {} values and el {}: expected as many",
                az.len(),
                el.len()
            )));
        }
        let (az, el) = (az.as_array().to_vec(), el.as_array().to_vec());
        let dome = Arc::clone(&self.dome);
        let nodes = py.detach(move || -> Result<Vec<i64>, String> {
            let mut out = Vec::with_capacity(az.len());
            let mut hint = None;
            for (i, (&a, &e)) in az.iter().zip(&el).enumerate() {
                // As the scalar call (`nearest_az_el`) does: elevations beyond the poles clamp.
                let direction = ses_dome::unit_from_az_el(a, e.clamp(-90.0, 90.0));
                let found = match hint {
                    Some(h) => dome.nearest_from(h, &direction, metric),
                    None => dome.nearest(&direction, metric),
                }
                .map_err(|err| format!("direction {i} (az {a}, el {e}): {err}"))?;
                hint = Some(found);
                out.push(i64::from(found.get()));
            }
            Ok(out)
        });
        let nodes = nodes.map_err(UsageError::new_err)?;
        Ok(PyArray1::from_vec(py, nodes).into_any())
    }

    /// The ids of a node's five or six neighbours, ascending.
    fn neighbours(&self, node: u32) -> PyResult<Vec<u32>> {
        let id = self.node_id(node)?;
        Ok(self.dome.neighbours(id).iter().map(|n| n.get()).collect())
    }

    /// Every node within `hops` edges of `node`, as `(node, hops)` pairs: the node itself
    /// first, then by hop count, then by id.
    fn rings(&self, node: u32, hops: u32) -> PyResult<Vec<(u32, u32)>> {
        let id = self.node_id(node)?;
        Ok(self.dome.ring_neighbourhood(id, hops).iter().map(|r| (r.node.get(), r.hops)).collect())
    }

    /// The distance between two nodes in degrees.
    #[pyo3(signature = (a, b, metric = "sphere"))]
    fn distance(&self, a: u32, b: u32, metric: &str) -> PyResult<f64> {
        Ok(self.dome.distance_deg(self.node_id(a)?, self.node_id(b)?, self::metric(metric)?))
    }

    /// Every node's azimuth in degrees, (-180, 180] (0 at the poles), by node id.
    #[getter]
    fn az<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.dome.nodes().iter().map(|n| n.az_deg))
    }

    /// Every node's elevation in degrees, [-90, 90], by node id.
    #[getter]
    fn el<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.dome.nodes().iter().map(|n| n.el_deg))
    }

    /// Every node's ring `i` (hops from the zenith node, the seed's indexing), by node id.
    #[getter]
    fn ring<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_iter(py, self.dome.nodes().iter().map(|n| n.ring))
    }

    /// Every node's unit vector in the SES frame, an (N, 3) array.
    #[getter]
    fn xyz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.dome.nodes().iter().flat_map(|n| [n.unit.x, n.unit.y, n.unit.z]).collect();
        PyArray1::from_vec(py, flat).reshape([self.dome.node_count(), 3])
    }

    /// The triangles, an (F, 3) array of node ids.
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        let flat: Vec<u32> = self.dome.faces().iter().flat_map(|f| f.map(NodeId::get)).collect();
        PyArray1::from_vec(py, flat).reshape([self.dome.faces().len(), 3])
    }
}
