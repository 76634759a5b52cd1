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
use uam_core::gp::{GaussianProcess, KernelKind, VarianceKind};
use uam_train::{
    BoxLbfgsOptions, FitOptions, Hyperparameters, Posterior, Predictor, TrainError, TrainOptions,
    TrainingSet, fit_hyperparameters, log_marginal_likelihood,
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

fn kind_from(name: &str) -> PyResult<KernelKind> {
    match name {
        "ard" => Ok(KernelKind::Ard),
        "isotropic" => Ok(KernelKind::Isotropic),
        _ => Err(invalid(
            "kernel",
            &format!("must be 'ard' or 'isotropic', got {name:?}"),
        )),
    }
}

fn kind_name(kind: KernelKind) -> &'static str {
    match kind {
        KernelKind::Ard => "ard",
        KernelKind::Isotropic => "isotropic",
    }
}

fn variance_kind(include_noise: bool) -> VarianceKind {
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
    fn hyper(&self, theta: &Bound<'_, PyAny>) -> PyResult<Hyperparameters> {
        let t = finite_vector(theta, "theta")?;
        Hyperparameters::from_log(self.kind, self.set.dim(), &t).map_err(to_py)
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
        Hyperparameters::num_log_parameters(self.kind, self.set.dim())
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
        let p = Hyperparameters::num_log_parameters(self.kind, self.set.dim());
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
        let p = Hyperparameters::num_log_parameters(self.kind, self.set.dim());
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
        let compare = |name: &str, stored: &mut dyn Iterator<Item = f64>, ours: &[f64]| {
            let scale = ours.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            for (s, &o) in stored.zip(ours) {
                // Written so that NaN fails.
                let agrees = (s - o).abs() <= rtol * scale;
                if !agrees {
                    return Err(ModelFileError::new_err(format!(
                        "{name} is inconsistent with the stored training data and \
                         hyperparameters (stored {s:e}, refitted {o:e}): the file was edited \
                         or written by a faulty program"
                    )));
                }
            }
            Ok(())
        };
        compare(
            "cholesky_factor",
            &mut l.iter().copied(),
            &self.post.cholesky_factor,
        )?;
        compare("alpha", &mut a.iter().copied(), &self.post.alpha)
    }
}

#[derive(Debug, PartialEq)]
enum Core {
    F64(Box<CoreModel<f64>>),
    F32(Box<CoreModel<f32>>),
}

/// A query of `x.len()` ≤ [`CORE_INPUTS`] values as the core's padded input vector.
fn query<T: uam_core::Real>(x: &[f64]) -> nalgebra::SVector<T, CORE_INPUTS> {
    nalgebra::SVector::from_fn(|k, _| nalgebra::convert(x.get(k).copied().unwrap_or(0.0)))
}

fn wide<T: uam_core::Real>(v: T) -> f64 {
    nalgebra::try_convert::<T, f64>(v).unwrap_or(f64::NAN)
}

impl Core {
    fn mean_and_variance(&self, x: &[f64], kind: VarianceKind) -> (f64, f64) {
        match self {
            Core::F64(gp) => gp.mean_and_variance(&query(x), kind),
            Core::F32(gp) => {
                let (m, v) = gp.mean_and_variance(&query(x), kind);
                (f64::from(m), f64::from(v))
            }
        }
    }

    fn mean(&self, x: &[f64]) -> f64 {
        match self {
            Core::F64(gp) => gp.mean(&query(x)),
            Core::F32(gp) => f64::from(gp.mean(&query(x))),
        }
    }

    fn len(&self) -> usize {
        match self {
            Core::F64(gp) => gp.len(),
            Core::F32(gp) => gp.len(),
        }
    }

    fn dim(&self) -> usize {
        match self {
            Core::F64(gp) => gp.dim(),
            Core::F32(gp) => gp.dim(),
        }
    }
}

/// The core's model `uam_core::gp::GaussianProcess` (T = f64 or f32, capacity 256 points
/// of up to 18 inputs): what the flight computer runs. Predictions come from the core's
/// own code.
#[pyclass(frozen, name = "CoreGaussianProcess", module = "uamgpr._core")]
#[derive(Debug)]
pub struct PyCoreGaussianProcess {
    inner: Core,
}

/// The parts of a core model as plain Python data (f32 values widened to f64, exactly):
/// inputs n × d, the factor row-major n × n, α, and the settings.
fn parts_dict<'py, T: uam_core::Real>(
    py: Python<'py>,
    gp: &CoreModel<T>,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let (n, dim) = (gp.len(), gp.dim());
    let d = pyo3::types::PyDict::new(py);
    let inputs: Vec<Vec<f64>> = gp
        .normalised_inputs()
        .iter()
        .map(|r| r[..dim].iter().map(|&v| wide(v)).collect())
        .collect();
    d.set_item("inputs", inputs)?;
    let mut l = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            l.push(wide(gp.cholesky_entry(i, j)));
        }
    }
    d.set_item("cholesky_factor", l)?;
    d.set_item(
        "alpha",
        gp.alpha().iter().map(|&v| wide(v)).collect::<Vec<_>>(),
    )?;
    let h = gp.hyperparameters();
    let first = |v: &nalgebra::SVector<T, CORE_INPUTS>| -> Vec<f64> {
        v.iter().take(dim).map(|&x| wide(x)).collect()
    };
    d.set_item("kernel", kind_name(h.kernel.kind()))?;
    d.set_item("length_scales", first(&h.kernel.length_scales()))?;
    d.set_item("signal_variance", wide(h.signal_variance))?;
    d.set_item("noise_variance", wide(h.noise_variance))?;
    let norm = gp.normalisation();
    d.set_item("input_offset", first(&norm.input_offset))?;
    d.set_item("input_scale", first(&norm.input_scale))?;
    d.set_item("output_offset", wide(norm.output_offset))?;
    d.set_item("output_scale", wide(norm.output_scale))?;
    d.set_item("jitter", wide(gp.jitter()))?;
    Ok(d)
}

fn model_from_parts<T: uam_core::Real>(
    d: &Bound<'_, pyo3::types::PyDict>,
) -> PyResult<Box<CoreModel<T>>> {
    use uam_core::gp::{Hyperparameters as CoreHyper, Kernel, ModelParts, Normalisation};
    let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(key)?
            .ok_or_else(|| invalid(&format!("parts.{key}"), "is missing"))
    };
    let narrow = |v: f64| -> T { nalgebra::convert::<f64, T>(v) };
    let vector = |key: &str, len: usize| -> PyResult<Vec<T>> {
        let v = finite_vector(&get(key)?, &format!("parts.{key}"))?;
        if v.len() != len {
            return Err(invalid(
                &format!("parts.{key}"),
                &format!("must have {len} values"),
            ));
        }
        Ok(v.into_iter().map(narrow).collect())
    };
    let scalar = |key: &str| -> PyResult<T> {
        Ok(vector(key, 1).or_else(|_| {
            crate::convert::finite_real(&get(key)?, &format!("parts.{key}"))
                .map(|v| vec![narrow(v)])
        })?[0])
    };
    let (rows, n, dim) = finite_matrix(&get("inputs")?, "parts.inputs", None)?;
    if n == 0 || n > CORE_CAPACITY || dim == 0 || dim > CORE_INPUTS {
        return Err(invalid(
            "parts.inputs",
            &format!("must have 1 to {CORE_CAPACITY} rows of 1 to {CORE_INPUTS} inputs"),
        ));
    }
    let inputs: Vec<[T; CORE_INPUTS]> = rows
        .chunks_exact(dim)
        .map(|row| core::array::from_fn(|k| narrow(row.get(k).copied().unwrap_or(0.0))))
        .collect();
    let l = vector("cholesky_factor", n * n)?;
    let alpha = vector("alpha", n)?;
    let ell = vector("length_scales", dim)?;
    let padded = |v: &[T], pad: f64| {
        nalgebra::SVector::<T, CORE_INPUTS>::from_fn(|k, _| {
            v.get(k).copied().unwrap_or_else(|| narrow(pad))
        })
    };
    let kernel: String = get("kernel")?.extract()?;
    let kernel = match kind_from(&kernel)? {
        KernelKind::Ard => Kernel::Ard {
            length_scales: padded(&ell, 1.0),
        },
        KernelKind::Isotropic => Kernel::Isotropic {
            length_scale: ell[0],
        },
    };
    let parts = ModelParts {
        dim,
        inputs: &inputs,
        cholesky_factor: &l,
        alpha: &alpha,
        hyperparameters: CoreHyper {
            kernel,
            signal_variance: scalar("signal_variance")?,
            noise_variance: scalar("noise_variance")?,
        },
        normalisation: Normalisation {
            input_offset: padded(&vector("input_offset", dim)?, 0.0),
            input_scale: padded(&vector("input_scale", dim)?, 1.0),
            output_offset: scalar("output_offset")?,
            output_scale: scalar("output_scale")?,
        },
        jitter: scalar("jitter")?,
    };
    big_stack(|| GaussianProcess::from_parts(&parts).map(Box::new))?.map_err(to_py)
}

/// What `CoreGaussianProcess.__reduce__` returns: the rebuilding function and its arguments.
type Reduced<'py> = (
    Bound<'py, PyAny>,
    (&'static str, Bound<'py, pyo3::types::PyDict>),
);

/// Rebuild a core model from `CoreGaussianProcess.__reduce__`'s parts (validated by the
/// core's `from_parts`).
#[pyfunction]
fn core_gp_from_parts(
    dtype: &str,
    parts: &Bound<'_, pyo3::types::PyDict>,
) -> PyResult<PyCoreGaussianProcess> {
    let inner = match dtype {
        "float64" => Core::F64(model_from_parts::<f64>(parts)?),
        "float32" => Core::F32(model_from_parts::<f32>(parts)?),
        _ => return Err(invalid("dtype", "must be 'float64' or 'float32'")),
    };
    Ok(PyCoreGaussianProcess { inner })
}

impl PyCoreGaussianProcess {
    /// One query point of this model's d inputs, checked finite (argument `x`).
    fn point(&self, x: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let xs = finite_vector(x, "x")?;
        let d = self.inner.dim();
        if xs.len() != d {
            return Err(invalid(
                "x",
                &format!("must have {d} elements, got {}", xs.len()),
            ));
        }
        Ok(xs)
    }

    /// Number of inputs d.
    pub(crate) fn n_inputs(&self) -> usize {
        self.inner.dim()
    }

    /// The f64 core model, for the closed loop (which runs in f64).
    pub(crate) fn core_f64(&self) -> Option<&CoreModel<f64>> {
        match &self.inner {
            Core::F64(gp) => Some(gp),
            Core::F32(_) => None,
        }
    }

    /// The f32 core model, for an f32 compensator inside the f64 loop.
    pub(crate) fn core_f32(&self) -> Option<&CoreModel<f32>> {
        match &self.inner {
            Core::F32(gp) => Some(gp),
            Core::F64(_) => None,
        }
    }
}

#[pymethods]
impl PyCoreGaussianProcess {
    /// Pickle support: rebuilt from its parts by the core's `from_parts`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        let rebuild = py.import("uamgpr._core")?.getattr("core_gp_from_parts")?;
        Ok(match &self.inner {
            Core::F64(gp) => (rebuild, ("float64", parts_dict(py, gp.as_ref())?)),
            Core::F32(gp) => (rebuild, ("float32", parts_dict(py, gp.as_ref())?)),
        })
    }

    /// Value equality: same dtype, settings, points, factor and α.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyCoreGaussianProcess>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    /// Number of training points n.
    #[getter]
    fn n(&self) -> usize {
        self.inner.len()
    }
    /// Number of inputs d.
    #[getter]
    fn d(&self) -> usize {
        self.inner.dim()
    }
    /// Most points a core model built here can hold (256).
    #[getter]
    fn capacity(&self) -> usize {
        CORE_CAPACITY
    }
    /// "float64" or "float32".
    #[getter]
    fn dtype(&self) -> &'static str {
        match self.inner {
            Core::F64(_) => "float64",
            Core::F32(_) => "float32",
        }
    }
    /// Bytes of the core model (`GaussianProcess::size_bytes`; set by the capacity, not n).
    #[getter]
    fn size_bytes(&self) -> usize {
        match self.inner {
            Core::F64(_) => CoreModel::<f64>::size_bytes(),
            Core::F32(_) => CoreModel::<f32>::size_bytes(),
        }
    }

    /// Posterior mean at one point (length d), `checked_mean` semantics (NaN is an error).
    fn mean(&self, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let xs = self.point(x)?;
        Ok(self.inner.mean(&xs))
    }

    /// (mean, variance) at one point; the latent variance unless `include_noise`.
    #[pyo3(signature = (x, include_noise=false))]
    fn mean_and_variance(&self, x: &Bound<'_, PyAny>, include_noise: bool) -> PyResult<(f64, f64)> {
        let xs = self.point(x)?;
        Ok(self
            .inner
            .mean_and_variance(&xs, variance_kind(include_noise)))
    }

    /// Mean (and standard deviation) at the rows of `X` (shape (m, d)), point by point
    /// through the core.
    #[pyo3(signature = (x, return_std=false, include_noise=false))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        return_std: bool,
        include_noise: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dim = self.inner.dim();
        let (rows, m, _) = finite_matrix(x, "X", Some(dim))?;
        let kind = variance_kind(include_noise);
        let (mean, std) = py.detach(|| {
            let mut mean = Vec::with_capacity(m);
            let mut std = Vec::with_capacity(if return_std { m } else { 0 });
            for row in rows.chunks_exact(dim) {
                if return_std {
                    let (mu, var) = self.inner.mean_and_variance(row, kind);
                    mean.push(mu);
                    std.push(var.sqrt());
                } else {
                    mean.push(self.inner.mean(row));
                }
            }
            (mean, std)
        });
        if return_std {
            (PyArray1::from_vec(py, mean), PyArray1::from_vec(py, std)).into_bound_py_any(py)
        } else {
            PyArray1::from_vec(py, mean).into_bound_py_any(py)
        }
    }
}

/// Register this module's classes and functions.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGpTrainer>()?;
    m.add_class::<PyGpPosterior>()?;
    m.add_class::<PyCoreGaussianProcess>()?;
    m.add_function(wrap_pyfunction!(core_gp_from_parts, m)?)?;
    m.add("CORE_GP_CAPACITY", CORE_CAPACITY)?;
    m.add("CORE_GP_MAX_INPUTS", CORE_INPUTS)?;
    Ok(())
}
