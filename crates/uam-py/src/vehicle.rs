//! `VehicleParams` and `AutopilotGains`: frozen classes validated once, by the core.

use crate::convert::*;
use crate::errors::*;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use uam_core::VehicleParams;

/// Physical parameters of the octa-rotor (paper Table 1 plus documented assumptions).
#[pyclass(
    frozen,
    name = "VehicleParams",
    module = "uamgpr._core",
    from_py_object
)]
#[derive(Clone, Debug)]
pub struct PyVehicleParams {
    pub(crate) inner: VehicleParams<f64>,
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
    pub(crate) inner: uam_core::AutopilotGains<f64>,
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
