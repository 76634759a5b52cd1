//! Flight conditions as frozen classes validated once, by the core, as `VehicleParams`:
//! `WindConfig`, `GustConfig`, `TurbulenceConfig`, `RotorAeroConfig`, `SensorConfig`
//! (the events are in `events`).
//!
//! Each constructor takes SI keywords and a `path` (where the value sits, e.g.
//! `"turbulence"`, `"gusts[2]"`, `"events[0]"`): this module converts the Python values
//! (their type and shape, nothing else), calls the core's one validation of the config,
//! and maps its error, which names the bare field (`"altitude"`), to
//! `ParameterError("{path}.{field}", problem)`. The values are the core's from then on:
//! `simulate` and the series functions take these objects, not dicts.

use crate::convert::*;

use nalgebra::Vector3;
use pyo3::prelude::*;
use pyo3::types::PyString;
use uam_core::Error;
use uam_core::environment::{
    DRYDEN_ALTITUDE_RANGE, DRYDEN_MAX_SPEED, DrydenConfig, Gust, GustShape, MeanWind,
};
use uam_core::vehicle::{MAX_DELAY_STEPS, MAX_SENSOR_ERROR, RotorAero, SensorConfig};

/// A core error at `path`: `Invalid { field }` becomes `ParameterError("{path}.{field}")`
/// with `note(field)` (a range the core's [`uam_core::Problem`] does not spell out)
/// appended to the problem; any other error as everywhere ([`crate::to_py`]).
pub(crate) fn at_path(path: &str, err: Error, note: fn(&str) -> &'static str) -> PyErr {
    match err {
        Error::Invalid { field, problem } => invalid(
            &format!("{path}.{field}"),
            &format!("{}{}", problem.describe(), note(field)),
        ),
        other => crate::to_py(other),
    }
}

pub(crate) fn no_note(_: &str) -> &'static str {
    ""
}

pub(crate) fn tuple3(v: &Vector3<f64>) -> (f64, f64, f64) {
    (v.x, v.y, v.z)
}

/// A seed, 0 … 2⁶³ − 1 (TOML and SQLite hold a signed 64-bit integer).
fn seed(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<u64> {
    Ok(integer(obj, field, 0, i64::MAX)? as u64)
}

/// A steady wind (NED, m/s), [`MeanWind::new`]'s check.
#[pyclass(frozen, name = "WindConfig", module = "uamgpr._core", from_py_object)]
#[derive(Clone, Debug)]
pub struct WindConfig {
    pub(crate) inner: Vector3<f64>,
}

#[pymethods]
impl WindConfig {
    #[new]
    #[pyo3(signature = (*, north, east, down, path="wind"))]
    fn new(
        north: &Bound<'_, PyAny>,
        east: &Bound<'_, PyAny>,
        down: &Bound<'_, PyAny>,
        path: &str,
    ) -> PyResult<Self> {
        let v = Vector3::new(
            real(north, &format!("{path}.north"))?,
            real(east, &format!("{path}.east"))?,
            real(down, &format!("{path}.down"))?,
        );
        MeanWind::new(v).map_err(|e| at_path(path, e, no_note))?;
        Ok(WindConfig { inner: v })
    }
    /// (north, east, down) (m/s).
    #[getter]
    fn vector(&self) -> (f64, f64, f64) {
        tuple3(&self.inner)
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        format!("WindConfig(vector={:?})", self.vector())
    }
}

/// A discrete 1-cos gust, [`Gust::new`]'s check.
#[pyclass(frozen, name = "GustConfig", module = "uamgpr._core", from_py_object)]
#[derive(Clone, Debug)]
pub struct GustConfig {
    pub(crate) inner: Gust<f64>,
}

#[pymethods]
impl GustConfig {
    #[new]
    #[pyo3(signature = (*, onset, amplitude, length, speed, shape, path="gust"))]
    fn new(
        onset: &Bound<'_, PyAny>,
        amplitude: &Bound<'_, PyAny>,
        length: &Bound<'_, PyAny>,
        speed: &Bound<'_, PyAny>,
        shape: &Bound<'_, PyAny>,
        path: &str,
    ) -> PyResult<Self> {
        let name = shape
            .cast::<PyString>()
            .ok()
            .and_then(|s| s.to_str().ok().map(str::to_owned));
        let shape = match name.as_deref() {
            Some("full") => GustShape::FullCosine,
            Some("ramp_hold") => GustShape::RampHold,
            _ => {
                return Err(invalid(
                    &format!("{path}.shape"),
                    &format!("must be 'full' or 'ramp_hold', got {}", shape.repr()?),
                ));
            }
        };
        let inner = Gust::new(
            shape,
            real(onset, &format!("{path}.onset"))?,
            real3(amplitude, &format!("{path}.amplitude"))?,
            real3(length, &format!("{path}.length"))?,
            real(speed, &format!("{path}.speed"))?,
        )
        .map_err(|e| at_path(path, e, no_note))?;
        Ok(GustConfig { inner })
    }
    /// Onset (s).
    #[getter]
    fn onset(&self) -> f64 {
        self.inner.onset()
    }
    /// Amplitude per NED axis (m/s).
    #[getter]
    fn amplitude(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.amplitude())
    }
    /// Gust length per NED axis (m).
    #[getter]
    fn length(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.length())
    }
    /// Penetration speed (m/s).
    #[getter]
    fn speed(&self) -> f64 {
        self.inner.speed()
    }
    /// "full" or "ramp_hold".
    #[getter]
    fn shape(&self) -> &'static str {
        match self.inner.shape() {
            GustShape::FullCosine => "full",
            GustShape::RampHold => "ramp_hold",
        }
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        format!(
            "GustConfig(onset={}, amplitude={:?}, length={:?}, speed={}, shape={:?})",
            self.onset(),
            self.amplitude(),
            self.length(),
            self.speed(),
            self.shape()
        )
    }
}

fn dryden_note(field: &str) -> &'static str {
    const { assert!(DRYDEN_ALTITUDE_RANGE.0 == 10.0 * 0.3048) };
    const { assert!(DRYDEN_ALTITUDE_RANGE.1 == 1000.0 * 0.3048) };
    const { assert!(DRYDEN_MAX_SPEED == 343.0) };
    match field {
        "altitude" => ": 3.048..304.8 m (10..1000 ft, the low-altitude Dryden form of MIL-F-8785C)",
        "wind_speed_20ft" | "airspeed" | "min_airspeed" => {
            ": at most 343 m/s (the speed of sound; MIL-F-8785C's forms are for subsonic flight)"
        }
        _ => "",
    }
}

/// Dryden turbulence, [`DrydenConfig::validated`]'s check.
#[pyclass(
    frozen,
    name = "TurbulenceConfig",
    module = "uamgpr._core",
    from_py_object
)]
#[derive(Clone, Debug)]
pub struct TurbulenceConfig {
    pub(crate) inner: DrydenConfig<f64>,
}

#[pymethods]
impl TurbulenceConfig {
    #[new]
    #[pyo3(signature = (*, wind_speed_20ft, altitude, airspeed, min_airspeed, direction, seed,
        path="turbulence"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        wind_speed_20ft: &Bound<'_, PyAny>,
        altitude: &Bound<'_, PyAny>,
        airspeed: &Bound<'_, PyAny>,
        min_airspeed: &Bound<'_, PyAny>,
        direction: &Bound<'_, PyAny>,
        seed: &Bound<'_, PyAny>,
        path: &str,
    ) -> PyResult<Self> {
        let config = DrydenConfig {
            altitude: real(altitude, &format!("{path}.altitude"))?,
            wind_speed_20ft: real(wind_speed_20ft, &format!("{path}.wind_speed_20ft"))?,
            airspeed: real(airspeed, &format!("{path}.airspeed"))?,
            min_airspeed: real(min_airspeed, &format!("{path}.min_airspeed"))?,
            direction: real(direction, &format!("{path}.direction"))?,
            seed: self::seed(seed, &format!("{path}.seed"))?,
        };
        Ok(TurbulenceConfig {
            inner: config
                .validated()
                .map_err(|e| at_path(path, e, dryden_note))?,
        })
    }
    /// W20 (m/s).
    #[getter]
    fn wind_speed_20ft(&self) -> f64 {
        self.inner.wind_speed_20ft
    }
    /// Altitude above ground (m).
    #[getter]
    fn altitude(&self) -> f64 {
        self.inner.altitude
    }
    /// Advection speed (m/s).
    #[getter]
    fn airspeed(&self) -> f64 {
        self.inner.airspeed
    }
    /// Floor of the advection speed (m/s).
    #[getter]
    fn min_airspeed(&self) -> f64 {
        self.inner.min_airspeed
    }
    /// Heading of the longitudinal axis (rad).
    #[getter]
    fn direction(&self) -> f64 {
        self.inner.direction
    }
    /// Seed of the noise.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        let c = &self.inner;
        format!(
            "TurbulenceConfig(wind_speed_20ft={}, altitude={}, airspeed={}, min_airspeed={}, \
             direction={}, seed={})",
            c.wind_speed_20ft, c.altitude, c.airspeed, c.min_airspeed, c.direction, c.seed
        )
    }
}

/// The plant's aerodynamics, [`RotorAero::validated`]'s check.
#[pyclass(
    frozen,
    name = "RotorAeroConfig",
    module = "uamgpr._core",
    from_py_object
)]
#[derive(Clone, Debug)]
pub struct RotorAeroConfig {
    pub(crate) inner: RotorAero<f64>,
}

#[pymethods]
impl RotorAeroConfig {
    #[new]
    #[pyo3(signature = (*, rotor_drag, flapping, reference_thrust, rotor_height, drag_area,
        centre_of_pressure, air_density, path="aero"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        rotor_drag: &Bound<'_, PyAny>,
        flapping: &Bound<'_, PyAny>,
        reference_thrust: &Bound<'_, PyAny>,
        rotor_height: &Bound<'_, PyAny>,
        drag_area: &Bound<'_, PyAny>,
        centre_of_pressure: &Bound<'_, PyAny>,
        air_density: &Bound<'_, PyAny>,
        path: &str,
    ) -> PyResult<Self> {
        let aero = RotorAero {
            rotor_drag: real(rotor_drag, &format!("{path}.rotor_drag"))?,
            flapping: real(flapping, &format!("{path}.flapping"))?,
            reference_thrust: real(reference_thrust, &format!("{path}.reference_thrust"))?,
            rotor_height: real(rotor_height, &format!("{path}.rotor_height"))?,
            drag_area: real3(drag_area, &format!("{path}.drag_area"))?,
            centre_of_pressure: real3(centre_of_pressure, &format!("{path}.centre_of_pressure"))?,
            air_density: real(air_density, &format!("{path}.air_density"))?,
        };
        Ok(RotorAeroConfig {
            inner: aero.validated().map_err(|e| at_path(path, e, no_note))?,
        })
    }
    /// k_d (N/(m/s)).
    #[getter]
    fn rotor_drag(&self) -> f64 {
        self.inner.rotor_drag
    }
    /// k_flap (N·m/(m/s)).
    #[getter]
    fn flapping(&self) -> f64 {
        self.inner.flapping
    }
    /// T_ref (N).
    #[getter]
    fn reference_thrust(&self) -> f64 {
        self.inner.reference_thrust
    }
    /// Rotor plane above the geometric centre (m).
    #[getter]
    fn rotor_height(&self) -> f64 {
        self.inner.rotor_height
    }
    /// C_D A per body axis (m²).
    #[getter]
    fn drag_area(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.drag_area)
    }
    /// Centre of pressure (body FRD, m).
    #[getter]
    fn centre_of_pressure(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.centre_of_pressure)
    }
    /// Air density (kg/m³).
    #[getter]
    fn air_density(&self) -> f64 {
        self.inner.air_density
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        format!("RotorAeroConfig({:?})", self.inner)
    }
}

fn sensor_note(field: &str) -> &'static str {
    const { assert!(MAX_DELAY_STEPS == 64) };
    const { assert!(MAX_SENSOR_ERROR == 1.0) };
    match field.split('[').next().unwrap_or(field) {
        "delay_steps" => ": 0..64 control steps",
        "gyro_noise_density"
        | "gyro_bias_random_walk"
        | "gyro_bias"
        | "attitude_noise"
        | "attitude_bias" => {
            ": at most 57.3 in its data-sheet unit (1 rad: deg/s/√Hz, deg/s/√s, deg/s, deg), \
             7 000 times the noise of an ADIS16470; a sensor erring by more measures nothing to fly on"
        }
        _ => "",
    }
}

/// Sensor errors in SI units (rad, rad/s), [`SensorConfig::validated`]'s check.
#[pyclass(frozen, name = "SensorConfig", module = "uamgpr._core", from_py_object)]
#[derive(Clone, Debug)]
pub struct PySensorConfig {
    pub(crate) inner: SensorConfig<f64>,
}

#[pymethods]
impl PySensorConfig {
    #[new]
    #[pyo3(signature = (*, gyro_noise_density, gyro_bias_random_walk, gyro_bias, attitude_noise,
        attitude_bias, delay_steps, seed, path="sensors"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        gyro_noise_density: &Bound<'_, PyAny>,
        gyro_bias_random_walk: &Bound<'_, PyAny>,
        gyro_bias: &Bound<'_, PyAny>,
        attitude_noise: &Bound<'_, PyAny>,
        attitude_bias: &Bound<'_, PyAny>,
        delay_steps: &Bound<'_, PyAny>,
        seed: &Bound<'_, PyAny>,
        path: &str,
    ) -> PyResult<Self> {
        let config = SensorConfig {
            gyro_noise_density: real(gyro_noise_density, &format!("{path}.gyro_noise_density"))?,
            gyro_bias_random_walk: real(
                gyro_bias_random_walk,
                &format!("{path}.gyro_bias_random_walk"),
            )?,
            gyro_bias: real3(gyro_bias, &format!("{path}.gyro_bias"))?,
            attitude_noise: real(attitude_noise, &format!("{path}.attitude_noise"))?,
            attitude_bias: real3(attitude_bias, &format!("{path}.attitude_bias"))?,
            // Any whole number: the core checks the range.
            delay_steps: usize::try_from(integer(
                delay_steps,
                &format!("{path}.delay_steps"),
                0,
                i64::MAX,
            )?)
            .unwrap_or(usize::MAX),
            seed: self::seed(seed, &format!("{path}.seed"))?,
        };
        Ok(PySensorConfig {
            inner: config
                .validated()
                .map_err(|e| at_path(path, e, sensor_note))?,
        })
    }
    /// N (rad/s/√Hz).
    #[getter]
    fn gyro_noise_density(&self) -> f64 {
        self.inner.gyro_noise_density
    }
    /// K (rad/s/√s).
    #[getter]
    fn gyro_bias_random_walk(&self) -> f64 {
        self.inner.gyro_bias_random_walk
    }
    /// Initial gyro bias (rad/s).
    #[getter]
    fn gyro_bias(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.gyro_bias)
    }
    /// Attitude white noise (rad).
    #[getter]
    fn attitude_noise(&self) -> f64 {
        self.inner.attitude_noise
    }
    /// Attitude bias (rad).
    #[getter]
    fn attitude_bias(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.attitude_bias)
    }
    /// Delay (control steps).
    #[getter]
    fn delay_steps(&self) -> usize {
        self.inner.delay_steps
    }
    /// Seed of the noise.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        format!("SensorConfig({:?})", self.inner)
    }
}

/// Register the classes and the core's turbulence tables.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<WindConfig>()?;
    m.add_class::<GustConfig>()?;
    m.add_class::<TurbulenceConfig>()?;
    m.add_class::<RotorAeroConfig>()?;
    m.add_class::<PySensorConfig>()?;
    m.add_class::<crate::events::RotorFaultEvent>()?;
    m.add_class::<crate::events::PayloadEvent>()?;
    m.add_class::<crate::events::DisturbanceEvent>()?;
    let w20 = pyo3::types::PyDict::new(m.py());
    for (name, w) in uam_core::environment::W20_BY_INTENSITY {
        w20.set_item(name, w)?;
    }
    m.add("TURBULENCE_W20", w20)?;
    m.add("DRYDEN_ALTITUDE_RANGE", DRYDEN_ALTITUDE_RANGE)?;
    m.add("DRYDEN_MAX_SPEED", DRYDEN_MAX_SPEED)?;
    Ok(())
}
