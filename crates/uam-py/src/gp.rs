//! Bindings of the Gaussian-process trainer and model (issue 3).
//!
//! Thin: numpy in (shapes and finiteness checked here, naming the argument), the maths in
//! `uam_train` (any size, f64) and `uam_core::gp` (the fixed-size core model), the
//! interpreter released for every training-size computation and for batch prediction.
//!
//! * [`PyGpTrainer`] (`GpTrainer`): a normalised training set; the log marginal
//!   likelihood and its gradient at θ = [log σ_f², log ℓ…, log σ_n²], maximum-likelihood
//!   fitting from given starts (`uam_train::fit_hyperparameters`), and the
//!   posterior.
//! * [`PyGpPosterior`] (`GpPosterior`): a fitted model of any size, batch and one-point
//!   prediction, and conversion to the core model.
//! * [`PyCoreGaussianProcess`] (`CoreGaussianProcess`): `uam_core::gp::GaussianProcess`
//!   of capacity [`CORE_CAPACITY`] points and [`CORE_INPUTS`] inputs (any n and d up to
//!   them), in f64 or f32.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use uam_core::compensator::{StoredMismatch, check_stored};
use uam_core::gp::{GaussianProcess, KernelKind, VarianceKind};
use uam_train::{
    BoxLbfgsOptions, FitOptions, Posterior, Predictor, TrainError, TrainOptions,
    TrainingHyperparameters, TrainingSet, fit_hyperparameters, log_marginal_likelihood,
    log_marginal_likelihood_and_gradient, log_marginal_likelihoods, posterior,
};

use crate::convert::{big_stack, real_array1, real_array2};
use crate::{finite_matrix, finite_vector, invalid, to_py};

pyo3::import_exception!(uamgpr.errors, KernelMatrixError);
pyo3::import_exception!(uamgpr.errors, ModelFileError);

/// Most training points of a core model built from Python (its capacity; a model holds
/// any n up to it and predicts in O(n)).
pub(crate) const CORE_CAPACITY: usize = 256;
/// Most inputs of a core model built from Python: one per estimator feature.
pub(crate) const CORE_INPUTS: usize = uam_core::estimation::Feature::ALL.len();

/// A core model of the bindings' capacity.
pub(crate) type CoreModel<T> = GaussianProcess<T, CORE_CAPACITY, CORE_INPUTS>;

fn train_err(e: TrainError) -> PyErr {
    match e {
        TrainError::Invalid(e) => to_py(e),
        TrainError::KernelNotPositiveDefinite { .. } => KernelMatrixError::new_err(e.to_string()),
    }
}

pub(crate) fn kind_from(name: &str) -> PyResult<KernelKind> {
    match name {
        "ard" => Ok(KernelKind::Ard),
        "isotropic" => Ok(KernelKind::Isotropic),
        _ => Err(invalid(
            "kernel",
            &format!("must be 'ard' or 'isotropic', got {name:?}"),
        )),
    }
}

pub(crate) fn kind_name(kind: KernelKind) -> &'static str {
    match kind {
        KernelKind::Ard => "ard",
        KernelKind::Isotropic => "isotropic",
    }
}

pub(crate) fn variance_kind(include_noise: bool) -> VarianceKind {
    if include_noise {
        VarianceKind::Predictive
    } else {
        VarianceKind::Latent
    }
}

/// A normalised training set for the GP trainer (inputs and targets standardised to zero
/// mean and unit population standard deviation, with a floor for constant columns).
#[pyclass(frozen, name = "GpTrainer", module = "uamgpr._core")]
#[derive(Debug)]
pub struct PyGpTrainer {
    set: TrainingSet,
    kind: KernelKind,
    options: TrainOptions,
}

impl PyGpTrainer {
    fn hyper(&self, theta: &Bound<'_, PyAny>) -> PyResult<TrainingHyperparameters> {
        let t = finite_vector(theta, "theta")?;
        TrainingHyperparameters::from_log(self.kind, self.set.dim(), &t).map_err(to_py)
    }
}

#[pymethods]
impl PyGpTrainer {
    #[new]
    #[pyo3(signature = (x, y, *, kernel="ard", noise_floor=1e-6))]
    fn new(
        x: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        kernel: &str,
        noise_floor: f64,
    ) -> PyResult<Self> {
        let kind = kind_from(kernel)?;
        let (xs, n, d) = finite_matrix(x, "X", None)?;
        let ys = finite_vector(y, "y")?;
        if n == 0 || d == 0 {
            return Err(invalid(
                "X",
                &format!("must have at least one row and one column, got ({n}, {d})"),
            ));
        }
        if ys.len() != n {
            return Err(invalid(
                "y",
                &format!(
                    "must have {n} elements (one per row of X), got {}",
                    ys.len()
                ),
            ));
        }
        if !(noise_floor.is_finite() && noise_floor >= 0.0) {
            return Err(invalid("noise_floor", "must be finite and >= 0"));
        }
        let set = TrainingSet::new(&xs, &ys, d).map_err(to_py)?;
        Ok(PyGpTrainer {
            set,
            kind,
            options: TrainOptions { noise_floor },
        })
    }

    /// Number of training points.
    #[getter]
    fn n(&self) -> usize {
        self.set.len()
    }
    /// Input dimension.
    #[getter]
    fn d(&self) -> usize {
        self.set.dim()
    }
    /// "ard" or "isotropic".
    #[getter]
    fn kernel(&self) -> &'static str {
        kind_name(self.kind)
    }
    /// Added to σ_n² on the diagonal (normalised units).
    #[getter]
    fn noise_floor(&self) -> f64 {
        self.options.noise_floor
    }
    /// Length of θ: d + 2 (ARD) or 3 (isotropic).
    #[getter]
    fn num_parameters(&self) -> usize {
        TrainingHyperparameters::num_log_parameters(self.kind, self.set.dim())
    }
    /// Per-input offsets of the normalisation.
    #[getter]
    fn input_offset<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.set.input_offset())
    }
    /// Per-input scales of the normalisation.
    #[getter]
    fn input_scale<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.set.input_scale())
    }
    /// Output offset of the normalisation.
    #[getter]
    fn output_offset(&self) -> f64 {
        self.set.output_offset()
    }
    /// Output scale of the normalisation.
    #[getter]
    fn output_scale(&self) -> f64 {
        self.set.output_scale()
    }

    /// Log marginal likelihood of the normalised targets at θ.
    fn log_marginal_likelihood(&self, py: Python<'_>, theta: &Bound<'_, PyAny>) -> PyResult<f64> {
        let h = self.hyper(theta)?;
        py.detach(|| log_marginal_likelihood(&self.set, &h, &self.options))
            .map_err(train_err)
    }

    /// The log marginal likelihood at each row of `thetas` (shape (k, p)), shared among
    /// `threads` threads; −inf where K_y cannot be factored even with jitter.
    #[pyo3(signature = (thetas, *, threads=1))]
    fn log_marginal_likelihoods<'py>(
        &self,
        py: Python<'py>,
        thetas: &Bound<'py, PyAny>,
        threads: usize,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = TrainingHyperparameters::num_log_parameters(self.kind, self.set.dim());
        let (rows, _, _) = finite_matrix(thetas, "thetas", Some(p))?;
        let thetas: Vec<Vec<f64>> = rows.chunks_exact(p).map(<[f64]>::to_vec).collect();
        let values = py.detach(|| {
            log_marginal_likelihoods(&self.set, self.kind, &self.options, &thetas, threads)
        });
        let values = values
            .into_iter()
            .map(|v| match v {
                Err(TrainError::KernelNotPositiveDefinite { .. }) => Ok(f64::NEG_INFINITY),
                other => other.map_err(train_err),
            })
            .collect::<PyResult<Vec<f64>>>()?;
        Ok(PyArray1::from_vec(py, values))
    }

    /// (log marginal likelihood, its gradient with respect to θ).
    fn log_marginal_likelihood_and_gradient<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<(f64, Bound<'py, PyArray1<f64>>)> {
        let h = self.hyper(theta)?;
        let (lml, grad) = py
            .detach(|| log_marginal_likelihood_and_gradient(&self.set, &h, &self.options))
            .map_err(train_err)?;
        Ok((lml, PyArray1::from_vec(py, grad)))
    }

    /// Maximise the log marginal likelihood within `bounds` (shape (p, 2), log space) from
    /// each row of `starts` (shape (k, p)) by the core's projected L-BFGS
    /// (`uam_train::minimize_box`), the starts shared among `threads` threads.
    /// Returns (best θ, its log marginal likelihood, per start (end θ, log marginal
    /// likelihood, iterations, likelihood evaluations, gradient evaluations, termination));
    /// a start where K_y cannot be factored reports its start, −inf, 0, 0, 0 and the
    /// error. Raises KernelMatrixError when no start can be evaluated.
    #[pyo3(signature = (starts, bounds, *, gtol=1e-6, ftol=1e-10, max_iterations=1000, threads=1))]
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn maximise<'py>(
        &self,
        py: Python<'py>,
        starts: &Bound<'py, PyAny>,
        bounds: &Bound<'py, PyAny>,
        gtol: f64,
        ftol: f64,
        max_iterations: usize,
        threads: usize,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        f64,
        Vec<(Bound<'py, PyArray1<f64>>, f64, usize, usize, usize, String)>,
    )> {
        let p = TrainingHyperparameters::num_log_parameters(self.kind, self.set.dim());
        let (rows, k, _) = finite_matrix(starts, "starts", Some(p))?;
        let (b, _, _) = finite_matrix(bounds, "bounds", Some(2))?;
        if b.len() != 2 * p {
            return Err(invalid(
                "bounds",
                &format!("must have shape ({p}, 2), got ({}, 2)", b.len() / 2),
            ));
        }
        if k == 0 {
            return Err(invalid("starts", "must have at least one row"));
        }
        let lower: Vec<f64> = b.iter().step_by(2).copied().collect();
        let upper: Vec<f64> = b.iter().skip(1).step_by(2).copied().collect();
        if let Some(i) = (0..p).find(|&i| lower[i] > upper[i]) {
            return Err(invalid(
                "bounds",
                &format!(
                    "row {i} must be (low, high) with low <= high, got ({}, {})",
                    lower[i], upper[i]
                ),
            ));
        }
        let starts: Vec<Vec<f64>> = rows.chunks_exact(p).map(<[f64]>::to_vec).collect();
        let fit = FitOptions {
            optimiser: BoxLbfgsOptions {
                gradient_tolerance: gtol,
                relative_decrease_tolerance: ftol,
                max_iterations,
                ..BoxLbfgsOptions::default()
            },
            threads,
        };
        let result = py
            .detach(|| {
                fit_hyperparameters(
                    &self.set,
                    self.kind,
                    &self.options,
                    &starts,
                    &lower,
                    &upper,
                    &fit,
                )
            })
            .map_err(train_err)?;
        let runs = result
            .starts
            .into_iter()
            .zip(starts)
            .map(|(r, start)| match r {
                Ok(o) => (
                    PyArray1::from_vec(py, o.theta),
                    o.log_marginal_likelihood,
                    o.iterations,
                    o.evaluations,
                    o.gradient_evaluations,
                    o.termination.describe().to_owned(),
                ),
                Err(e) => (
                    PyArray1::from_vec(py, start),
                    f64::NEG_INFINITY,
                    0,
                    0,
                    0,
                    format!("failed at the start: {e}"),
                ),
            })
            .collect();
        Ok((
            PyArray1::from_vec(py, result.theta),
            result.log_marginal_likelihood,
            runs,
        ))
    }

    /// The posterior (factor, α, normalisation) at θ.
    fn posterior(&self, py: Python<'_>, theta: &Bound<'_, PyAny>) -> PyResult<PyGpPosterior> {
        let h = self.hyper(theta)?;
        let post = py
            .detach(|| posterior(&self.set, &h, &self.options))
            .map_err(train_err)?;
        let predictor = Predictor::new(&post).map_err(to_py)?;
        Ok(PyGpPosterior { post, predictor })
    }
}

/// A fitted GP of any size (f64): prediction and conversion to the core model.
#[pyclass(frozen, name = "GpPosterior", module = "uamgpr._core")]
#[derive(Debug)]
pub struct PyGpPosterior {
    post: Posterior,
    predictor: Predictor,
}

#[pymethods]
impl PyGpPosterior {
    /// Number of training points.
    #[getter]
    fn n(&self) -> usize {
        self.post.n
    }
    /// Input dimension.
    #[getter]
    fn d(&self) -> usize {
        self.post.d
    }
    /// "ard" or "isotropic".
    #[getter]
    fn kernel(&self) -> &'static str {
        kind_name(self.post.kind)
    }
    /// σ_f² (normalised units).
    #[getter]
    fn signal_variance(&self) -> f64 {
        self.post.signal_variance
    }
    /// Length scales, one per input (normalised units).
    #[getter]
    fn length_scales<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.post.length_scales)
    }
    /// Effective noise variance σ_n² + noise_floor (normalised units).
    #[getter]
    fn noise_variance(&self) -> f64 {
        self.post.noise_variance
    }
    /// Diagonal jitter used (normalised units; 0 when none was needed).
    #[getter]
    fn jitter(&self) -> f64 {
        self.post.jitter
    }
    /// Per-input offsets.
    #[getter]
    fn input_offset<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.post.input_offset)
    }
    /// Per-input scales.
    #[getter]
    fn input_scale<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.post.input_scale)
    }
    /// Output offset.
    #[getter]
    fn output_offset(&self) -> f64 {
        self.post.output_offset
    }
    /// Output scale.
    #[getter]
    fn output_scale(&self) -> f64 {
        self.post.output_scale
    }
    /// Log marginal likelihood of the normalised targets.
    #[getter]
    fn log_marginal_likelihood(&self) -> f64 {
        self.post.log_marginal_likelihood
    }
    /// Normalised training inputs, shape (n, d).
    #[getter]
    fn inputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let a = PyArray1::from_slice(py, &self.post.inputs);
        Ok(a.reshape([self.post.n, self.post.d])?.into_any())
    }
    /// Lower Cholesky factor of K + (σ_n² + jitter) I, shape (n, n).
    #[getter]
    fn cholesky_factor<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let a = PyArray1::from_slice(py, &self.post.cholesky_factor);
        Ok(a.reshape([self.post.n, self.post.n])?.into_any())
    }
    /// α = K_y⁻¹ ỹ, shape (n,).
    #[getter]
    fn alpha<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.post.alpha)
    }

    /// Mean (and standard deviation) at the rows of `X` (shape (m, d)), in output units.
    /// The standard deviation is of the latent function unless `include_noise`.
    #[pyo3(signature = (x, return_std=false, include_noise=false))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        return_std: bool,
        include_noise: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let d = self.post.d;
        let x = real_array2(x, "X")?;
        let view = x.as_array();
        let (m, c) = view.dim();
        if c != d {
            return Err(invalid(
                "X",
                &format!("must have shape (m, {d}), got ({m}, {c})"),
            ));
        }
        let owned;
        let rows: &[f64] = match view.as_slice() {
            Some(s) => s,
            None => {
                owned = view.iter().copied().collect::<Vec<f64>>();
                &owned
            }
        };
        if let Some(idx) = rows.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                "X",
                &format!("is NaN or infinite at row {}, column {}", idx / d, idx % d),
            ));
        }
        let kind = variance_kind(include_noise);
        let p = &self.predictor;
        if m == 1 {
            if return_std {
                let (mu, var) = p.mean_and_variance_one(rows, kind);
                let a = PyArray1::from_slice(py, &[mu]);
                let b = PyArray1::from_slice(py, &[var.sqrt()]);
                return (a, b).into_bound_py_any(py);
            }
            return PyArray1::from_slice(py, &[p.mean_one(rows)]).into_bound_py_any(py);
        }
        let mut mean = vec![0.0; m];
        if return_std {
            let mut std = vec![0.0; m];
            py.detach(|| {
                p.predict(rows, &mut mean, Some((&mut std, kind)))?;
                for s in &mut std {
                    *s = s.sqrt();
                }
                Ok(())
            })
            .map_err(to_py)?;
            (PyArray1::from_vec(py, mean), PyArray1::from_vec(py, std)).into_bound_py_any(py)
        } else {
            py.detach(|| p.predict(rows, &mut mean, None))
                .map_err(to_py)?;
            PyArray1::from_vec(py, mean).into_bound_py_any(py)
        }
    }

    /// Mean (and standard deviation) at one point `x` (length d), as floats.
    #[pyo3(signature = (x, return_std=false, include_noise=false))]
    fn predict_one<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        return_std: bool,
        include_noise: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let x = real_array1(x, "x")?;
        let view = x.as_array();
        let owned;
        let xs: &[f64] = match view.as_slice() {
            Some(s) => s,
            None => {
                owned = view.iter().copied().collect::<Vec<f64>>();
                &owned
            }
        };
        if xs.len() != self.post.d {
            return Err(invalid(
                "x",
                &format!("must have {} elements, got {}", self.post.d, xs.len()),
            ));
        }
        self.predictor.checked_one(xs).map_err(to_py)?;
        if return_std {
            let (mu, var) = self
                .predictor
                .mean_and_variance_one(xs, variance_kind(include_noise));
            (mu, var.sqrt()).into_bound_py_any(py)
        } else {
            self.predictor.mean_one(xs).into_bound_py_any(py)
        }
    }

    /// The core model (`uam_core::gp::GaussianProcess`, capacity 256 points of up to 18
    /// inputs), validated by its `from_parts`; `dtype` "float64" or "float32".
    #[pyo3(signature = (dtype="float64"))]
    fn to_core(&self, dtype: &str) -> PyResult<PyCoreGaussianProcess> {
        if self.post.n > CORE_CAPACITY || self.post.d > CORE_INPUTS {
            return Err(invalid(
                "model",
                &format!(
                    "has {} points of dimension {}; the core model holds at most \
                     {CORE_CAPACITY} points of at most {CORE_INPUTS} inputs",
                    self.post.n, self.post.d
                ),
            ));
        }
        let post = &self.post;
        let inner = match dtype {
            "float64" | "f64" => {
                Core::F64(big_stack(|| post.to_gaussian_process().map(Box::new))?.map_err(to_py)?)
            }
            "float32" | "f32" => {
                Core::F32(big_stack(|| post.to_gaussian_process().map(Box::new))?.map_err(to_py)?)
            }
            _ => {
                return Err(invalid(
                    "dtype",
                    &format!("must be 'float64' or 'float32', got {dtype:?}"),
                ));
            }
        };
        Ok(PyCoreGaussianProcess { inner })
    }

    /// Raise `uamgpr.errors.ModelFileError` unless `cholesky_factor` (n × n) and `alpha`
    /// (n) agree with this posterior's to `rtol` relative to the largest entry (used to
    /// validate a loaded model file against its refitted posterior).
    fn check_stored(
        &self,
        cholesky_factor: &Bound<'_, PyAny>,
        alpha: &Bound<'_, PyAny>,
        rtol: f64,
    ) -> PyResult<()> {
        let n = self.post.n;
        let l = real_array2(cholesky_factor, "cholesky_factor")?;
        let l = l.as_array();
        if l.dim() != (n, n) {
            return Err(ModelFileError::new_err(format!(
                "cholesky_factor has shape {:?}, expected ({n}, {n})",
                l.dim()
            )));
        }
        let a = real_array1(alpha, "alpha")?;
        let a = a.as_array();
        if a.len() != n {
            return Err(ModelFileError::new_err(format!(
                "alpha has {} elements, expected {n}",
                a.len()
            )));
        }
        let stored_l: Vec<f64> = l.iter().copied().collect();
        let stored_alpha: Vec<f64> = a.iter().copied().collect();
        let post = &self.post;
        match check_stored(
            &stored_l,
            &stored_alpha,
            &post.cholesky_factor,
            &post.alpha,
            rtol,
        )
        .map_err(to_py)?
        {
            None => Ok(()),
            Some(StoredMismatch {
                part,
                stored,
                refitted,
            }) => Err(ModelFileError::new_err(format!(
                "{part} is inconsistent with the stored training data and \
                 hyperparameters (stored {stored:e}, refitted {refitted:e}): the file was edited \
                 or written by a faulty program"
            ))),
        }
    }
}

pub(crate) use crate::core_gp::*;

/// Register the GP classes and functions.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGpTrainer>()?;
    m.add_class::<PyGpPosterior>()?;
    m.add_class::<PyCoreGaussianProcess>()?;
    m.add_function(wrap_pyfunction!(core_gp_from_parts, m)?)?;
    m.add_function(wrap_pyfunction!(data_sha256, m)?)?;
    // (name, the core's variant) per feature, in code order: the one feature list, which
    // Python reads (and `uamgpr export` writes the variants into its Rust).
    let variants: Vec<(&str, String)> = uam_core::estimation::Feature::ALL
        .iter()
        .map(|f| (f.name(), format!("{f:?}")))
        .collect();
    m.add("FEATURE_VARIANTS", variants)?;
    m.add("CORE_GP_CAPACITY", CORE_CAPACITY)?;
    m.add("CORE_GP_MAX_INPUTS", CORE_INPUTS)?;
    Ok(())
}
