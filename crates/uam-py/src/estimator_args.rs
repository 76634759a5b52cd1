//! The arguments of `Estimator`'s constructors, converted and checked: the observer gain,
//! the models and their features, the GP estimator, the prediction intervals and the
//! learning configuration of the online estimators (and how they are handed back for
//! pickling).

use crate::convert::*;
use crate::errors::*;
use crate::gp;

use nalgebra::Vector3;
use pyo3::prelude::*;
use uam_core::estimation::{
    Feature, GpEstimator, HybridEstimator, LearningConfig, Removal, ResidualEstimator,
};

/// The observer gain (argument `gain`), or `default` on every axis.
pub(crate) fn observer_gain(
    gain: Option<&Bound<'_, PyAny>>,
    default: f64,
) -> PyResult<Vector3<f64>> {
    Ok(gain
        .map(|g| vec3(g, "gain"))
        .transpose()?
        .unwrap_or_else(|| Vector3::repeat(default)))
}

/// Handles on the models, for pickling.
pub(crate) fn handles(
    models: &[Bound<'_, gp::PyCoreGaussianProcess>],
) -> Vec<Py<gp::PyCoreGaussianProcess>> {
    models.iter().map(|m| m.clone().unbind()).collect()
}

/// The three core models of scalar `T` (p, q, r; `core` picks them, `dtype` names the
/// scalar in the error) and the features named, checked against each other.
pub(crate) fn gp_inputs<'a, T: uam_core::Real>(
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
pub(crate) fn gp_estimator<T: uam_core::Real>(
    models: [&gp::CoreModel<T>; 3],
    features: &[Feature],
    with_variance: bool,
    actuator_time_constant: T,
    (every, variance_every): (u32, u32),
) -> PyResult<GpEstimator<T, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }>> {
    let [p, q, r] = models;
    GpEstimator::new([p.clone(), q.clone(), r.clone()], features, with_variance)
        .and_then(|e| e.with_actuator_lag(actuator_time_constant))
        .and_then(|e| e.with_prediction_interval(every, variance_every))
        .map_err(to_py)
}

/// The learning arguments of `online` and `online_indi`, checked: the configuration and
/// the window as given.
pub(crate) fn learning_config(
    window: Option<&Bound<'_, PyAny>>,
    error_threshold: Option<&Bound<'_, PyAny>>,
    variance_threshold: Option<&Bound<'_, PyAny>>,
    min_interval: Option<&Bound<'_, PyAny>>,
    max_rate: Option<&Bound<'_, PyAny>>,
    removal: &str,
    max_age: Option<&Bound<'_, PyAny>>,
) -> PyResult<(LearningConfig<f64>, i64)> {
    let defaults = LearningConfig::<f64>::default();
    let window_points = match window {
        Some(w) => integer(w, "window", 1, gp::CORE_CAPACITY as i64 - 1)?,
        None => defaults.window as i64,
    };
    let removal = match removal {
        "oldest" => Removal::Oldest,
        "nearest" => Removal::Nearest,
        _ => {
            return Err(invalid(
                "removal",
                &format!("must be 'oldest' or 'nearest', got {removal:?}"),
            ));
        }
    };
    let value = |v: Option<&Bound<'_, PyAny>>, name: &str, default: f64| -> PyResult<f64> {
        let Some(v) = v else { return Ok(default) };
        let x: f64 = real(v, name)?;
        if x.is_nan() {
            return Err(invalid(name, "is NaN"));
        }
        Ok(x)
    };
    // An infinite variance threshold means "never on variance", an infinite or absent
    // max_age "never forget"; the core wants finite numbers, and f64::MAX never fires.
    let finite_or_max = |x: f64| if x == f64::INFINITY { f64::MAX } else { x };
    let variance = value(
        variance_threshold,
        "variance_threshold",
        defaults.variance_threshold,
    )?;
    let max_age = finite_or_max(value(max_age, "max_age", defaults.max_age)?);
    let learning = LearningConfig {
        window: usize::try_from(window_points).unwrap_or(1),
        error_threshold: value(error_threshold, "error_threshold", defaults.error_threshold)?,
        variance_threshold: finite_or_max(variance),
        min_interval: value(min_interval, "min_interval", defaults.min_interval)?,
        max_rate: value(max_rate, "max_rate", defaults.max_rate)?,
        removal,
        max_age,
    };
    Ok((learning, window_points))
}

/// The learning arguments as `online` and `online_indi` take them back (for pickling).
pub(crate) fn learning_arguments<'py>(
    py: Python<'py>,
    learning: &LearningConfig<f64>,
    window_points: i64,
    removal: &str,
    every: (u32, u32),
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    Ok(vec![
        window_points.into_pyobject(py)?.into_any(),
        learning.error_threshold.into_pyobject(py)?.into_any(),
        learning.variance_threshold.into_pyobject(py)?.into_any(),
        learning.min_interval.into_pyobject(py)?.into_any(),
        learning.max_rate.into_pyobject(py)?.into_any(),
        removal.into_pyobject(py)?.into_any(),
        learning.max_age.into_pyobject(py)?.into_any(),
        every.0.into_pyobject(py)?.into_any(),
        every.1.into_pyobject(py)?.into_any(),
    ])
}

/// The learning hybrid of `online` and `online_indi`: the GP estimator of `cores` on
/// `features` (variance always, the rotor lag `tau`, the prediction intervals `every`) with
/// `residual` on the residual, learning with `learning`; a model holding more points than
/// the window is refused naming the window as given (`window_points`). Run it on a large
/// stack (`convert::big_stack`).
pub(crate) fn learning_hybrid<R: ResidualEstimator<f64>>(
    cores: [&gp::CoreModel<f64>; 3],
    features: &[Feature],
    tau: f64,
    every: (u32, u32),
    residual: R,
    (learning, window_points): (LearningConfig<f64>, i64),
) -> PyResult<HybridEstimator<f64, { gp::CORE_CAPACITY }, { gp::CORE_INPUTS }, R>> {
    let held = cores.iter().map(|m| m.len()).max().unwrap_or(0);
    let gp = gp_estimator(cores, features, true, tau, every)?;
    HybridEstimator::new(gp, residual, Some(learning))
        .map_err(|e| window_error(e, window_points, held))
}

/// A model holding more points than the learning window: named by the window.
fn window_error(e: uam_core::Error, window_points: i64, held: usize) -> PyErr {
    match e {
        uam_core::Error::Invalid {
            field: "window",
            problem: uam_core::Problem::WrongSize,
        } => invalid(
            "window",
            &format!("of {window_points} points is smaller than the {held} points the models hold"),
        ),
        e => to_py(e),
    }
}

/// The `prediction_interval` and `variance_interval` arguments: control steps between
/// two GP predictions, and fewest between two of its variance (1.., 1 when not given).
pub(crate) fn prediction_intervals(
    every: Option<&Bound<'_, PyAny>>,
    variance: Option<&Bound<'_, PyAny>>,
) -> PyResult<(u32, u32)> {
    let steps = |v: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<u32> {
        match v {
            None => Ok(1),
            Some(v) => {
                let k = integer(v, name, 1, i64::from(u32::MAX))?;
                Ok(u32::try_from(k).unwrap_or(1))
            }
        }
    };
    Ok((
        steps(every, "prediction_interval")?,
        steps(variance, "variance_interval")?,
    ))
}
