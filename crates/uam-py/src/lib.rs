//! PyO3 bindings of `uam-core`, the private native module `uamgpr._core`.
//!
//! Thin by design: this crate converts Python/numpy values to core types and back, and
//! maps [`uam_core::Error`] to the Python exceptions of `uamgpr.errors`. The maths is in
//! `uam-core`.

mod convert;
mod gp;
mod reduce;

use convert::{big_stack, finite_real, fixed, integer, real};
use uam_core::compensator::{Compensated, OutputCheck, compensated_step};

/// The binding steps like the simulator: a non-finite output is handed on (Python sees it).
const UNCHECKED: OutputCheck = OutputCheck::Unchecked;
pub(crate) use convert::{finite_matrix, finite_vector, invalid};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use uam_core::environment::{
    Constant, Disturbance, DisturbanceChange, Dryden, DrydenConfig, Gust, GustShape, Gusts,
    MeanWind,
};
use uam_core::estimation::{
    DisturbanceEstimator, DisturbanceObserver, Estimate, EstimatorInput, Feature, GpEstimator,
    HYBRID_OBSERVER_GAIN, HybridEstimator, LearningConfig, Narrowed, NoEstimate, Oracle, Removal,
};
use uam_core::sim::{ClosedLoop, Event, FlightPlan, RunError, Sample, StepCommand, TimedEvent};
use uam_core::vehicle::RotorAero;
use uam_core::vehicle::SensorConfig;
use uam_core::{
    AllocationMethod, Error, Measurement, NUM_ROTORS, PayloadChange, Plant, VehicleParams, Wrench,
};

pyo3::import_exception!(uamgpr.errors, SingularityError);
pyo3::import_exception!(uamgpr.errors, DivergenceError);

/// Map a core error to the matching Python exception, `suffix` appended to the problem.
fn error_to_py(err: Error, suffix: &str) -> PyErr {
    match err {
        Error::Invalid { field, problem } => {
            invalid(field, &format!("{}{suffix}", problem.describe()))
        }
        Error::EulerSingularity { axis } => SingularityError::new_err((
            axis,
            format!(
                "angle beyond ±{} deg{suffix}: the Euler-angle autopilot is singular there",
                uam_core::control::EULER_LIMIT_DEG
            ),
        )),
        Error::AllocationRankDeficient => invalid(
            "rotor health",
            &format!(
                "leaves rotors that cannot control thrust, roll, pitch and yaw independently{suffix}"
            ),
        ),
        Error::Diverged { .. } => DivergenceError::new_err(format!("{err}{suffix}")),
    }
}

/// Map a core error to the matching Python exception.
pub(crate) fn to_py(err: Error) -> PyErr {
    error_to_py(err, "")
}

/// [`to_py`] for building an allocator from a list of failed rotors.
fn failed_rotors_err(err: Error) -> PyErr {
    match err {
        Error::AllocationRankDeficient => invalid(
            "failed_rotors",
            "leave rotors that cannot control thrust, roll, pitch and yaw independently",
        ),
        other => to_py(other),
    }
}

/// Map a flight's error to a Python exception that says when it happened.
fn run_to_py(err: RunError<f64>) -> PyErr {
    error_to_py(err.error, &format!(" (at t = {:.4} s)", err.time))
}

/// Two numpy arrays returned together.
type ArrayPair<'py, A> = (Bound<'py, A>, Bound<'py, A>);

fn vec3(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vector3<f64>> {
    Ok(Vector3::from(fixed::<3>(obj, field)?))
}

fn opt_real(obj: Option<&Bound<'_, PyAny>>, field: &str, default: f64) -> PyResult<f64> {
    obj.map_or(Ok(default), |o| real(o, field))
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

fn failed_mask(rotors: Option<&Bound<'_, PyAny>>, field: &str) -> PyResult<[bool; NUM_ROTORS]> {
    let mut mask = [false; NUM_ROTORS];
    let Some(rotors) = rotors else {
        return Ok(mask);
    };
    if rotors.is_instance_of::<PyString>() {
        return Err(invalid(
            field,
            "must be a list of rotor numbers 1..8, not a string",
        ));
    }
    let items = rotors
        .try_iter()
        .map_err(|_| invalid(field, "must be a list of rotor numbers 1..8"))?;
    for (k, item) in items.enumerate() {
        // Rotors are numbered 1..=8 as in the paper.
        let r = integer(&item?, &format!("{field}[{k}]"), 1, NUM_ROTORS as i64)?;
        mask[(r - 1) as usize] = true;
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
    #[pyo3(signature = (*, mass=None, inertia=None, arm=None, actuator_time_constant=None,
        thrust_max=None, coaxial_efficiency=None, torque_coefficient=None, gravity=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        mass: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
        arm: Option<&Bound<'_, PyAny>>,
        actuator_time_constant: Option<&Bound<'_, PyAny>>,
        thrust_max: Option<&Bound<'_, PyAny>>,
        coaxial_efficiency: Option<&Bound<'_, PyAny>>,
        torque_coefficient: Option<&Bound<'_, PyAny>>,
        gravity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let paper = VehicleParams::<f64>::paper();
        let params = VehicleParams {
            mass: opt_real(mass, "mass", paper.mass)?,
            inertia: inertia
                .map(|i| vec3(i, "inertia"))
                .transpose()?
                .unwrap_or(paper.inertia),
            arm: arm
                .map(|a| fixed::<2>(a, "arm"))
                .transpose()?
                .unwrap_or(paper.arm),
            actuator_time_constant: opt_real(
                actuator_time_constant,
                "actuator_time_constant",
                paper.actuator_time_constant,
            )?,
            thrust_max: opt_real(thrust_max, "thrust_max", paper.thrust_max)?,
            coaxial_efficiency: opt_real(
                coaxial_efficiency,
                "coaxial_efficiency",
                paper.coaxial_efficiency,
            )?,
            torque_coefficient: opt_real(
                torque_coefficient,
                "torque_coefficient",
                paper.torque_coefficient,
            )?,
            gravity: opt_real(gravity, "gravity", paper.gravity)?,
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
    fn with_inertia_scaled(&self, factor: &Bound<'_, PyAny>) -> PyResult<Self> {
        let factor = finite_real(factor, "factor")?;
        if factor <= 0.0 {
            return Err(invalid("factor", "must be strictly positive"));
        }
        let inner = self.inner.with_inertia_scaled(factor);
        Ok(PyVehicleParams {
            inner: inner
                .validated()
                .map_err(|_| invalid("factor", "makes a moment of inertia overflow to infinity"))?,
        })
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    /// Pickle support: the keyword arguments that rebuild these parameters.
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<((), Bound<'py, PyDict>)> {
        let p = &self.inner;
        let kw = PyDict::new(py);
        kw.set_item("mass", p.mass)?;
        kw.set_item("inertia", (p.inertia.x, p.inertia.y, p.inertia.z))?;
        kw.set_item("arm", (p.arm[0], p.arm[1]))?;
        kw.set_item("actuator_time_constant", p.actuator_time_constant)?;
        kw.set_item("thrust_max", p.thrust_max)?;
        kw.set_item("coaxial_efficiency", p.coaxial_efficiency)?;
        kw.set_item("torque_coefficient", p.torque_coefficient)?;
        kw.set_item("gravity", p.gravity)?;
        Ok(((), kw))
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
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    /// Pickle support: the keyword arguments that rebuild these gains.
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<((), Bound<'py, PyDict>)> {
        let kw = PyDict::new(py);
        kw.set_item("tau_outer", self.tau_outer())?;
        kw.set_item("tau_inner", self.tau_inner())?;
        Ok(((), kw))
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
    #[pyo3(signature = (params, *, method="saturation_aware", failed_rotors=None))]
    fn new(
        params: &PyVehicleParams,
        method: &str,
        failed_rotors: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let inner = uam_core::Allocator::new(
            &params.inner,
            method_from(method)?,
            failed_mask(failed_rotors, "failed_rotors")?,
        )
        .map_err(failed_rotors_err)?;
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

    /// Allocate many wrenches at once: `wrenches` of shape (n, 4) → throttles (n, 8).
    fn allocate_many<'py>(
        &self,
        py: Python<'py>,
        wrenches: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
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
    /// The disturbance estimate used (rad/s²), shape (3,).
    estimate: Py<PyArray1<f64>>,
    /// Its variance ((rad/s²)²), shape (3,); zero without an estimator that has one.
    estimate_variance: Py<PyArray1<f64>>,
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
    #[pyo3(signature = (params, gains=None, *, allocation="saturation_aware", failed_rotors=None))]
    fn new(
        params: &PyVehicleParams,
        gains: Option<&PyAutopilotGains>,
        allocation: &str,
        failed_rotors: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let gains = gains.map_or_else(uam_core::AutopilotGains::paper, |g| g.inner);
        let inner = uam_core::Autopilot::new(
            params.inner,
            gains,
            method_from(allocation)?,
            failed_mask(failed_rotors, "failed_rotors")?,
        )
        .map_err(failed_rotors_err)?;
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
    #[pyo3(signature = (euler, rates, velocity, command, disturbance_estimate=None, *, estimator=None, dt=None, time=0.0))]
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
        time: f64,
    ) -> PyResult<AutopilotOutput> {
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
            (_, Some(dt)) => finite_real(dt, "dt")?,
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

/// The estimators a flight can use (each flight starts from a fresh copy).
#[derive(Debug, Clone)]
enum EstimatorKind {
    None(NoEstimate),
    Oracle(Oracle<f64>),
    Observer(DisturbanceObserver<f64>),
    Gpr(Box<CoreGp>),
    GprF32(Box<CoreGpF32>),
    Hybrid(Box<HybridEstimator<f64, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }>>),
}

/// The GP estimator of the bindings' capacity.
type CoreGp = GpEstimator<f64, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }>;

/// The f32 GP estimator inside the f64 loop.
type CoreGpF32 = Narrowed<f32, GpEstimator<f32, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }>>;

impl EstimatorKind {
    fn as_estimator(&self) -> &dyn DisturbanceEstimator<f64> {
        match self {
            EstimatorKind::None(n) => n,
            EstimatorKind::Oracle(o) => o,
            EstimatorKind::Observer(o) => o,
            EstimatorKind::Gpr(g) => g.as_ref(),
            EstimatorKind::GprF32(g) => g.as_ref(),
            EstimatorKind::Hybrid(h) => h.as_ref(),
        }
    }

    fn as_estimator_mut(&mut self) -> &mut dyn DisturbanceEstimator<f64> {
        match self {
            EstimatorKind::None(n) => n,
            EstimatorKind::Oracle(o) => o,
            EstimatorKind::Observer(o) => o,
            EstimatorKind::Gpr(g) => g.as_mut(),
            EstimatorKind::GprF32(g) => g.as_mut(),
            EstimatorKind::Hybrid(h) => h.as_mut(),
        }
    }
}

/// What a steppable estimator holds between calls: its state, and the input of the last
/// `estimate` that `update` will use.
#[derive(Debug)]
struct Live {
    kind: EstimatorKind,
    pending: Option<(EstimatorInput<f64>, Estimate<f64>)>,
}

/// A disturbance estimator for the inner loop, built by one of the static methods. Its
/// configuration (`initial`) is what every flight of `simulate` starts from; `estimate`,
/// `update` and `reset` step a live copy for use with `Autopilot.step`.
#[pyclass(frozen, module = "uamgpr._core")]
#[derive(Debug)]
pub struct Estimator {
    initial: EstimatorKind,
    live: std::sync::Mutex<Live>,
    name: &'static str,
    /// The arguments of the static method that built it, for pickling.
    arguments: Py<PyTuple>,
}

impl Estimator {
    /// An estimator whose configuration `build` makes (on a large stack, see
    /// `convert::big_stack`), with its live copy.
    fn of(
        build: impl FnOnce() -> PyResult<EstimatorKind> + Send,
        name: &'static str,
        arguments: Bound<'_, PyTuple>,
    ) -> PyResult<Self> {
        let (initial, live) = big_stack(|| {
            let kind = build()?;
            Ok::<_, PyErr>((kind.clone(), kind))
        })??;
        Ok(Estimator {
            arguments: arguments.unbind(),
            live: std::sync::Mutex::new(Live {
                kind: live,
                pending: None,
            }),
            initial,
            name,
        })
    }

    fn live(&self) -> PyResult<std::sync::MutexGuard<'_, Live>> {
        self.live
            .lock()
            .map_err(|_| pyo3::exceptions::PyRuntimeError::new_err("estimator state poisoned"))
    }

    /// One compensated step of the live copy with `autopilot` (estimate → control →
    /// allocate → update, in the core); a pending `estimate` is dropped.
    fn compensated_step(
        &self,
        autopilot: &uam_core::Autopilot<f64>,
        input: &EstimatorInput<f64>,
        dt: f64,
    ) -> PyResult<Compensated<f64>> {
        let mut live = self.live()?;
        live.pending = None;
        compensated_step(
            autopilot,
            live.kind.as_estimator_mut(),
            input,
            dt,
            UNCHECKED,
        )
        .map_err(to_py)
    }

    /// Estimate for one measurement and command, recording the input for `update`.
    fn estimate_input(&self, input: EstimatorInput<f64>) -> PyResult<Estimate<f64>> {
        let mut live = self.live()?;
        let e = live.kind.as_estimator().estimate(&input).map_err(to_py)?;
        live.pending = Some((input, e));
        Ok(e)
    }

    fn update_pending(&self, moment: &Vector3<f64>, dt: f64) -> PyResult<()> {
        let mut live = self.live()?;
        let Some((input, estimate)) = live.pending.take() else {
            return Err(invalid(
                "update",
                "needs a call of estimate first, in the same control step",
            ));
        };
        live.kind
            .as_estimator_mut()
            .update(&input, &estimate, moment, dt)
            .map_err(to_py)
    }
}

#[pymethods]
impl Estimator {
    /// No compensation (the baseline autopilot).
    #[staticmethod]
    fn none(py: Python<'_>) -> PyResult<Self> {
        Estimator::of(
            || Ok(EstimatorKind::None(NoEstimate)),
            "none",
            PyTuple::empty(py),
        )
    }

    /// The injected disturbance (rad/s²) itself, for reference.
    #[staticmethod]
    fn oracle(py: Python<'_>, disturbance: &Bound<'_, PyAny>) -> PyResult<Self> {
        let d = vec3(disturbance, "disturbance")?;
        let args = PyTuple::new(py, [(d.x, d.y, d.z)])?;
        Estimator::of(|| Ok(EstimatorKind::Oracle(Oracle(d))), "oracle", args)
    }

    /// Chen's nonlinear disturbance observer for the vehicle `model`, gain L (1/s) per axis.
    #[staticmethod]
    #[pyo3(signature = (model, gain=None))]
    fn observer(
        py: Python<'_>,
        model: &PyVehicleParams,
        gain: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let gain = observer_gain(gain, uam_core::estimation::OBSERVER_GAIN)?;
        let obs = DisturbanceObserver::new(&model.inner, gain).map_err(to_py)?;
        let args = (model.clone(), (gain.x, gain.y, gain.z)).into_pyobject(py)?;
        Estimator::of(|| Ok(EstimatorKind::Observer(obs)), "observer", args)
    }

    /// GPR: three core models (p, q, r axes) whose inputs are the named `features` (see
    /// `uamgpr.FEATURES`), one per model input; posterior mean as the estimate, latent
    /// variance alongside if asked. The moment features pass the allocated moments
    /// through a rotor lag of `actuator_time_constant` (s; 0: the previous step's moment).
    /// `dtype` "float64" (float64 core models) or "float32" (float32 core models: the
    /// compensator of a single-precision flight computer, run in f32 inside the f64 loop,
    /// its inputs rounded to f32 and its outputs widened).
    #[staticmethod]
    #[pyo3(signature = (models, features, with_variance=true, actuator_time_constant=0.0, dtype="float64"))]
    fn gpr(
        py: Python<'_>,
        models: Vec<Bound<'_, gp::PyCoreGaussianProcess>>,
        features: Vec<String>,
        with_variance: bool,
        actuator_time_constant: f64,
        dtype: &str,
    ) -> PyResult<Self> {
        let args = (
            handles(&models),
            features.clone(),
            with_variance,
            actuator_time_constant,
            dtype.to_owned(),
        )
            .into_pyobject(py)?;
        match dtype {
            "float64" => {
                let (cores, names) = gp_inputs(&models, &features, |m| m.core_f64(), dtype)?;
                let build = || {
                    let est = gp_estimator(cores, &names, with_variance, actuator_time_constant)?;
                    Ok(EstimatorKind::Gpr(Box::new(est)))
                };
                Estimator::of(build, "gpr", args)
            }
            "float32" => {
                let (cores, names) = gp_inputs(&models, &features, |m| m.core_f32(), dtype)?;
                // Rounded like every other input; out of f32's range it becomes infinite
                // and the core refuses it by name.
                let lag = actuator_time_constant as f32;
                let build = || {
                    let est = gp_estimator(cores, &names, with_variance, lag)?;
                    Ok(EstimatorKind::GprF32(Box::new(Narrowed::new(est))))
                };
                Estimator::of(build, "gpr", args)
            }
            _ => Err(invalid(
                "dtype",
                &format!("must be 'float64' or 'float32', got {dtype:?}"),
            )),
        }
    }

    /// GP + observer (`hybrid`): the GP mean, weighted by clamp(1 − σ²/σ_prior², 0, 1),
    /// as feed-forward, and Chen's observer for the vehicle `model` with gain L (1/s, 30
    /// by default) on the residual. The moment features use the model's rotor lag.
    #[staticmethod]
    #[pyo3(signature = (models, features, model, gain=None))]
    fn hybrid(
        py: Python<'_>,
        models: Vec<Bound<'_, gp::PyCoreGaussianProcess>>,
        features: Vec<String>,
        model: &PyVehicleParams,
        gain: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let gain = observer_gain(gain, HYBRID_OBSERVER_GAIN)?;
        let (cores, names) = gp_inputs(&models, &features, |m| m.core_f64(), "float64")?;
        let vehicle = model.inner;
        let observer = DisturbanceObserver::new(&vehicle, gain).map_err(to_py)?;
        let build = move || {
            let gp = gp_estimator(cores, &names, true, vehicle.actuator_time_constant)?;
            let est = HybridEstimator::new(gp, observer, None).map_err(to_py)?;
            Ok(EstimatorKind::Hybrid(Box::new(est)))
        };
        let args = (
            handles(&models),
            features,
            model.clone(),
            (gain.x, gain.y, gain.z),
        )
            .into_pyobject(py)?;
        Estimator::of(build, "hybrid", args)
    }

    /// The hybrid estimator learning in flight (`online`): a sliding window of at most
    /// `window` points per axis (the models' own points first), a point (x, d̂) inserted
    /// when |d̂ − μ(x)| > `error_threshold` (rad/s²) or σ²(x) > `variance_threshold`
    /// ((rad/s²)²), checked at most every `min_interval` s per axis and only while the
    /// axis's rate is at most `max_rate` (rad/s); a full window gives
    /// up its oldest point or the one nearest the new point (`removal`: "oldest" or
    /// "nearest").
    #[staticmethod]
    #[pyo3(signature = (models, features, model, gain=None, window=None, error_threshold=None,
        variance_threshold=None, min_interval=None, max_rate=None, removal="nearest"))]
    #[allow(clippy::too_many_arguments)]
    fn online(
        py: Python<'_>,
        models: Vec<Bound<'_, gp::PyCoreGaussianProcess>>,
        features: Vec<String>,
        model: &PyVehicleParams,
        gain: Option<&Bound<'_, PyAny>>,
        window: Option<&Bound<'_, PyAny>>,
        error_threshold: Option<&Bound<'_, PyAny>>,
        variance_threshold: Option<&Bound<'_, PyAny>>,
        min_interval: Option<&Bound<'_, PyAny>>,
        max_rate: Option<&Bound<'_, PyAny>>,
        removal: &str,
    ) -> PyResult<Self> {
        let gain = observer_gain(gain, HYBRID_OBSERVER_GAIN)?;
        let defaults = LearningConfig::<f64>::default();
        let window_points = match window {
            Some(w) => integer(w, "window", 1, gp::CORE_CAPACITY as i64 - 1)?,
            None => defaults.window as i64,
        };
        let removal_kind = match removal {
            "oldest" => Removal::Oldest,
            "nearest" => Removal::Nearest,
            _ => {
                return Err(invalid(
                    "removal",
                    &format!("must be 'oldest' or 'nearest', got {removal:?}"),
                ));
            }
        };
        let real = |v: Option<&Bound<'_, PyAny>>, name: &str, default: f64| -> PyResult<f64> {
            let Some(v) = v else { return Ok(default) };
            let x: f64 = real(v, name)?;
            if x.is_nan() {
                return Err(invalid(name, "is NaN"));
            }
            Ok(x)
        };
        // An infinite variance threshold means "never on variance"; the core wants a
        // finite number, and f64::MAX never fires either.
        let variance = real(
            variance_threshold,
            "variance_threshold",
            defaults.variance_threshold,
        )?;
        let variance = if variance == f64::INFINITY {
            f64::MAX
        } else {
            variance
        };
        let learning = LearningConfig {
            window: usize::try_from(window_points).unwrap_or(1),
            error_threshold: real(error_threshold, "error_threshold", defaults.error_threshold)?,
            variance_threshold: variance,
            min_interval: real(min_interval, "min_interval", defaults.min_interval)?,
            max_rate: real(max_rate, "max_rate", defaults.max_rate)?,
            removal: removal_kind,
        };
        let (cores, names) = gp_inputs(&models, &features, |m| m.core_f64(), "float64")?;
        let held = cores.iter().map(|m| m.len()).max().unwrap_or(0);
        let vehicle = model.inner;
        let observer = DisturbanceObserver::new(&vehicle, gain).map_err(to_py)?;
        let build = move || {
            let gp = gp_estimator(cores, &names, true, vehicle.actuator_time_constant)?;
            let est = HybridEstimator::new(gp, observer, Some(learning)).map_err(|e| match e {
                uam_core::Error::Invalid {
                    field: "window",
                    problem: uam_core::Problem::WrongSize,
                } => invalid(
                    "window",
                    &format!(
                        "of {window_points} points is smaller than the {held} points the models hold"
                    ),
                ),
                e => to_py(e),
            })?;
            Ok(EstimatorKind::Hybrid(Box::new(est)))
        };
        let args = (
            handles(&models),
            features,
            model.clone(),
            (gain.x, gain.y, gain.z),
            window_points,
            learning.error_threshold,
            variance,
            learning.min_interval,
            learning.max_rate,
            removal.to_owned(),
        )
            .into_pyobject(py)?;
        Estimator::of(build, "online", args)
    }

    /// Points the live copy's learning window inserted, removed and refused, per axis
    /// (all zero for an estimator that does not learn).
    fn learning_stats(&self) -> PyResult<std::collections::HashMap<&'static str, [u32; 3]>> {
        let live = self.live()?;
        let stats = match &live.kind {
            EstimatorKind::Hybrid(h) => h.learning_stats(),
            _ => uam_core::estimation::LearningStats::default(),
        };
        Ok([
            ("inserted", stats.inserted),
            ("removed", stats.removed),
            ("refused", stats.refused),
        ]
        .into_iter()
        .collect())
    }

    /// Value equality: built by the same method from equal arguments.
    fn __eq__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        let Ok(other) = other.cast::<Estimator>() else {
            return Ok(false);
        };
        let other = other.get();
        Ok(self.name == other.name && self.arguments.bind(py).eq(other.arguments.bind(py))?)
    }

    /// Pickle support: the static method that built this estimator and its arguments
    /// (the live state of `estimate`/`update` is not kept).
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let method = py
            .import("uamgpr._core")?
            .getattr("Estimator")?
            .getattr(self.name)?;
        Ok((method, self.arguments.bind(py).clone()))
    }

    /// "none", "oracle", "observer", "gpr", "hybrid" or "online".
    #[getter]
    fn kind(&self) -> &'static str {
        self.name
    }

    /// The estimate (mean, variance) (rad/s², (rad/s²)²) for this control step's
    /// measurement and attitude command, without changing the estimator; the input is
    /// kept for `update`.
    #[pyo3(signature = (euler, rates, velocity, command, time=0.0))]
    fn estimate<'py>(
        &self,
        py: Python<'py>,
        euler: &Bound<'py, PyAny>,
        rates: &Bound<'py, PyAny>,
        velocity: &Bound<'py, PyAny>,
        command: &Bound<'py, PyAny>,
        time: f64,
    ) -> PyResult<ArrayPair<'py, PyArray1<f64>>> {
        let input = EstimatorInput {
            time,
            measurement: Measurement {
                euler: vec3(euler, "euler")?,
                rates: vec3(rates, "rates")?,
                velocity: vec3(velocity, "velocity")?,
            },
            command: vec3(command, "command")?,
        };
        let e = self.estimate_input(input)?;
        Ok((
            PyArray1::from_slice(py, e.mean.as_slice()),
            PyArray1::from_slice(py, e.variance.as_slice()),
        ))
    }

    /// Advance the estimator after allocation with the moment the rotors were given
    /// (N·m) over the control period `dt` (s), for the input of the last `estimate`.
    fn update(&self, allocated_moment: &Bound<'_, PyAny>, dt: &Bound<'_, PyAny>) -> PyResult<()> {
        let m = vec3(allocated_moment, "allocated_moment")?;
        let dt = finite_real(dt, "dt")?;
        self.update_pending(&m, dt)
    }

    /// Back to the state a flight starts from.
    fn reset(&self) -> PyResult<()> {
        let mut live = self.live()?;
        let fresh = big_stack(|| self.initial.clone())?;
        live.kind = fresh;
        live.pending = None;
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!("Estimator.{}()", self.name)
    }
}

/// The observer gain (argument `observer_gain`), or `default` on every axis.
fn observer_gain(gain: Option<&Bound<'_, PyAny>>, default: f64) -> PyResult<Vector3<f64>> {
    Ok(gain
        .map(|g| vec3(g, "observer_gain"))
        .transpose()?
        .unwrap_or_else(|| Vector3::repeat(default)))
}

/// Handles on the models, for pickling.
fn handles(models: &[Bound<'_, gp::PyCoreGaussianProcess>]) -> Vec<Py<gp::PyCoreGaussianProcess>> {
    models.iter().map(|m| m.clone().unbind()).collect()
}

/// The three core models of scalar `T` (p, q, r; `core` picks them, `dtype` names the
/// scalar in the error) and the features named, checked against each other.
fn gp_inputs<'a, T: uam_core::Real>(
    models: &'a [Bound<'_, gp::PyCoreGaussianProcess>],
    features: &[String],
    core: impl Fn(&'a gp::PyCoreGaussianProcess) -> Option<&'a gp::CoreModel<T>>,
    dtype: &str,
) -> PyResult<([&'a gp::CoreModel<T>; 3], Vec<Feature>)> {
    let [p, q, r] = models else {
        return Err(invalid(
            "models",
            "must be three models, for the p, q and r axes",
        ));
    };
    let core = |m: &'a Bound<'_, gp::PyCoreGaussianProcess>| {
        core(m.get()).ok_or_else(|| {
            invalid(
                "models",
                &format!("must be {dtype} core models (GaussianProcess.to_core({dtype:?}))"),
            )
        })
    };
    let mut names = Vec::with_capacity(features.len());
    for name in features {
        names.push(Feature::from_name(name).ok_or_else(|| {
            let known: Vec<&str> = Feature::ALL.iter().map(|f| f.name()).collect();
            invalid(
                "features",
                &format!(
                    "has an unknown feature {name:?} (known: {})",
                    known.join(", ")
                ),
            )
        })?);
    }
    let dims: Vec<usize> = models.iter().map(|m| m.get().n_inputs()).collect();
    if dims.iter().any(|&d| d != names.len()) {
        return Err(invalid(
            "features",
            &format!(
                "names {} inputs but the models have {:?}: give one feature per model input",
                names.len(),
                dims
            ),
        ));
    }
    Ok(([core(p)?, core(q)?, core(r)?], names))
}

/// The core GP estimator of three models (copied) and their features; run it on a large
/// stack (`convert::big_stack`).
fn gp_estimator<T: uam_core::Real>(
    models: [&gp::CoreModel<T>; 3],
    features: &[Feature],
    with_variance: bool,
    actuator_time_constant: T,
) -> PyResult<GpEstimator<T, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }>> {
    let [p, q, r] = models;
    GpEstimator::new([p.clone(), q.clone(), r.clone()], features, with_variance)
        .and_then(|e| e.with_actuator_lag(actuator_time_constant))
        .map_err(to_py)
}

/// Most gusts one flight can carry.
const MAX_GUSTS: usize = 8;

/// The disturbance models of a flight from Python: the paper's constant d, a mean wind,
/// up to [`MAX_GUSTS`] gusts and Dryden turbulence.
type Conditions = (
    (Constant<f64>, MeanWind<f64>),
    (Gusts<f64, MAX_GUSTS>, Option<Dryden<f64>>),
);

/// `dict[key]`, or an error naming `prefix.key` as missing.
fn item<'py>(d: &Bound<'py, PyAny>, prefix: &str, key: &str) -> PyResult<Bound<'py, PyAny>> {
    let d = d
        .cast::<PyDict>()
        .map_err(|_| invalid(prefix, "must be a dict"))?;
    d.get_item(key)?
        .ok_or_else(|| invalid(&format!("{prefix}.{key}"), "is missing"))
}

fn item_real(d: &Bound<'_, PyAny>, prefix: &str, key: &str) -> PyResult<f64> {
    finite_real(&item(d, prefix, key)?, &format!("{prefix}.{key}"))
}

fn item_vec3(d: &Bound<'_, PyAny>, prefix: &str, key: &str) -> PyResult<Vector3<f64>> {
    vec3(&item(d, prefix, key)?, &format!("{prefix}.{key}"))
}

fn item_seed(d: &Bound<'_, PyAny>, prefix: &str) -> PyResult<u64> {
    let seed = integer(
        &item(d, prefix, "seed")?,
        &format!("{prefix}.seed"),
        0,
        i64::MAX,
    )?;
    Ok(seed as u64)
}

fn aero_from(d: &Bound<'_, PyAny>) -> PyResult<RotorAero<f64>> {
    let p = "aero";
    Ok(RotorAero {
        rotor_drag: item_real(d, p, "rotor_drag")?,
        flapping: item_real(d, p, "flapping")?,
        reference_thrust: item_real(d, p, "reference_thrust")?,
        rotor_height: item_real(d, p, "rotor_height")?,
        drag_area: item_vec3(d, p, "drag_area")?,
        centre_of_pressure: item_vec3(d, p, "centre_of_pressure")?,
        air_density: item_real(d, p, "air_density")?,
    })
}

fn gust_from(d: &Bound<'_, PyAny>, k: usize) -> PyResult<Gust<f64>> {
    let p = format!("gusts[{k}]");
    let shape: String = item(d, &p, "shape")?
        .extract()
        .map_err(|_| invalid(&format!("{p}.shape"), "must be a string"))?;
    let shape = match shape.as_str() {
        "full" => GustShape::FullCosine,
        "ramp_hold" => GustShape::RampHold,
        other => {
            return Err(invalid(
                &format!("{p}.shape"),
                &format!("must be 'full' or 'ramp_hold', got {other:?}"),
            ));
        }
    };
    Gust::new(
        shape,
        item_real(d, &p, "onset")?,
        item_vec3(d, &p, "amplitude")?,
        item_vec3(d, &p, "length")?,
        item_real(d, &p, "speed")?,
    )
    .map_err(to_py)
}

fn turbulence_config(d: &Bound<'_, PyAny>) -> PyResult<DrydenConfig<f64>> {
    let p = "turbulence";
    Ok(DrydenConfig {
        altitude: item_real(d, p, "altitude")?,
        wind_speed_20ft: item_real(d, p, "wind_speed_20ft")?,
        airspeed: item_real(d, p, "airspeed")?,
        min_airspeed: item_real(d, p, "min_airspeed")?,
        direction: item_real(d, p, "direction")?,
        seed: item_seed(d, p)?,
    })
}

fn sensors_from(d: &Bound<'_, PyAny>) -> PyResult<SensorConfig<f64>> {
    let p = "sensors";
    let delay = integer(
        &item(d, p, "delay_steps")?,
        "sensors.delay_steps",
        0,
        uam_core::vehicle::MAX_DELAY_STEPS as i64,
    )?;
    Ok(SensorConfig {
        gyro_noise_density: item_real(d, p, "gyro_noise_density")?,
        gyro_bias_random_walk: item_real(d, p, "gyro_bias_random_walk")?,
        gyro_bias: item_vec3(d, p, "gyro_bias")?,
        attitude_noise: item_real(d, p, "attitude_noise")?,
        attitude_bias: item_vec3(d, p, "attitude_bias")?,
        delay_steps: delay as usize,
        seed: item_seed(d, p)?,
    })
}

fn event_from(d: &Bound<'_, PyAny>, k: usize) -> PyResult<TimedEvent<f64>> {
    let p = format!("events[{k}]");
    let kind: String = item(d, &p, "kind")?
        .extract()
        .map_err(|_| invalid(&format!("{p}.kind"), "must be a string"))?;
    let time = item_real(d, &p, "time")?;
    let event = match kind.as_str() {
        "rotor_fault" => {
            let rotor = integer(
                &item(d, &p, "rotor")?,
                &format!("{p}.rotor"),
                1,
                NUM_ROTORS as i64,
            )?;
            Event::RotorFault {
                rotor: (rotor - 1) as usize,
                health: item_real(d, &p, "health")?,
                detection_delay: item_real(d, &p, "detection_delay")?,
            }
        }
        "payload" => Event::Payload(PayloadChange {
            mass: item_real(d, &p, "mass")?,
            position: item_vec3(d, &p, "position")?,
        }),
        "rate_disturbance" => Event::Disturbance(DisturbanceChange::AngularAcceleration(
            item_vec3(d, &p, "value")?,
        )),
        "mean_wind" => Event::Disturbance(DisturbanceChange::MeanWind(item_vec3(d, &p, "value")?)),
        other => {
            return Err(invalid(
                &format!("{p}.kind"),
                &format!(
                    "must be 'rotor_fault', 'payload', 'rate_disturbance' or 'mean_wind', got {other:?}"
                ),
            ));
        }
    };
    Ok(TimedEvent { time, event })
}

fn list<'py>(obj: Option<&Bound<'py, PyAny>>, field: &str) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let Some(obj) = obj else {
        return Ok(Vec::new());
    };
    obj.try_iter()
        .map_err(|_| invalid(field, "must be a list"))?
        .collect()
}

/// Fly a closed loop inside Rust with the interpreter released; returns a dict of arrays.
#[pyfunction]
#[pyo3(signature = (plant, autopilot, *, disturbance, command_times, command_euler,
    duration, dt, substeps=None, plant_failed_rotors=None, estimator=None, cg_offset=None,
    aero=None, wind=None, gusts=None, turbulence=None, sensors=None, events=None,
    max_samples=None, reduce=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    plant: &PyVehicleParams,
    autopilot: &PyAutopilot,
    disturbance: &Bound<'py, PyAny>,
    command_times: &Bound<'py, PyAny>,
    command_euler: &Bound<'py, PyAny>,
    duration: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    substeps: Option<&Bound<'py, PyAny>>,
    plant_failed_rotors: Option<&Bound<'py, PyAny>>,
    estimator: Option<&Estimator>,
    cg_offset: Option<&Bound<'py, PyAny>>,
    aero: Option<&Bound<'py, PyAny>>,
    wind: Option<&Bound<'py, PyAny>>,
    gusts: Option<&Bound<'py, PyAny>>,
    turbulence: Option<&Bound<'py, PyAny>>,
    sensors: Option<&Bound<'py, PyAny>>,
    events: Option<&Bound<'py, PyAny>>,
    max_samples: Option<&Bound<'py, PyAny>>,
    reduce: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let times = finite_vector(command_times, "command_times")?;
    let (euler, rows, _) = finite_matrix(command_euler, "command_euler", Some(3))?;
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
    let duration = finite_real(duration, "duration")?;
    let dt = finite_real(dt, "dt")?;
    if duration <= 0.0 {
        return Err(invalid("duration", "must be strictly positive"));
    }
    if dt <= 0.0 {
        return Err(invalid("dt", "must be strictly positive"));
    }
    let substeps = substeps.map_or(Ok(1), |s| integer(s, "substeps", 1, MAX_SUBSTEPS))? as u32;
    let max_samples = max_samples.map_or(Ok(DEFAULT_MAX_SAMPLES), |m| {
        integer(m, "max_samples", 1, i64::MAX)
    })? as u64;
    let samples = (duration / dt).round();
    if samples < 1.0 {
        return Err(invalid(
            "duration",
            &format!("is shorter than one control period ({dt} s)"),
        ));
    }
    if samples > max_samples as f64 {
        return Err(invalid(
            "duration",
            &format!(
                "gives {samples:.3e} samples at dt = {dt} s ({:.3e} bytes of results), more than \
                 max_samples = {max_samples}; shorten the flight, lower the rate or raise max_samples",
                samples * (ROW * 8) as f64
            ),
        ));
    }
    let steps = samples as usize;
    if samples * f64::from(substeps) > MAX_INTEGRATION_STEPS {
        return Err(invalid(
            "substeps",
            &format!(
                "gives {:.3e} integration steps in all, more than {MAX_INTEGRATION_STEPS:.0e}",
                samples * f64::from(substeps)
            ),
        ));
    }
    let mut plant = Plant::new(
        plant.inner,
        failed_mask(plant_failed_rotors, "plant_failed_rotors")?,
    )
    .map_err(to_py)?;
    if let Some(r) = cg_offset {
        plant = plant.with_cg_offset(vec3(r, "cg_offset")?).map_err(to_py)?;
    }
    if let Some(a) = aero {
        plant = plant.with_aero(aero_from(a)?).map_err(to_py)?;
    }
    let mut closed = ClosedLoop::new(plant, autopilot.inner, dt, substeps).map_err(to_py)?;
    if let Some(s) = sensors {
        closed = closed.with_sensors(sensors_from(s)?).map_err(to_py)?;
    }
    let constant = Constant::new(vec3(disturbance, "disturbance")?).map_err(to_py)?;
    let mean = wind
        .map(|w| vec3(w, "wind"))
        .transpose()?
        .unwrap_or_else(Vector3::zeros);
    let mean = MeanWind::new(mean).map_err(to_py)?;
    let gust_list = list(gusts, "gusts")?;
    if gust_list.len() > MAX_GUSTS {
        return Err(invalid(
            "gusts",
            &format!("holds {} gusts; at most {MAX_GUSTS}", gust_list.len()),
        ));
    }
    let gust_models: Vec<Gust<f64>> = gust_list
        .iter()
        .enumerate()
        .map(|(k, g)| gust_from(g, k))
        .collect::<PyResult<_>>()?;
    let gust_models = Gusts::new(&gust_models).map_err(to_py)?;
    let dryden = turbulence
        .map(|t| {
            let config = turbulence_config(t)?;
            Dryden::new(config, closed.integration_step()).map_err(to_py)
        })
        .transpose()?;
    let mut conditions: Conditions = ((constant, mean), (gust_models, dryden));
    let event_list: Vec<TimedEvent<f64>> = list(events, "events")?
        .iter()
        .enumerate()
        .map(|(k, e)| event_from(e, k))
        .collect::<PyResult<_>>()?;
    let plan = FlightPlan {
        commands: &commands,
        events: &event_list,
    };
    plan.validated().map_err(to_py)?;
    let initial = estimator.map(|e| &e.initial);
    if let Some(spec) = reduce {
        // Metrics reduced while flying: no history is kept (issue 10).
        let mut reducer = reduce::Reducer::from_py(spec, steps)?;
        py.detach(|| {
            big_stack(|| {
                let mut estimator =
                    initial.map_or(EstimatorKind::None(NoEstimate), EstimatorKind::clone);
                let mut state = closed.hover_state();
                let c = &mut conditions;
                closed.run(
                    &mut state,
                    &plan,
                    steps,
                    c,
                    estimator.as_estimator_mut(),
                    |s: &Sample<f64>| reducer.push(s),
                )
            })
        })?
        .map_err(run_to_py)?;
        let out = PyDict::new(py);
        out.set_item("reduced", reducer.into_py(py)?)?;
        return Ok(out);
    }
    let rows = py.detach(|| {
        big_stack(|| {
            let mut estimator =
                initial.map_or(EstimatorKind::None(NoEstimate), EstimatorKind::clone);
            let mut rows = Vec::with_capacity(steps * ROW);
            let mut state = closed.hover_state();
            let sink = |s: &Sample<f64>| push_row(&mut rows, s);
            let c = &mut conditions;
            closed
                .run(
                    &mut state,
                    &plan,
                    steps,
                    c,
                    estimator.as_estimator_mut(),
                    sink,
                )
                .map(|()| rows)
        })
    })?;
    let rows = rows.map_err(run_to_py)?;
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

/// Default bound on a flight's samples (control steps): 2 million, about 0.9 GB of
/// results at 57 values per sample.
const DEFAULT_MAX_SAMPLES: i64 = 2_000_000;
/// Most RK4 substeps per control period.
const MAX_SUBSTEPS: i64 = 10_000;
/// Most RK4 steps of one flight (about half an hour on this machine).
const MAX_INTEGRATION_STEPS: f64 = 2e9;

/// A Dryden turbulence time series (NED, m/s), `n` samples `dt` apart, from the
/// configuration dict `turbulence` (see `simulate`).
#[pyfunction]
fn turbulence_series<'py>(
    py: Python<'py>,
    turbulence: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    n: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let config = turbulence_config(turbulence)?;
    let dt = finite_real(dt, "dt")?;
    let n = integer(n, "n", 1, 100_000_000)? as usize;
    let mut model = Dryden::new(config, dt).map_err(to_py)?;
    let state = uam_core::PlantState::at_rest(0.0);
    let out = py.detach(|| {
        let mut out = Vec::with_capacity(3 * n);
        for k in 0..n {
            out.extend_from_slice(model.sample(dt * k as f64, &state).wind.as_slice());
        }
        out
    });
    PyArray1::from_vec(py, out).reshape([n, 3])
}

/// σ (m/s) and L (m) per turbulence axis (u, v, w) and the advection speed V (m/s) of the
/// configuration dict `turbulence`, from the core (MIL-F-8785C, low altitude).
#[pyfunction]
fn turbulence_scales(turbulence: &Bound<'_, PyAny>) -> PyResult<TurbulenceScales> {
    let s = turbulence_config(turbulence)?.scales().map_err(to_py)?;
    let v = |v: &Vector3<f64>| (v.x, v.y, v.z);
    Ok((v(&s.sigma), v(&s.length), s.speed))
}

/// ((σ_u, σ_v, σ_w), (L_u, L_v, L_w), V).
type TurbulenceScales = ((f64, f64, f64), (f64, f64, f64), f64);

/// The measured rates minus the true rates of a vehicle at rest (rad/s), `n` control
/// steps `dt` apart, from the sensor configuration dict `sensors` (see `simulate`), and
/// the gyro bias at each step.
#[pyfunction]
fn gyro_errors<'py>(
    py: Python<'py>,
    sensors: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    n: &Bound<'py, PyAny>,
) -> PyResult<ArrayPair<'py, PyArray2<f64>>> {
    let config = sensors_from(sensors)?;
    let dt = finite_real(dt, "dt")?;
    if dt <= 0.0 {
        return Err(invalid("dt", "must be strictly positive"));
    }
    let n = integer(n, "n", 1, 100_000_000)? as usize;
    let mut model = uam_core::vehicle::Sensors::new(SensorConfig {
        delay_steps: 0,
        ..config
    })
    .map_err(to_py)?;
    let truth = Measurement {
        euler: Vector3::zeros(),
        rates: Vector3::zeros(),
        velocity: Vector3::zeros(),
    };
    let (errors, bias) = py.detach(|| {
        let mut errors = Vec::with_capacity(3 * n);
        let mut bias = Vec::with_capacity(3 * n);
        for _ in 0..n {
            bias.extend_from_slice(model.gyro_bias().as_slice());
            errors.extend_from_slice(model.measure(&truth, dt).rates.as_slice());
        }
        (errors, bias)
    });
    Ok((
        PyArray1::from_vec(py, errors).reshape([n, 3])?,
        PyArray1::from_vec(py, bias).reshape([n, 3])?,
    ))
}

/// The columns of a simulation result and their widths, in row order.
const COLUMNS: [(&str, usize); 16] = [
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
    ("wind", 3),
    ("measured_euler", 3),
    ("measured_rates", 3),
];

/// Values per sample: the sum of the widths in [`COLUMNS`].
const ROW: usize = 1 + 3 * 13 + NUM_ROTORS + 4;

/// Append one sample as a row of [`ROW`] values laid out as [`COLUMNS`].
fn push_row(rows: &mut Vec<f64>, s: &Sample<f64>) {
    let mut row = [0.0; ROW];
    let parts: [&[f64]; 16] = [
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
        s.wind.as_slice(),
        s.measured_euler.as_slice(),
        s.measured_rates.as_slice(),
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
    m.add_function(wrap_pyfunction!(turbulence_series, m)?)?;
    m.add_function(wrap_pyfunction!(turbulence_scales, m)?)?;
    m.add_function(wrap_pyfunction!(gyro_errors, m)?)?;
    m.add("MAX_GUSTS", MAX_GUSTS)?;
    m.add("MAX_DELAY_STEPS", uam_core::vehicle::MAX_DELAY_STEPS)?;
    m.add("DEFAULT_MAX_SAMPLES", DEFAULT_MAX_SAMPLES)?;
    m.add("NUM_ROTORS", NUM_ROTORS)?;
    m.add("EULER_LIMIT_DEG", uam_core::control::EULER_LIMIT_DEG)?;
    gp::register(m)?;
    Ok(())
}
