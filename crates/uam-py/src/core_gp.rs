//! The core model in Python (`CoreGaussianProcess`: `uam_core::gp::GaussianProcess` of
//! capacity [`CORE_CAPACITY`] points and [`CORE_INPUTS`] inputs, f64 or f32), its parts
//! as plain data, and the compensator's data hash computed by the core
//! (`data_sha256`).

use numpy::PyArray1;
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use uam_core::compensator::{CompensatorDigest, HashedScalar};
use uam_core::estimation::Feature;
use uam_core::gp::{FlatParts, GaussianProcess, VarianceKind};

use crate::convert::{big_stack, finite_real, integer};
use crate::gp::*;
use crate::{finite_matrix, finite_vector, invalid, to_py};

#[derive(Debug, PartialEq)]
pub(crate) enum Core {
    F64(Box<CoreModel<f64>>),
    F32(Box<CoreModel<f32>>),
}

/// A query of `x.len()` ≤ [`CORE_INPUTS`] values as the core's padded input vector.
pub(crate) fn query<T: uam_core::Real>(x: &[f64]) -> nalgebra::SVector<T, CORE_INPUTS> {
    nalgebra::SVector::from_fn(|k, _| nalgebra::convert(x.get(k).copied().unwrap_or(0.0)))
}

pub(crate) fn wide<T: uam_core::Real>(v: T) -> f64 {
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
    pub(crate) inner: Core,
}

/// The parts of a core model as plain Python data (f32 values widened to f64, exactly):
/// inputs n × d, the factor row-major n × n, α, and the settings.
pub(crate) fn parts_dict<'py, T: uam_core::Real>(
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

/// A model's parts read from Python (a dict as [`parts_dict`] gives it), each value
/// checked finite, its length checked, and rounded to `T` as the core rounds; the one
/// reader of a parts dict (a core model from parts, and the data hash).
struct OwnedParts<T: uam_core::Real> {
    dim: usize,
    inputs: Vec<T>,
    cholesky_factor: Vec<T>,
    alpha: Vec<T>,
    kernel: uam_core::gp::KernelKind,
    length_scales: Vec<T>,
    signal_variance: T,
    noise_variance: T,
    input_offset: Vec<T>,
    input_scale: Vec<T>,
    output_offset: T,
    output_scale: T,
    jitter: T,
}

impl<T: uam_core::Real> OwnedParts<T> {
    /// Read `d`, naming a field `{prefix}.{key}` in an error.
    fn read(d: &Bound<'_, PyDict>, prefix: &str) -> PyResult<Self> {
        let field = |key: &str| format!("{prefix}.{key}");
        let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            d.get_item(key)?
                .ok_or_else(|| invalid(&field(key), "is missing"))
        };
        let narrow = |v: f64| -> T { nalgebra::convert::<f64, T>(v) };
        let vector = |key: &str, len: usize| -> PyResult<Vec<T>> {
            let v = finite_vector(&get(key)?, &field(key))?;
            if v.len() != len {
                return Err(invalid(&field(key), &format!("must have {len} values")));
            }
            Ok(v.into_iter().map(narrow).collect())
        };
        let scalar = |key: &str| -> PyResult<T> {
            Ok(vector(key, 1)
                .or_else(|_| finite_real(&get(key)?, &field(key)).map(|v| vec![narrow(v)]))?[0])
        };
        let (rows, n, dim) = finite_matrix(&get("inputs")?, &field("inputs"), None)?;
        if n == 0 || n > CORE_CAPACITY || dim == 0 || dim > CORE_INPUTS {
            return Err(invalid(
                &field("inputs"),
                &format!("must have 1 to {CORE_CAPACITY} rows of 1 to {CORE_INPUTS} inputs"),
            ));
        }
        let kernel: String = get("kernel")?.extract()?;
        Ok(OwnedParts {
            dim,
            inputs: rows.into_iter().map(narrow).collect(),
            cholesky_factor: vector("cholesky_factor", n * n)?,
            alpha: vector("alpha", n)?,
            kernel: kind_from(&kernel)?,
            length_scales: vector("length_scales", dim)?,
            signal_variance: scalar("signal_variance")?,
            noise_variance: scalar("noise_variance")?,
            input_offset: vector("input_offset", dim)?,
            input_scale: vector("input_scale", dim)?,
            output_offset: scalar("output_offset")?,
            output_scale: scalar("output_scale")?,
            jitter: scalar("jitter")?,
        })
    }

    /// The core's view of these parts.
    fn flat(&self) -> FlatParts<'_, T> {
        FlatParts {
            dim: self.dim,
            inputs: &self.inputs,
            cholesky_factor: &self.cholesky_factor,
            alpha: &self.alpha,
            kernel: self.kernel,
            length_scales: &self.length_scales,
            signal_variance: self.signal_variance,
            noise_variance: self.noise_variance,
            input_offset: &self.input_offset,
            input_scale: &self.input_scale,
            output_offset: self.output_offset,
            output_scale: self.output_scale,
            jitter: self.jitter,
        }
    }

    /// Storage for the rows that [`uam_core::gp::FlatParts::padded`] pads to the core's
    /// inputs.
    fn padded_rows(&self) -> Vec<[T; CORE_INPUTS]> {
        vec![[T::zero(); CORE_INPUTS]; self.alpha.len()]
    }
}

pub(crate) fn model_from_parts<T: uam_core::Real>(
    d: &Bound<'_, pyo3::types::PyDict>,
) -> PyResult<Box<CoreModel<T>>> {
    let owned = OwnedParts::<T>::read(d, "parts")?;
    let mut rows = owned.padded_rows();
    let parts = owned.flat().padded(&mut rows).map_err(to_py)?;
    big_stack(|| GaussianProcess::from_parts(&parts).map(Box::new))?.map_err(to_py)
}

/// What `CoreGaussianProcess.__reduce__` returns: the rebuilding function and its arguments.
pub(crate) type Reduced<'py> = (
    Bound<'py, PyAny>,
    (&'static str, Bound<'py, pyo3::types::PyDict>),
);

/// Rebuild a core model from `CoreGaussianProcess.__reduce__`'s parts (validated by the
/// core's `from_parts`).
#[pyfunction]
pub(crate) fn core_gp_from_parts(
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

/// The SHA-256 (hex) of the compensator data `parts` (one dict per model, as
/// `uamgpr.export.core_parts` or `posterior_parts` give them) and the feature `codes`, in
/// `dtype` ("float64" or "float32"), in the core's byte layout
/// (`uam_core::compensator::integrity`): what a model file's `data_sha256` and an
/// export's hash record.
#[pyfunction]
#[pyo3(signature = (parts, codes, dtype="float64"))]
pub(crate) fn data_sha256(
    parts: Vec<Bound<'_, PyDict>>,
    codes: Vec<Bound<'_, PyAny>>,
    dtype: &str,
) -> PyResult<String> {
    let features = codes
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let code = integer(c, &format!("codes[{k}]"), 0, CORE_INPUTS as i64 - 1)?;
            Ok(Feature::ALL[code as usize])
        })
        .collect::<PyResult<Vec<_>>>()?;
    let digest = match dtype {
        "float64" | "f64" => digest_of::<f64>(&parts, &features)?,
        "float32" | "f32" => digest_of::<f32>(&parts, &features)?,
        _ => {
            return Err(invalid(
                "dtype",
                &format!("must be 'float64' or 'float32', got {dtype:?}"),
            ));
        }
    };
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

/// [`data_sha256`] in the scalar type `T` (the values rounded to it as the core rounds).
fn digest_of<T: HashedScalar>(
    parts: &[Bound<'_, PyDict>],
    features: &[Feature],
) -> PyResult<[u8; 32]> {
    let mut digest = CompensatorDigest::new();
    for (k, d) in parts.iter().enumerate() {
        let owned = OwnedParts::<T>::read(d, &format!("parts[{k}]"))?;
        let mut rows = owned.padded_rows();
        let model = owned.flat().padded(&mut rows).map_err(to_py)?;
        digest.model(&model).map_err(to_py)?;
    }
    Ok(digest.finish(features))
}
