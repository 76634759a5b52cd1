//! `Estimator`: the disturbance estimators, built by static methods from the core's
//! defaults, and stepped live for `Autopilot.step`.

use crate::convert::*;
use crate::errors::*;
use crate::estimator_args::*;
use crate::gp;
use crate::vehicle::*;
use uam_core::error::positive;

use uam_core::compensator::{Compensated, OutputCheck, compensated_step};

use nalgebra::Vector3;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use uam_core::Measurement;
use uam_core::estimation::{
    DisturbanceEstimator, DisturbanceObserver, Estimate, EstimatorInput, GpEstimator,
    HYBRID_OBSERVER_GAIN, HybridEstimator, IndiEstimator, Narrowed, NoEstimate, Oracle,
    TruthEstimator, TruthFeedForward,
};

/// The binding steps like the simulator: a non-finite output is handed on (Python sees it).
const UNCHECKED: OutputCheck = OutputCheck::Unchecked;

/// The estimators a flight can use (each flight starts from a fresh copy).
#[derive(Debug, Clone)]
pub(crate) enum EstimatorKind {
    None(NoEstimate),
    Oracle(Oracle<f64>),
    Truth(TruthEstimator<f64>),
    Observer(DisturbanceObserver<f64>),
    Indi(IndiEstimator<f64>),
    Gpr(Box<CoreGp>),
    GprF32(Box<CoreGpF32>),
    Hybrid(Box<HybridEstimator<f64, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }>>),
    HybridIndi(
        Box<HybridEstimator<f64, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }, IndiEstimator<f64>>>,
    ),
    TruthIndi(Box<TruthFeedForward<f64, IndiEstimator<f64>>>),
}

/// INDI for `model` from the Python arguments `dt` and `cutoff_hz` (default
/// `DEFAULT_INDI_CUTOFF_HZ`), with the arguments that rebuild it (model, dt, cutoff).
fn indi_of<'py>(
    py: Python<'py>,
    model: &PyVehicleParams,
    dt: &Bound<'_, PyAny>,
    cutoff_hz: Option<&Bound<'_, PyAny>>,
) -> PyResult<(IndiEstimator<f64>, Bound<'py, PyTuple>)> {
    let dt = finite_real(dt, "dt")?;
    let cutoff = cutoff_hz.map_or(Ok(uam_core::estimation::INDI_CUTOFF_HZ), |c| {
        finite_real(c, "cutoff_hz")
    })?;
    let indi = IndiEstimator::new(&model.inner, cutoff, dt).map_err(to_py)?;
    Ok((indi, (model.clone(), dt, cutoff).into_pyobject(py)?))
}

/// Points a learner's windows inserted, removed, refused and forgot, per axis.
pub(crate) fn stats_map(
    stats: &uam_core::estimation::LearningStats,
) -> std::collections::HashMap<&'static str, [u32; 3]> {
    [
        ("inserted", stats.inserted),
        ("removed", stats.removed),
        ("refused", stats.refused),
        ("forgotten", stats.forgotten),
    ]
    .into_iter()
    .collect()
}

/// The GP estimator of the bindings' capacity.
pub(crate) type CoreGp = GpEstimator<f64, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }>;

/// The f32 GP estimator inside the f64 loop.
pub(crate) type CoreGpF32 =
    Narrowed<f32, GpEstimator<f32, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }>>;

impl EstimatorKind {
    pub(crate) fn as_estimator(&self) -> &dyn DisturbanceEstimator<f64> {
        match self {
            EstimatorKind::None(n) => n,
            EstimatorKind::Oracle(o) => o,
            EstimatorKind::Truth(t) => t,
            EstimatorKind::Observer(o) => o,
            EstimatorKind::Indi(i) => i,
            EstimatorKind::Gpr(g) => g.as_ref(),
            EstimatorKind::GprF32(g) => g.as_ref(),
            EstimatorKind::Hybrid(h) => h.as_ref(),
            EstimatorKind::HybridIndi(h) => h.as_ref(),
            EstimatorKind::TruthIndi(t) => t.as_ref(),
        }
    }

    /// What the in-flight learner's windows did: None for an estimator that does not learn.
    pub(crate) fn learning_stats(&self) -> Option<uam_core::estimation::LearningStats> {
        match self {
            EstimatorKind::Hybrid(h) if h.learns() => Some(h.learning_stats()),
            EstimatorKind::HybridIndi(h) if h.learns() => Some(h.learning_stats()),
            _ => None,
        }
    }

    pub(crate) fn as_estimator_mut(&mut self) -> &mut dyn DisturbanceEstimator<f64> {
        match self {
            EstimatorKind::None(n) => n,
            EstimatorKind::Oracle(o) => o,
            EstimatorKind::Truth(t) => t,
            EstimatorKind::Observer(o) => o,
            EstimatorKind::Indi(i) => i,
            EstimatorKind::Gpr(g) => g.as_mut(),
            EstimatorKind::GprF32(g) => g.as_mut(),
            EstimatorKind::Hybrid(h) => h.as_mut(),
            EstimatorKind::HybridIndi(h) => h.as_mut(),
            EstimatorKind::TruthIndi(t) => t.as_mut(),
        }
    }
}

/// What a steppable estimator holds between calls: its state, and the input of the last
/// `estimate` that `update` will use.
#[derive(Debug)]
pub(crate) struct Live {
    pub(crate) kind: EstimatorKind,
    pub(crate) pending: Option<(EstimatorInput<f64>, Estimate<f64>)>,
}

/// A disturbance estimator for the inner loop, built by one of the static methods. Its
/// configuration (`initial`) is what every flight of `simulate` starts from; `estimate`,
/// `update` and `reset` step a live copy for use with `Autopilot.step`.
#[pyclass(frozen, module = "uamgpr._core")]
#[derive(Debug)]
pub struct Estimator {
    pub(crate) initial: EstimatorKind,
    pub(crate) live: std::sync::Mutex<Live>,
    pub(crate) name: &'static str,
    /// The arguments of the static method that built it, for pickling.
    pub(crate) arguments: Py<PyTuple>,
}

impl Estimator {
    /// An estimator whose configuration `build` makes (on a large stack, see
    /// `convert::big_stack`), with its live copy.
    pub(crate) fn of(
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

    pub(crate) fn live(&self) -> PyResult<std::sync::MutexGuard<'_, Live>> {
        self.live
            .lock()
            .map_err(|_| pyo3::exceptions::PyRuntimeError::new_err("estimator state poisoned"))
    }

    /// One compensated step of the live copy with `autopilot` (estimate → control →
    /// allocate → update, in the core); a pending `estimate` is dropped.
    pub(crate) fn compensated_step(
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
        .map_err(estimator_err)
    }

    /// Estimate for one measurement and command, recording the input for `update`.
    pub(crate) fn estimate_input(&self, input: EstimatorInput<f64>) -> PyResult<Estimate<f64>> {
        let mut live = self.live()?;
        let e = live
            .kind
            .as_estimator()
            .estimate(&input)
            .map_err(estimator_err)?;
        live.pending = Some((input, e));
        Ok(e)
    }

    pub(crate) fn update_pending(&self, moment: &Vector3<f64>, dt: f64) -> PyResult<()> {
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

    /// The plant's true lumped disturbance each control step, as the autopilot's model
    /// sees it, handed over by `simulate`: the floor of every estimator (simulation only;
    /// `Autopilot.step` has no truth to give it and raises).
    ///
    /// With `delay_steps` k > 0 it is the truth of k control steps before (zero before
    /// the first): what measurements k steps old (the sensors' `delay_steps`) tell of the
    /// disturbance at best; not a floor for an estimator that also predicts from the
    /// commanded moment (at most 16).
    #[staticmethod]
    #[pyo3(signature = (delay_steps=None))]
    fn truth(py: Python<'_>, delay_steps: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let max = uam_core::estimation::MAX_TRUTH_DELAY;
        let delay = match delay_steps {
            Some(d) => integer(d, "delay_steps", 0, max as i64)?,
            None => 0,
        };
        let steps = usize::try_from(delay).unwrap_or(0);
        Estimator::of(
            move || {
                Ok(EstimatorKind::Truth(
                    TruthEstimator::delayed(steps).map_err(to_py)?,
                ))
            },
            "truth",
            PyTuple::new(py, [delay])?,
        )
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

    /// INDI's disturbance estimate for the vehicle `model` (its inertia, and its rotor lag
    /// as the actuator model): what the model does not explain in the measured angular
    /// acceleration, through a second-order Butterworth low-pass of cutoff `cutoff_hz` (Hz,
    /// default `DEFAULT_INDI_CUTOFF_HZ`) designed for the control period `dt` (s), which
    /// every update must use.
    #[staticmethod]
    #[pyo3(signature = (model, dt, cutoff_hz=None))]
    fn indi(
        py: Python<'_>,
        model: &PyVehicleParams,
        dt: &Bound<'_, PyAny>,
        cutoff_hz: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (indi, args) = indi_of(py, model, dt, cutoff_hz)?;
        Estimator::of(|| Ok(EstimatorKind::Indi(indi)), "indi", args)
    }

    /// Truth with INDI on the residual (`truth_indi`): the structure of `hybrid_indi` with
    /// a perfect learner, the plant's true lumped disturbance as the feed-forward and INDI
    /// as `indi` builds it beside it. A reference, flown by the simulator only: what a
    /// learnt feed-forward with INDI as its fallback achieves at best.
    #[staticmethod]
    #[pyo3(signature = (model, dt, cutoff_hz=None))]
    fn truth_indi(
        py: Python<'_>,
        model: &PyVehicleParams,
        dt: &Bound<'_, PyAny>,
        cutoff_hz: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (indi, args) = indi_of(py, model, dt, cutoff_hz)?;
        let build = move || {
            Ok(EstimatorKind::TruthIndi(Box::new(TruthFeedForward::new(
                indi,
            ))))
        };
        Estimator::of(build, "truth_indi", args)
    }

    /// GPR: three core models (p, q, r axes) whose inputs are the named `features` (see
    /// `uamgpr.FEATURES`), one per model input; posterior mean as the estimate, latent
    /// variance alongside if asked. The moment features pass the allocated moments
    /// through a rotor lag of `actuator_time_constant` (s; 0: the previous step's moment).
    /// `dtype` "float64" (float64 core models) or "float32" (float32 core models: the
    /// compensator of a single-precision flight computer, run in f32 inside the f64 loop,
    /// its inputs rounded to f32 and its outputs widened). The GP predicts every
    /// `prediction_interval`-th control step (default 1: every step) and holds its
    /// prediction in between.
    #[staticmethod]
    #[pyo3(signature = (models, features, with_variance=true, actuator_time_constant=0.0, dtype="float64",
        prediction_interval=None, variance_interval=None))]
    #[allow(clippy::too_many_arguments)]
    fn gpr(
        py: Python<'_>,
        models: Vec<Bound<'_, gp::PyCoreGaussianProcess>>,
        features: &Bound<'_, PyAny>,
        with_variance: bool,
        actuator_time_constant: f64,
        dtype: &str,
        prediction_interval: Option<&Bound<'_, PyAny>>,
        variance_interval: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let features = names(features, "features")?;
        let every = prediction_intervals(prediction_interval, variance_interval)?;
        let args = (
            handles(&models),
            features.clone(),
            with_variance,
            actuator_time_constant,
            dtype.to_owned(),
            every.0,
            every.1,
        )
            .into_pyobject(py)?;
        match dtype {
            "float64" => {
                let (cores, names) = gp_inputs(&models, &features, |m| m.core_f64(), dtype)?;
                let build = || {
                    let est =
                        gp_estimator(cores, &names, with_variance, actuator_time_constant, every)?;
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
                    let est = gp_estimator(cores, &names, with_variance, lag, every)?;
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
    #[pyo3(signature = (models, features, model, gain=None, prediction_interval=None, variance_interval=None))]
    fn hybrid(
        py: Python<'_>,
        models: Vec<Bound<'_, gp::PyCoreGaussianProcess>>,
        features: &Bound<'_, PyAny>,
        model: &PyVehicleParams,
        gain: Option<&Bound<'_, PyAny>>,
        prediction_interval: Option<&Bound<'_, PyAny>>,
        variance_interval: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let features = names(features, "features")?;
        let gain = observer_gain(gain, HYBRID_OBSERVER_GAIN)?;
        let every = prediction_intervals(prediction_interval, variance_interval)?;
        let (cores, names) = gp_inputs(&models, &features, |m| m.core_f64(), "float64")?;
        let vehicle = model.inner;
        let observer = DisturbanceObserver::new(&vehicle, gain).map_err(to_py)?;
        let build = move || {
            let gp = gp_estimator(cores, &names, true, vehicle.actuator_time_constant, every)?;
            let est = HybridEstimator::new(gp, observer, None).map_err(to_py)?;
            Ok(EstimatorKind::Hybrid(Box::new(est)))
        };
        let args = (
            handles(&models),
            features,
            model.clone(),
            (gain.x, gain.y, gain.z),
            every.0,
            every.1,
        )
            .into_pyobject(py)?;
        Estimator::of(build, "hybrid", args)
    }

    /// GP + INDI (`hybrid_indi`): the hybrid's variance-weighted GP feed-forward, and INDI's
    /// estimate for the vehicle `model` (cutoff `cutoff_hz`, default
    /// `DEFAULT_INDI_CUTOFF_HZ`, designed for the control period `dt`) on the residual.
    #[staticmethod]
    #[pyo3(signature = (models, features, model, dt, cutoff_hz=None, prediction_interval=None, variance_interval=None))]
    #[allow(clippy::too_many_arguments)]
    fn hybrid_indi(
        py: Python<'_>,
        models: Vec<Bound<'_, gp::PyCoreGaussianProcess>>,
        features: &Bound<'_, PyAny>,
        model: &PyVehicleParams,
        dt: f64,
        cutoff_hz: Option<f64>,
        prediction_interval: Option<&Bound<'_, PyAny>>,
        variance_interval: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let features = names(features, "features")?;
        let cutoff = cutoff_hz.unwrap_or(uam_core::estimation::INDI_CUTOFF_HZ);
        let every = prediction_intervals(prediction_interval, variance_interval)?;
        let (cores, names) = gp_inputs(&models, &features, |m| m.core_f64(), "float64")?;
        let vehicle = model.inner;
        let indi = IndiEstimator::new(&vehicle, cutoff, dt).map_err(to_py)?;
        let build = move || {
            let gp = gp_estimator(cores, &names, true, vehicle.actuator_time_constant, every)?;
            let est = HybridEstimator::new(gp, indi, None).map_err(to_py)?;
            Ok(EstimatorKind::HybridIndi(Box::new(est)))
        };
        let args = (
            handles(&models),
            features,
            model.clone(),
            dt,
            cutoff,
            every.0,
            every.1,
        )
            .into_pyobject(py)?;
        Estimator::of(build, "hybrid_indi", args)
    }

    /// The hybrid estimator learning in flight (`online`): a sliding window of at most
    /// `window` points per axis (the models' own points first), a point (x, d̂) inserted
    /// when |d̂ − μ(x)| > `error_threshold` (rad/s²) or σ²(x) > `variance_threshold`
    /// ((rad/s²)²), checked at most every `min_interval` s per axis and only while the
    /// axis's rate is at most `max_rate` (rad/s); a full window gives
    /// up its oldest point or the one nearest the new point (`removal`: "oldest" or
    /// "nearest"); a point learnt in flight is forgotten once older than `max_age` (s;
    /// default infinity: never).
    #[staticmethod]
    #[pyo3(signature = (models, features, model, gain=None, window=None, error_threshold=None,
        variance_threshold=None, min_interval=None, max_rate=None, removal="nearest",
        max_age=None, prediction_interval=None, variance_interval=None))]
    #[allow(clippy::too_many_arguments)]
    fn online(
        py: Python<'_>,
        models: Vec<Bound<'_, gp::PyCoreGaussianProcess>>,
        features: &Bound<'_, PyAny>,
        model: &PyVehicleParams,
        gain: Option<&Bound<'_, PyAny>>,
        window: Option<&Bound<'_, PyAny>>,
        error_threshold: Option<&Bound<'_, PyAny>>,
        variance_threshold: Option<&Bound<'_, PyAny>>,
        min_interval: Option<&Bound<'_, PyAny>>,
        max_rate: Option<&Bound<'_, PyAny>>,
        removal: &str,
        max_age: Option<&Bound<'_, PyAny>>,
        prediction_interval: Option<&Bound<'_, PyAny>>,
        variance_interval: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let features = names(features, "features")?;
        let gain = observer_gain(gain, HYBRID_OBSERVER_GAIN)?;
        let every = prediction_intervals(prediction_interval, variance_interval)?;
        let (learning, window_points) = learning_config(
            window,
            error_threshold,
            variance_threshold,
            min_interval,
            max_rate,
            removal,
            max_age,
        )?;
        let (cores, names) = gp_inputs(&models, &features, |m| m.core_f64(), "float64")?;
        let vehicle = model.inner;
        let observer = DisturbanceObserver::new(&vehicle, gain).map_err(to_py)?;
        let tau = vehicle.actuator_time_constant;
        let build = move || {
            let learnt = (learning, window_points);
            let est = learning_hybrid(cores, &names, tau, every, observer, learnt)?;
            Ok(EstimatorKind::Hybrid(Box::new(est)))
        };
        let args = PyTuple::new(
            py,
            [
                handles(&models).into_pyobject(py)?.into_any(),
                features.into_pyobject(py)?.into_any(),
                model.clone().into_pyobject(py)?.into_any(),
                (gain.x, gain.y, gain.z).into_pyobject(py)?.into_any(),
            ]
            .into_iter()
            .chain(learning_arguments(
                py,
                &learning,
                window_points,
                removal,
                every,
            )?)
            .collect::<Vec<_>>(),
        )?;
        Estimator::of(build, "online", args)
    }

    /// The hybrid with INDI on the residual learning in flight (`online_indi`): the GP of
    /// `online` (the same learning arguments), INDI's estimate for the vehicle `model`
    /// (cutoff `cutoff_hz`, default `DEFAULT_INDI_CUTOFF_HZ`, designed for the control
    /// period `dt`) in place of Chen's observer.
    #[staticmethod]
    #[pyo3(signature = (models, features, model, dt, cutoff_hz=None, window=None, error_threshold=None,
        variance_threshold=None, min_interval=None, max_rate=None, removal="nearest",
        max_age=None, prediction_interval=None, variance_interval=None))]
    #[allow(clippy::too_many_arguments)]
    fn online_indi(
        py: Python<'_>,
        models: Vec<Bound<'_, gp::PyCoreGaussianProcess>>,
        features: &Bound<'_, PyAny>,
        model: &PyVehicleParams,
        dt: f64,
        cutoff_hz: Option<f64>,
        window: Option<&Bound<'_, PyAny>>,
        error_threshold: Option<&Bound<'_, PyAny>>,
        variance_threshold: Option<&Bound<'_, PyAny>>,
        min_interval: Option<&Bound<'_, PyAny>>,
        max_rate: Option<&Bound<'_, PyAny>>,
        removal: &str,
        max_age: Option<&Bound<'_, PyAny>>,
        prediction_interval: Option<&Bound<'_, PyAny>>,
        variance_interval: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let features = names(features, "features")?;
        let cutoff = cutoff_hz.unwrap_or(uam_core::estimation::INDI_CUTOFF_HZ);
        let every = prediction_intervals(prediction_interval, variance_interval)?;
        let (learning, window_points) = learning_config(
            window,
            error_threshold,
            variance_threshold,
            min_interval,
            max_rate,
            removal,
            max_age,
        )?;
        let (cores, names) = gp_inputs(&models, &features, |m| m.core_f64(), "float64")?;
        let vehicle = model.inner;
        let indi = IndiEstimator::new(&vehicle, cutoff, dt).map_err(to_py)?;
        let tau = vehicle.actuator_time_constant;
        let build = move || {
            let learnt = (learning, window_points);
            let est = learning_hybrid(cores, &names, tau, every, indi, learnt)?;
            Ok(EstimatorKind::HybridIndi(Box::new(est)))
        };
        let args = PyTuple::new(
            py,
            [
                handles(&models).into_pyobject(py)?.into_any(),
                features.into_pyobject(py)?.into_any(),
                model.clone().into_pyobject(py)?.into_any(),
                dt.into_pyobject(py)?.into_any(),
                cutoff.into_pyobject(py)?.into_any(),
            ]
            .into_iter()
            .chain(learning_arguments(
                py,
                &learning,
                window_points,
                removal,
                every,
            )?)
            .collect::<Vec<_>>(),
        )?;
        Estimator::of(build, "online_indi", args)
    }

    /// Points the live copy's learning window inserted, removed and refused, per axis
    /// (all zero for an estimator that does not learn): the copy that `estimate`, `update`
    /// and `Autopilot.step` step. A `simulate` flight flies a copy of its own and reports
    /// it in `SimulationResult.learning`.
    fn learning_stats(&self) -> PyResult<std::collections::HashMap<&'static str, [u32; 3]>> {
        let live = self.live()?;
        Ok(stats_map(&live.kind.learning_stats().unwrap_or_default()))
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

    /// The static method that built it: "none", "oracle", "truth", "truth_indi",
    /// "observer", "indi", "gpr", "hybrid", "hybrid_indi", "online" or "online_indi".
    #[getter]
    fn kind(&self) -> &'static str {
        self.name
    }

    /// The estimate (mean, variance) (rad/s², (rad/s²)²) for this control step's
    /// measurement and attitude command, without changing the estimator; the input is
    /// kept for `update`.
    #[pyo3(signature = (euler, rates, velocity, command, time=None))]
    fn estimate<'py>(
        &self,
        py: Python<'py>,
        euler: &Bound<'py, PyAny>,
        rates: &Bound<'py, PyAny>,
        velocity: &Bound<'py, PyAny>,
        command: &Bound<'py, PyAny>,
        time: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<ArrayPair<'py, PyArray1<f64>>> {
        let time = time.map_or(Ok(0.0), |t| finite_real(t, "time"))?;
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
        let dt = positive("dt", finite_real(dt, "dt")?).map_err(to_py)?;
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
