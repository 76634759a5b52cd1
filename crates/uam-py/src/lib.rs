//! PyO3 bindings of `uam-core`, the private native module `uamgpr._core`.
//!
//! Thin by design: this crate converts Python/numpy values to core types and back, and
//! maps [`uam_core::Error`] to the Python exceptions of `uamgpr.errors`. The maths is in
//! `uam-core`.

mod gp;

use nalgebra::Vector3;
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use uam_core::estimator::{DisturbanceObserver, Feature, GpEstimator, NoEstimate, Oracle};
use uam_core::simulation::{ClosedLoop, Disturbance, Sample, StepCommand};
use uam_core::{
    AllocationMethod, Error, Measurement, NUM_ROTORS, Plant, Problem, VehicleParams, Wrench,
};

pyo3::import_exception!(uamgpr.errors, ParameterError);
pyo3::import_exception!(uamgpr.errors, SingularityError);

/// Map a core error to the matching Python exception.
pub(crate) fn to_py(err: Error) -> PyErr {
    match err {
        Error::EulerSingularity { .. } => SingularityError::new_err(err.to_string()),
        _ => ParameterError::new_err(err.to_string()),
    }
}

pub(crate) fn invalid(field: &str, problem: &str) -> PyErr {
    ParameterError::new_err(format!("{field} {problem}"))
}

/// A length-`N` vector of finite floats from any array-like (lists, ints and other
/// dtypes are converted; a wrong length or a NaN names the field).
fn fixed<const N: usize>(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<[f64; N]> {
    let arr: PyArrayLike1<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|_| invalid(field, &format!("must be a sequence of {N} numbers")))?;
    let values = finite_vector(&arr, field)?;
    let n = values.len();
    values
        .try_into()
        .map_err(|_| invalid(field, &format!("must have {N} elements, got {n}")))
}

/// A 2-D array-like of finite floats (other dtypes converted) as a row-major `Vec`, with `(rows, cols)`. `cols`, when
/// given, is the required number of columns.
pub(crate) fn finite_matrix(
    arr: &PyArrayLike2<'_, f64, AllowTypeChange>,
    field: &str,
    cols: Option<usize>,
) -> PyResult<(Vec<f64>, usize, usize)> {
    let view = arr.as_array();
    let (r, c) = view.dim();
    if let Some(want) = cols {
        if c != want {
            return Err(invalid(
                field,
                &format!("must have shape (n, {want}), got ({r}, {c})"),
            ));
        }
    }
    let data: Vec<f64> = match view.as_slice() {
        Some(s) => s.to_vec(),
        None => view.iter().copied().collect(),
    };
    if let Some(idx) = data.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            field,
            &format!(
                "is NaN or infinite at row {}, column {}",
                idx / c.max(1),
                idx % c.max(1)
            ),
        ));
    }
    Ok((data, r, c))
}

/// A 1-D array-like of finite floats (other dtypes converted).
pub(crate) fn finite_vector(
    arr: &PyArrayLike1<'_, f64, AllowTypeChange>,
    field: &str,
) -> PyResult<Vec<f64>> {
    let view = arr.as_array();
    let data: Vec<f64> = view.iter().copied().collect();
    if let Some(idx) = data.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            field,
            &format!("is NaN or infinite at index {idx}"),
        ));
    }
    Ok(data)
}

fn vec3(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vector3<f64>> {
    Ok(Vector3::from(fixed::<3>(obj, field)?))
}

fn method_from(name: &str) -> PyResult<AllocationMethod> {
    match name {
        "saturation_aware" => Ok(AllocationMethod::SaturationAware),
        "pseudo_inverse" => Ok(AllocationMethod::PseudoInverse),
        _ => Err(invalid(
            "allocation",
            &format!("must be 'saturation_aware' or 'pseudo_inverse', got {name:?}"),
        )),
    }
}

fn method_name(method: AllocationMethod) -> &'static str {
    match method {
        AllocationMethod::SaturationAware => "saturation_aware",
        AllocationMethod::PseudoInverse => "pseudo_inverse",
    }
}

fn failed_mask(rotors: Vec<usize>) -> PyResult<[bool; NUM_ROTORS]> {
    let mut mask = [false; NUM_ROTORS];
    for r in rotors {
        // Rotors are numbered 1..=8 as in the paper.
        match r.checked_sub(1).and_then(|i| mask.get_mut(i)) {
            Some(m) => *m = true,
            None => {
                return Err(invalid(
                    "failed_rotors",
                    "entries must be rotor numbers 1..8",
                ));
            }
        }
    }
    Ok(mask)
}

fn failed_list(mask: &[bool; NUM_ROTORS]) -> Vec<usize> {
    (1..=NUM_ROTORS).filter(|&r| mask[r - 1]).collect()
}

/// Physical parameters of the octa-rotor (paper Table 1 plus documented assumptions).
#[pyclass(
    frozen,
    name = "VehicleParams",
    module = "uamgpr._core",
    from_py_object
)]
#[derive(Clone, Debug)]
pub struct PyVehicleParams {
    inner: VehicleParams<f64>,
}

#[pymethods]
impl PyVehicleParams {
    #[new]
    #[pyo3(signature = (*, mass=320.0, inertia=None, arm=None, actuator_time_constant=0.01,
        thrust_max=925.0, coaxial_efficiency=0.85, torque_coefficient=0.05, gravity=9.81))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        mass: f64,
        inertia: Option<&Bound<'_, PyAny>>,
        arm: Option<&Bound<'_, PyAny>>,
        actuator_time_constant: f64,
        thrust_max: f64,
        coaxial_efficiency: f64,
        torque_coefficient: f64,
        gravity: f64,
    ) -> PyResult<Self> {
        let paper = VehicleParams::<f64>::paper();
        let params = VehicleParams {
            mass,
            inertia: inertia
                .map(|i| vec3(i, "inertia"))
                .transpose()?
                .unwrap_or(paper.inertia),
            arm: arm
                .map(|a| fixed::<2>(a, "arm"))
                .transpose()?
                .unwrap_or(paper.arm),
            actuator_time_constant,
            thrust_max,
            coaxial_efficiency,
            torque_coefficient,
            gravity,
        };
        Ok(PyVehicleParams {
            inner: params.validated().map_err(to_py)?,
        })
    }

    /// Mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass
    }
    /// (I_xx, I_yy, I_zz) (kg·m²).
    #[getter]
    fn inertia(&self) -> (f64, f64, f64) {
        let i = self.inner.inertia;
        (i.x, i.y, i.z)
    }
    /// (L_x, L_y) (m).
    #[getter]
    fn arm(&self) -> (f64, f64) {
        (self.inner.arm[0], self.inner.arm[1])
    }
    /// Rotor lag τ_a (s).
    #[getter]
    fn actuator_time_constant(&self) -> f64 {
        self.inner.actuator_time_constant
    }
    /// T_max per rotor (N).
    #[getter]
    fn thrust_max(&self) -> f64 {
        self.inner.thrust_max
    }
    /// Co-axial efficiency η.
    #[getter]
    fn coaxial_efficiency(&self) -> f64 {
        self.inner.coaxial_efficiency
    }
    /// Counter-torque coefficient C_q (m).
    #[getter]
    fn torque_coefficient(&self) -> f64 {
        self.inner.torque_coefficient
    }
    /// Gravity (m/s²).
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity
    }

    /// The same vehicle with every moment of inertia multiplied by `factor`.
    fn with_inertia_scaled(&self, factor: f64) -> PyResult<Self> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(invalid("factor", Problem::NotPositive.describe()));
        }
        Ok(PyVehicleParams {
            inner: self.inner.with_inertia_scaled(factor),
        })
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "VehicleParams(mass={}, inertia=({}, {}, {}), arm=({}, {}), actuator_time_constant={}, \
             thrust_max={}, coaxial_efficiency={}, torque_coefficient={}, gravity={})",
            p.mass,
            p.inertia.x,
            p.inertia.y,
            p.inertia.z,
            p.arm[0],
            p.arm[1],
            p.actuator_time_constant,
            p.thrust_max,
            p.coaxial_efficiency,
            p.torque_coefficient,
            p.gravity
        )
    }
}

/// Time constants of the desired error dynamics (paper eqs. 55-56 by default).
#[pyclass(
    frozen,
    name = "AutopilotGains",
    module = "uamgpr._core",
    from_py_object
)]
#[derive(Clone, Debug)]
pub struct PyAutopilotGains {
    inner: uam_core::AutopilotGains<f64>,
}

#[pymethods]
impl PyAutopilotGains {
    #[new]
    #[pyo3(signature = (*, tau_outer=None, tau_inner=None))]
    fn new(
        tau_outer: Option<&Bound<'_, PyAny>>,
        tau_inner: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let paper = uam_core::AutopilotGains::<f64>::paper();
        let gains = uam_core::AutopilotGains {
            tau_outer: tau_outer
                .map(|t| vec3(t, "tau_outer"))
                .transpose()?
                .unwrap_or(paper.tau_outer),
            tau_inner: tau_inner
                .map(|t| vec3(t, "tau_inner"))
                .transpose()?
                .unwrap_or(paper.tau_inner),
        };
        Ok(PyAutopilotGains {
            inner: gains.validated().map_err(to_py)?,
        })
    }
    /// (τ_φ, τ_θ, τ_ψ) (s).
    #[getter]
    fn tau_outer(&self) -> (f64, f64, f64) {
        let t = self.inner.tau_outer;
        (t.x, t.y, t.z)
    }
    /// (τ_p, τ_q, τ_r) (s).
    #[getter]
    fn tau_inner(&self) -> (f64, f64, f64) {
        let t = self.inner.tau_inner;
        (t.x, t.y, t.z)
    }
    fn __repr__(&self) -> String {
        format!(
            "AutopilotGains(tau_outer={:?}, tau_inner={:?})",
            self.tau_outer(),
            self.tau_inner()
        )
    }
}

/// The result of one allocation.
#[pyclass(frozen, module = "uamgpr._core", get_all)]
#[derive(Debug)]
pub struct Allocation {
    /// Rotor throttles, shape (8,), each in [0, 1].
    throttle: Py<PyArray1<f64>>,
    /// Wrench produced [ΣF_z, L, M, N], shape (4,).
    achieved: Py<PyArray1<f64>>,
    /// Wrench not produced (commanded − achieved), shape (4,).
    unallocated: Py<PyArray1<f64>>,
}

fn allocation_to_py(py: Python<'_>, a: &uam_core::Allocation<f64>) -> Allocation {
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
    inner: uam_core::Allocator<f64>,
}

#[pymethods]
impl PyAllocator {
    #[new]
    #[pyo3(signature = (params, *, method="saturation_aware", failed_rotors=Vec::new()))]
    fn new(params: &PyVehicleParams, method: &str, failed_rotors: Vec<usize>) -> PyResult<Self> {
        let inner = uam_core::Allocator::new(
            &params.inner,
            method_from(method)?,
            failed_mask(failed_rotors)?,
        )
        .map_err(to_py)?;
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

    /// Allocate the wrench (ΣF_z (N, negative up), (L, M, N) (N·m)).
    fn allocate(
        &self,
        py: Python<'_>,
        thrust: f64,
        moment: &Bound<'_, PyAny>,
    ) -> PyResult<Allocation> {
        let w = Wrench {
            thrust,
            moment: vec3(moment, "moment")?,
        };
        let a = self.inner.allocate(&w).map_err(to_py)?;
        Ok(allocation_to_py(py, &a))
    }

    /// Allocate many wrenches at once: `wrenches` of shape (n, 4) → throttles (n, 8).
    fn allocate_many<'py>(
        &self,
        py: Python<'py>,
        wrenches: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (w, n, _) = finite_matrix(&wrenches, "wrenches", Some(4))?;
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

/// One autopilot step's outputs.
#[pyclass(frozen, module = "uamgpr._core", get_all)]
#[derive(Debug)]
pub struct AutopilotOutput {
    /// Rotor throttles, shape (8,).
    throttle: Py<PyArray1<f64>>,
    /// Body-rate command (p_c, q_c, r_c) (rad/s), shape (3,).
    rate_command: Py<PyArray1<f64>>,
    /// Moment command (L_c, M_c, N_c) (N·m), shape (3,).
    moment_command: Py<PyArray1<f64>>,
    /// Collective force command ΣF_z,c (N, negative up).
    thrust_command: f64,
    /// The allocation (throttle, achieved and unallocated wrench).
    allocation: Py<Allocation>,
}

/// The two-loop feedback-linearising autopilot with allocation.
#[pyclass(frozen, name = "Autopilot", module = "uamgpr._core")]
#[derive(Debug)]
pub struct PyAutopilot {
    inner: uam_core::Autopilot<f64>,
}

#[pymethods]
impl PyAutopilot {
    #[new]
    #[pyo3(signature = (params, gains=None, *, allocation="saturation_aware", failed_rotors=Vec::new()))]
    fn new(
        params: &PyVehicleParams,
        gains: Option<&PyAutopilotGains>,
        allocation: &str,
        failed_rotors: Vec<usize>,
    ) -> PyResult<Self> {
        let gains = gains.map_or_else(uam_core::AutopilotGains::paper, |g| g.inner);
        let inner = uam_core::Autopilot::new(
            params.inner,
            gains,
            method_from(allocation)?,
            failed_mask(failed_rotors)?,
        )
        .map_err(to_py)?;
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

    /// One control step from a measured state to rotor throttles.
    #[pyo3(signature = (euler, rates, velocity, command, disturbance_estimate=None))]
    fn step(
        &self,
        py: Python<'_>,
        euler: &Bound<'_, PyAny>,
        rates: &Bound<'_, PyAny>,
        velocity: &Bound<'_, PyAny>,
        command: &Bound<'_, PyAny>,
        disturbance_estimate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<AutopilotOutput> {
        let m = Measurement {
            euler: vec3(euler, "euler")?,
            rates: vec3(rates, "rates")?,
            velocity: vec3(velocity, "velocity")?,
        };
        let d = disturbance_estimate
            .map(|d| vec3(d, "disturbance_estimate"))
            .transpose()?
            .unwrap_or_else(Vector3::zeros);
        let out = self
            .inner
            .step(&m, &vec3(command, "command")?, &d)
            .map_err(to_py)?;
        let v = |v: &Vector3<f64>| PyArray1::from_slice(py, v.as_slice()).unbind();
        Ok(AutopilotOutput {
            throttle: PyArray1::from_slice(py, &out.allocation.throttle).unbind(),
            rate_command: v(&out.rate_command),
            moment_command: v(&out.moment_command),
            thrust_command: out.thrust_command,
            allocation: Py::new(py, allocation_to_py(py, &out.allocation))?,
        })
    }
}

/// The estimators a flight can use (each flight starts from a fresh copy).
#[derive(Debug, Clone)]
enum EstimatorKind {
    None,
    Oracle(Vector3<f64>),
    Observer(DisturbanceObserver<f64>),
    Gpr(Box<GpEstimator<f64, { gp::CORE_N }, { gp::CORE_D }>>),
}

/// A disturbance estimator for the inner loop, built by one of the static methods.
#[pyclass(frozen, module = "uamgpr._core")]
#[derive(Debug)]
pub struct Estimator {
    kind: EstimatorKind,
    name: &'static str,
}

#[pymethods]
impl Estimator {
    /// No compensation (the baseline autopilot).
    #[staticmethod]
    fn none() -> Self {
        Estimator {
            kind: EstimatorKind::None,
            name: "none",
        }
    }

    /// The injected disturbance (rad/s²) itself, for reference.
    #[staticmethod]
    fn oracle(disturbance: &Bound<'_, PyAny>) -> PyResult<Self> {
        let d = vec3(disturbance, "disturbance")?;
        Ok(Estimator {
            kind: EstimatorKind::Oracle(d),
            name: "oracle",
        })
    }

    /// Chen's nonlinear disturbance observer for the vehicle `model`, gain L (1/s) per axis.
    #[staticmethod]
    #[pyo3(signature = (model, gain=None))]
    fn observer(model: &PyVehicleParams, gain: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let gain = gain
            .map(|g| vec3(g, "observer_gain"))
            .transpose()?
            .unwrap_or_else(|| Vector3::repeat(uam_core::estimator::OBSERVER_GAIN));
        let obs = DisturbanceObserver::new(&model.inner, gain).map_err(to_py)?;
        Ok(Estimator {
            kind: EstimatorKind::Observer(obs),
            name: "observer",
        })
    }

    /// GPR: three core models (p, q, r axes; float64, N = 50, D = 7) whose inputs are the
    /// named `features` (u, v, w, phi, theta, psi, p, q, r, phi_c, theta_c, psi_c,
    /// command); posterior mean as the estimate, latent variance alongside if asked.
    #[staticmethod]
    #[pyo3(signature = (models, features, *, with_variance=true))]
    fn gpr(
        models: Vec<PyRef<'_, gp::PyCoreGaussianProcess>>,
        features: Vec<String>,
        with_variance: bool,
    ) -> PyResult<Self> {
        let [p, q, r] = models.as_slice() else {
            return Err(invalid(
                "models",
                "must be three models, for the p, q and r axes",
            ));
        };
        let core = |m: &gp::PyCoreGaussianProcess| {
            m.core_f64()
                .copied()
                .ok_or_else(|| invalid("models", "must be float64 core models"))
        };
        if features.len() != gp::CORE_D {
            return Err(invalid(
                "features",
                &format!("must name {} inputs, got {}", gp::CORE_D, features.len()),
            ));
        }
        let mut names = [Feature::AxisCommand; gp::CORE_D];
        for (slot, name) in names.iter_mut().zip(&features) {
            *slot = Feature::from_name(name)
                .ok_or_else(|| invalid("features", &format!("has an unknown feature {name:?}")))?;
        }
        let est = GpEstimator::new([core(p)?, core(q)?, core(r)?], names, with_variance);
        Ok(Estimator {
            kind: EstimatorKind::Gpr(Box::new(est)),
            name: "gpr",
        })
    }

    /// "none", "oracle", "observer" or "gpr".
    #[getter]
    fn kind(&self) -> &'static str {
        self.name
    }

    fn __repr__(&self) -> String {
        format!("Estimator.{}()", self.name)
    }
}

/// Fly a closed loop inside Rust with the interpreter released; returns a dict of arrays.
#[pyfunction]
#[pyo3(signature = (plant, autopilot, *, disturbance, command_times, command_euler,
    duration, dt, substeps=1, plant_failed_rotors=Vec::new(), estimator=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    plant: &PyVehicleParams,
    autopilot: &PyAutopilot,
    disturbance: &Bound<'py, PyAny>,
    command_times: PyArrayLike1<'py, f64, AllowTypeChange>,
    command_euler: PyArrayLike2<'py, f64, AllowTypeChange>,
    duration: f64,
    dt: f64,
    substeps: u32,
    plant_failed_rotors: Vec<usize>,
    estimator: Option<&Estimator>,
) -> PyResult<Bound<'py, PyDict>> {
    let times = finite_vector(&command_times, "command_times")?;
    let (euler, rows, _) = finite_matrix(&command_euler, "command_euler", Some(3))?;
    if rows != times.len() {
        return Err(invalid(
            "command_euler",
            &format!(
                "must have one row per command time ({}), got {rows}",
                times.len()
            ),
        ));
    }
    let commands: Vec<StepCommand<f64>> = times
        .iter()
        .zip(euler.chunks_exact(3))
        .map(|(&time, e)| StepCommand {
            time,
            euler: Vector3::new(e[0], e[1], e[2]),
        })
        .collect();
    uam_core::error::positive("duration", duration).map_err(to_py)?;
    let d = vec3(disturbance, "disturbance")?;
    let plant = Plant::new(plant.inner, failed_mask(plant_failed_rotors)?).map_err(to_py)?;
    let closed = ClosedLoop::new(
        plant,
        autopilot.inner,
        Disturbance::Constant(d),
        dt,
        substeps,
    )
    .map_err(to_py)?;
    let steps = (duration / dt).round() as usize;
    let mut estimator = estimator.map_or(EstimatorKind::None, |e| e.kind.clone());
    let rows = py.detach(|| {
        let mut rows = Vec::with_capacity(steps * ROW);
        let mut state = closed.hover_state();
        let sink = |s: &Sample<f64>| push_row(&mut rows, s);
        match &mut estimator {
            EstimatorKind::None => closed.run(&mut state, &commands, steps, &mut NoEstimate, sink),
            EstimatorKind::Oracle(d) => {
                closed.run(&mut state, &commands, steps, &mut Oracle(*d), sink)
            }
            EstimatorKind::Observer(o) => closed.run(&mut state, &commands, steps, o, sink),
            EstimatorKind::Gpr(g) => closed.run(&mut state, &commands, steps, g.as_mut(), sink),
        }
        .map(|()| rows)
    });
    let rows = rows.map_err(to_py)?;
    let n = rows.len() / ROW;
    let data = PyArray1::from_vec(py, rows).reshape([n, ROW])?;
    let layout = PyDict::new(py);
    let mut start = 0;
    for (name, width) in COLUMNS {
        layout.set_item(name, (start, width))?;
        start += width;
    }
    let out = PyDict::new(py);
    out.set_item("data", data)?;
    out.set_item("layout", layout)?;
    Ok(out)
}

/// The columns of a simulation result and their widths, in row order.
const COLUMNS: [(&str, usize); 13] = [
    ("t", 1),
    ("euler", 3),
    ("rates", 3),
    ("velocity", 3),
    ("position", 3),
    ("command", 3),
    ("rate_command", 3),
    ("moment_command", 3),
    ("throttle", NUM_ROTORS),
    ("unallocated", 4),
    ("disturbance", 3),
    ("estimate", 3),
    ("estimate_variance", 3),
];

/// Values per sample: the sum of the widths in [`COLUMNS`].
const ROW: usize = 1 + 3 * 10 + NUM_ROTORS + 4;

/// Append one sample as a row of [`ROW`] values laid out as [`COLUMNS`].
fn push_row(rows: &mut Vec<f64>, s: &Sample<f64>) {
    let mut row = [0.0; ROW];
    let parts: [&[f64]; 13] = [
        core::slice::from_ref(&s.time),
        s.euler.as_slice(),
        s.rates.as_slice(),
        s.velocity.as_slice(),
        s.position.as_slice(),
        s.command.as_slice(),
        s.rate_command.as_slice(),
        s.moment_command.as_slice(),
        &s.throttle,
        &s.unallocated,
        s.disturbance.as_slice(),
        s.estimate.as_slice(),
        s.estimate_variance.as_slice(),
    ];
    let mut at = 0;
    for part in parts {
        row[at..at + part.len()].copy_from_slice(part);
        at += part.len();
    }
    rows.extend_from_slice(&row);
}

/// The native module; users import the `uamgpr` facade instead.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyVehicleParams>()?;
    m.add_class::<PyAutopilotGains>()?;
    m.add_class::<PyAllocator>()?;
    m.add_class::<Allocation>()?;
    m.add_class::<PyAutopilot>()?;
    m.add_class::<AutopilotOutput>()?;
    m.add_class::<Estimator>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add("NUM_ROTORS", NUM_ROTORS)?;
    m.add("EULER_LIMIT_DEG", uam_core::autopilot::EULER_LIMIT_DEG)?;
    gp::register(m)?;
    Ok(())
}
