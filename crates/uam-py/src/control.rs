//! `Allocator` and `Autopilot` (whose `step` is the core's compensated step), with their
//! outputs.

use crate::convert::*;
use crate::errors::*;
use crate::estimator::*;
use crate::vehicle::*;
use uam_core::error::positive;

use uam_core::compensator::{OutputCheck, compensated_step};

use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyString;
use uam_core::estimation::{EstimatorInput, Oracle};
use uam_core::{AllocationMethod, Measurement, NUM_ROTORS, Wrench};

/// The binding steps like the simulator: a non-finite output is handed on (Python sees it).
const UNCHECKED: OutputCheck = OutputCheck::Unchecked;

/// The allocation method named `name`; an unknown name is refused naming `field` (the
/// argument as Python spells it: `method` of `Allocator`, `allocation` elsewhere).
pub(crate) fn method_from(field: &str, name: &str) -> PyResult<AllocationMethod> {
    match name {
        "saturation_aware" => Ok(AllocationMethod::SaturationAware),
        "pseudo_inverse" => Ok(AllocationMethod::PseudoInverse),
        _ => Err(invalid(
            field,
            &format!("must be 'saturation_aware' or 'pseudo_inverse', got {name:?}"),
        )),
    }
}

pub(crate) fn method_name(method: AllocationMethod) -> &'static str {
    match method {
        AllocationMethod::SaturationAware => "saturation_aware",
        AllocationMethod::PseudoInverse => "pseudo_inverse",
    }
}

pub(crate) fn failed_mask(
    rotors: Option<&Bound<'_, PyAny>>,
    field: &str,
) -> PyResult<[bool; NUM_ROTORS]> {
    let mut mask = [false; NUM_ROTORS];
    let Some(rotors) = rotors else {
        return Ok(mask);
    };
    if rotors.is_instance_of::<PyString>()
        || rotors.is_instance_of::<pyo3::types::PyBytes>()
        || rotors.is_instance_of::<pyo3::types::PyByteArray>()
    {
        return Err(invalid(
            field,
            "must be a list of rotor numbers 1..8, not a string or bytes",
        ));
    }
    let items = rotors
        .try_iter()
        .or_invalid(|| invalid(field, "must be a list of rotor numbers 1..8"))?;
    for (k, item) in items.enumerate() {
        // Rotors are numbered 1..=8 as in the paper.
        let r = integer(&item?, &format!("{field}[{k}]"), 1, NUM_ROTORS as i64)?;
        mask[(r - 1) as usize] = true;
    }
    Ok(mask)
}

pub(crate) fn failed_list(mask: &[bool; NUM_ROTORS]) -> Vec<usize> {
    (1..=NUM_ROTORS).filter(|&r| mask[r - 1]).collect()
}

/// The result of one allocation.
#[pyclass(frozen, module = "uamgpr._core", get_all)]
#[derive(Debug)]
pub struct Allocation {
    /// Rotor throttles, shape (8,), each in [0, 1].
    pub(crate) throttle: Py<PyArray1<f64>>,
    /// Wrench produced [ΣF_z, L, M, N], shape (4,).
    pub(crate) achieved: Py<PyArray1<f64>>,
    /// Wrench not produced (commanded − achieved), shape (4,).
    pub(crate) unallocated: Py<PyArray1<f64>>,
}

pub(crate) fn allocation_to_py(py: Python<'_>, a: &uam_core::Allocation<f64>) -> Allocation {
    let w = |w: &Wrench<f64>| PyArray1::from_slice(py, w.to_vector().as_slice()).unbind();
    Allocation {
        throttle: PyArray1::from_slice(py, &a.throttle).unbind(),
        achieved: w(&a.achieved),
        unallocated: w(&a.unallocated),
    }
}

/// Control allocation for the octa-rotor: Ψ from the rotor geometry (eq. 52).
#[pyclass(frozen, name = "Allocator", module = "uamgpr._core")]
#[derive(Debug)]
pub struct PyAllocator {
    pub(crate) inner: uam_core::Allocator<f64>,
}

#[pymethods]
impl PyAllocator {
    #[new]
    #[pyo3(signature = (params, *, method="saturation_aware", failed_rotors=None))]
    fn new(
        params: &PyVehicleParams,
        method: &str,
        failed_rotors: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let failed = failed_mask(failed_rotors, "failed_rotors")?;
        let inner = uam_core::Allocator::new(&params.inner, method_from("method", method)?, failed)
            .map_err(failed_rotors_err(&params.inner, &failed))?;
        Ok(PyAllocator { inner })
    }

    /// Ψ, shape (4, 8): rows [ΣF_z, L, M, N] per unit throttle.
    #[getter]
    fn effectiveness<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let psi = self.inner.effectiveness();
        let rows: Vec<Vec<f64>> = psi
            .row_iter()
            .map(|r| r.iter().copied().collect())
            .collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// Ψ⁺, shape (8, 4) (eq. 54).
    #[getter]
    fn pseudo_inverse<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pinv = self.inner.pseudo_inverse();
        let rows: Vec<Vec<f64>> = pinv
            .row_iter()
            .map(|r| r.iter().copied().collect())
            .collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// "saturation_aware" or "pseudo_inverse".
    #[getter]
    fn method(&self) -> &'static str {
        method_name(self.inner.method())
    }

    /// Failed rotors, numbered 1..8.
    #[getter]
    fn failed_rotors(&self) -> Vec<usize> {
        failed_list(&self.inner.failed())
    }

    /// Health of each rotor (fraction of its thrust, 0 = failed), as the allocator knows it.
    #[getter]
    fn health(&self) -> Vec<f64> {
        self.inner.health().to_vec()
    }

    /// The same allocator told the health of every rotor (8 values in [0, 1]; 0 = failed):
    /// Ψ and Ψ⁺ reloaded (in the core, in place and without allocating).
    fn with_health(&self, health: &Bound<'_, PyAny>) -> PyResult<Self> {
        let mut inner = self.inner;
        inner
            .set_health(&fixed::<NUM_ROTORS>(health, "health")?)
            .map_err(to_py)?;
        Ok(PyAllocator { inner })
    }

    /// Allocate the wrench (ΣF_z (N, negative up), (L, M, N) (N·m)).
    fn allocate(
        &self,
        py: Python<'_>,
        thrust: &Bound<'_, PyAny>,
        moment: &Bound<'_, PyAny>,
    ) -> PyResult<Allocation> {
        let w = Wrench {
            thrust: finite_real(thrust, "thrust")?,
            moment: vec3(moment, "moment")?,
        };
        let a = self.inner.allocate(&w).map_err(to_py)?;
        Ok(allocation_to_py(py, &a))
    }

    /// Allocate many wrenches at once: `wrenches` of shape (n, 4) → throttles (n, 8), at
    /// most [`MAX_BATCH_ROWS`] rows (checked before anything is copied or allocated).
    fn allocate_many<'py>(
        &self,
        py: Python<'py>,
        wrenches: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if let Some(rows) = wrenches.len().input_ok()? {
            if rows > MAX_BATCH_ROWS {
                return Err(invalid(
                    "wrenches",
                    &format!(
                        "has {rows} rows, more than the budget of {MAX_BATCH_ROWS} rows a batch may hold"
                    ),
                ));
            }
        }
        let (w, n, _) = finite_matrix(wrenches, "wrenches", Some(4))?;
        let mut out = Vec::with_capacity(n * NUM_ROTORS);
        for row in w.chunks_exact(4) {
            let cmd = Wrench {
                thrust: row[0],
                moment: Vector3::new(row[1], row[2], row[3]),
            };
            out.extend_from_slice(&self.inner.allocate(&cmd).map_err(to_py)?.throttle);
        }
        PyArray1::from_vec(py, out).reshape([n, NUM_ROTORS])
    }
}

/// Most wrenches one `allocate_many` call takes (its throttles are 64 B a row: 128 MB).
pub(crate) const MAX_BATCH_ROWS: usize = 2_000_000;

/// One autopilot step's outputs.
#[pyclass(frozen, module = "uamgpr._core", get_all)]
#[derive(Debug)]
pub struct AutopilotOutput {
    /// Rotor throttles, shape (8,).
    pub(crate) throttle: Py<PyArray1<f64>>,
    /// Body-rate command (p_c, q_c, r_c) (rad/s), shape (3,).
    pub(crate) rate_command: Py<PyArray1<f64>>,
    /// Moment command (L_c, M_c, N_c) (N·m), shape (3,).
    pub(crate) moment_command: Py<PyArray1<f64>>,
    /// Collective force command ΣF_z,c (N, negative up).
    pub(crate) thrust_command: f64,
    /// The allocation (throttle, achieved and unallocated wrench).
    pub(crate) allocation: Py<Allocation>,
    /// The disturbance estimate used (rad/s²), shape (3,).
    pub(crate) estimate: Py<PyArray1<f64>>,
    /// Its variance ((rad/s²)²), shape (3,); zero without an estimator that has one.
    pub(crate) estimate_variance: Py<PyArray1<f64>>,
}

/// The two-loop feedback-linearising autopilot with allocation.
#[pyclass(frozen, name = "Autopilot", module = "uamgpr._core")]
#[derive(Debug)]
pub struct PyAutopilot {
    pub(crate) inner: uam_core::Autopilot<f64>,
}

#[pymethods]
impl PyAutopilot {
    #[new]
    #[pyo3(signature = (params, gains=None, *, allocation="saturation_aware", failed_rotors=None))]
    fn new(
        params: &PyVehicleParams,
        gains: Option<&PyAutopilotGains>,
        allocation: &str,
        failed_rotors: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let gains = gains.map_or_else(uam_core::AutopilotGains::paper, |g| g.inner);
        let failed = failed_mask(failed_rotors, "failed_rotors")?;
        let method = method_from("allocation", allocation)?;
        let inner = uam_core::Autopilot::new(params.inner, gains, method, failed)
            .map_err(failed_rotors_err(&params.inner, &failed))?;
        Ok(PyAutopilot { inner })
    }

    /// The controller's vehicle model.
    #[getter]
    fn params(&self) -> PyVehicleParams {
        PyVehicleParams {
            inner: *self.inner.model(),
        }
    }

    /// The gains.
    #[getter]
    fn gains(&self) -> PyAutopilotGains {
        PyAutopilotGains {
            inner: *self.inner.gains(),
        }
    }

    /// The allocation method.
    #[getter]
    fn allocation(&self) -> &'static str {
        method_name(self.inner.allocator().method())
    }

    /// Failed rotors, numbered 1..8.
    #[getter]
    fn failed_rotors(&self) -> Vec<usize> {
        failed_list(&self.inner.allocator().failed())
    }

    /// The same autopilot with its allocator told the health of every rotor (8 values in
    /// [0, 1]; 0 = failed), e.g. when the flight stack reports a motor failure.
    fn with_rotor_health(&self, health: &Bound<'_, PyAny>) -> PyResult<Self> {
        let mut inner = self.inner;
        inner
            .set_rotor_health(&fixed::<NUM_ROTORS>(health, "health")?)
            .map_err(to_py)?;
        Ok(PyAutopilot { inner })
    }

    /// One control step from a measured state to rotor throttles, with a given
    /// `disturbance_estimate` (rad/s²) or an `estimator`: estimate → control → allocate →
    /// update (the control period `dt`, s, is needed then).
    #[pyo3(signature = (euler, rates, velocity, command, disturbance_estimate=None, *, estimator=None, dt=None, time=None))]
    #[allow(clippy::too_many_arguments)]
    fn step(
        &self,
        py: Python<'_>,
        euler: &Bound<'_, PyAny>,
        rates: &Bound<'_, PyAny>,
        velocity: &Bound<'_, PyAny>,
        command: &Bound<'_, PyAny>,
        disturbance_estimate: Option<&Bound<'_, PyAny>>,
        estimator: Option<&Estimator>,
        dt: Option<&Bound<'_, PyAny>>,
        time: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<AutopilotOutput> {
        let time = time.map_or(Ok(0.0), |t| finite_real(t, "time"))?;
        let m = Measurement {
            euler: vec3(euler, "euler")?,
            rates: vec3(rates, "rates")?,
            velocity: vec3(velocity, "velocity")?,
        };
        let command = vec3(command, "command")?;
        let input = EstimatorInput {
            time,
            measurement: m,
            command,
        };
        // A fixed estimate (given, or none) is an estimator that does not learn.
        let mut fixed_estimate = match (disturbance_estimate, estimator) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "disturbance_estimate",
                    "and estimator are exclusive: give one",
                ));
            }
            (Some(d), None) => Oracle(vec3(d, "disturbance_estimate")?),
            (None, _) => Oracle(Vector3::zeros()),
        };
        let dt = match (estimator, dt) {
            (Some(_), None) => return Err(invalid("dt", "is needed with an estimator (s)")),
            (_, Some(dt)) => positive("dt", finite_real(dt, "dt")?).map_err(to_py)?,
            // Unused: a fixed estimate has no update.
            (None, None) => 0.0,
        };
        let step = match estimator {
            Some(e) => e.compensated_step(&self.inner, &input, dt)?,
            None => compensated_step(&self.inner, &mut fixed_estimate, &input, dt, UNCHECKED)
                .map_err(to_py)?,
        };
        let (out, estimate) = (step.output, step.estimate);
        let v = |v: &Vector3<f64>| PyArray1::from_slice(py, v.as_slice()).unbind();
        Ok(AutopilotOutput {
            throttle: PyArray1::from_slice(py, &out.allocation.throttle).unbind(),
            rate_command: v(&out.rate_command),
            moment_command: v(&out.moment_command),
            thrust_command: out.thrust_command,
            allocation: Py::new(py, allocation_to_py(py, &out.allocation))?,
            estimate: v(&estimate.mean),
            estimate_variance: v(&estimate.variance),
        })
    }
}
