//! The configuration file in the FMU's `resources/` directory ([`RESOURCE_FILE`]),
//! written by `uamgpr fmu` (`python/uamgpr/firmware/fmu.py`) and read by
//! `fmi2Instantiate`; and the `fmuResourceLocation` URI that points to it.
//!
//! # Format (version 1)
//!
//! Little-endian throughout: `u32` as 4 bytes, `f64` as 8-byte IEEE-754 doubles.
//!
//! | Bytes | Field |
//! |---|---|
//! | 8 | magic `UAMGPRFM` |
//! | u32 | format version, 1 |
//! | u32 | controller: 0 GPR (the C ABI, three models), 1 Chen's observer, 2 INDI |
//! | u32 | allocation: 0 pseudo-inverse and clipping, 1 saturation-aware |
//! | f64 | control period `dt` (s): the FMU's step |
//! | 11 × f64 | the vehicle, in `UamgprVehicle`'s order: mass, inertia (3), arm (2), rotor time constant, thrust max, co-axial efficiency, torque coefficient, gravity |
//! | 6 × f64 | the gains: τ_outer (3), τ_inner (3) |
//! | … | the controller's part (below) |
//! | 32 | SHA-256 of every byte before it |
//!
//! The controller's part:
//!
//! * GPR: `u32` number of features F (1 … 8), F × `u32` feature codes (as
//!   `UamgprConfig::features`), `u32` with variance (0 or 1), `f64` rotor lag of the
//!   moment features (s); then for each axis p, q, r: `u32` n (1 … 64), `u32` dim (= F),
//!   `u32` kernel (0 isotropic, 1 ARD), then as `f64` the inputs (n × dim, row-major), the
//!   Cholesky factor (n × n, row-major), α (n), the length scales, input offsets and input
//!   scales (dim each), σ_f², σ_n², the jitter, the output offset and the output scale; then
//!   the 32 bytes of the models' SHA-256 (`uamgpr export`'s `UAMGPR_MODEL_SHA256`, which
//!   `uamgpr_init` recomputes). These are the arrays of `uamgpr export`'s header.
//! * observer: 3 × `f64`, the gain L (1/s) per axis.
//! * INDI: `f64`, the Butterworth cutoff (Hz).
//!
//! The closing SHA-256 catches any corruption of the file (the GPR models' own hash and
//! `uamgpr_init`'s L Lᵀ = K check catch a model that does not match its data); its first 16
//! bytes are the FMU's GUID ([`guid`]), so the modelDescription.xml and the file belong
//! together.

use sha2::{Digest, Sha256};
use std::path::PathBuf;
use uam_ffi::{UAMGPR_MAX_INPUTS, UAMGPR_MAX_POINTS, UamgprGains, UamgprGpModel, UamgprVehicle};

/// The file's name in the FMU's `resources/` directory.
pub const RESOURCE_FILE: &str = "uamgpr_config.bin";

/// The file's first 8 bytes.
pub const MAGIC: [u8; 8] = *b"UAMGPRFM";

/// The format version this library reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// Which controller an FMU flies.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerConfig {
    /// The paper's GPR compensator through the C ABI (`uamgpr_init`, `uamgpr_step`).
    Gpr(Box<GprConfig>),
    /// Chen's nonlinear disturbance observer with gain L (1/s) per axis.
    Observer {
        /// L per axis (1/s).
        gain: [f64; 3],
    },
    /// INDI's disturbance estimate through a second-order Butterworth low-pass.
    Indi {
        /// The filter's cutoff (Hz).
        cutoff_hz: f64,
    },
}

/// The GPR compensator: what `uamgpr export` writes into a `UamgprConfig`.
#[derive(Debug, Clone, PartialEq)]
pub struct GprConfig {
    /// Feature codes (`UamgprConfig::features`), one per model input.
    pub features: Vec<u32>,
    /// Compute the posterior variance each step.
    pub with_variance: bool,
    /// Rotor lag of the moment features (s).
    pub feature_actuator_time_constant: f64,
    /// The p, q and r models.
    pub models: [ModelData; 3],
    /// The models' SHA-256 (`UAMGPR_MODEL_SHA256`).
    pub sha256: [u8; 32],
}

/// One axis model's arrays, as `uamgpr export` writes them (owned).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelData {
    /// Number of training points.
    pub n: u32,
    /// Number of inputs.
    pub dim: u32,
    /// 0 isotropic, 1 ARD.
    pub kernel: u32,
    /// Normalised inputs, n × dim, row-major.
    pub inputs: Vec<f64>,
    /// Lower Cholesky factor, n × n, row-major.
    pub cholesky_factor: Vec<f64>,
    /// α (n).
    pub alpha: Vec<f64>,
    /// Length scales (dim).
    pub length_scales: Vec<f64>,
    /// Input offsets (dim).
    pub input_offset: Vec<f64>,
    /// Input scales (dim).
    pub input_scale: Vec<f64>,
    /// σ_f², σ_n², jitter, output offset, output scale.
    pub scalars: [f64; 5],
}

impl ModelData {
    /// The C ABI's view of these arrays (pointers into `self`: valid while `self` is).
    pub fn as_ffi(&self) -> UamgprGpModel {
        let [
            signal_variance,
            noise_variance,
            jitter,
            output_offset,
            output_scale,
        ] = self.scalars;
        UamgprGpModel {
            n: self.n,
            dim: self.dim,
            kernel: self.kernel,
            inputs: self.inputs.as_ptr(),
            cholesky_factor: self.cholesky_factor.as_ptr(),
            alpha: self.alpha.as_ptr(),
            length_scales: self.length_scales.as_ptr(),
            input_offset: self.input_offset.as_ptr(),
            input_scale: self.input_scale.as_ptr(),
            signal_variance,
            noise_variance,
            jitter,
            output_offset,
            output_scale,
        }
    }
}

/// Everything an FMU instance is built from.
#[derive(Debug, Clone)]
pub struct FmuConfig {
    /// The control period (s), the FMU's communication step.
    pub dt: f64,
    /// 0 pseudo-inverse and clipping, 1 saturation-aware.
    pub allocation: u32,
    /// The controller's vehicle model.
    pub vehicle: UamgprVehicle,
    /// The autopilot's gains.
    pub gains: UamgprGains,
    /// The disturbance compensation.
    pub controller: ControllerConfig,
}

/// Little-endian reader that names the field it could not read.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(format!(
                "{field}: the file ends at byte {} before the {n} bytes of this field (truncated)",
                self.bytes.len()
            ));
        };
        let out = self.bytes.get(self.at..end).unwrap_or_default();
        self.at = end;
        Ok(out)
    }

    fn u32(&mut self, field: &str) -> Result<u32, String> {
        let b = self.take(4, field)?;
        Ok(u32::from_le_bytes(b.try_into().unwrap_or_default()))
    }

    fn f64(&mut self, field: &str) -> Result<f64, String> {
        let b = self.take(8, field)?;
        Ok(f64::from_le_bytes(b.try_into().unwrap_or_default()))
    }

    fn f64s(&mut self, n: usize, field: &str) -> Result<Vec<f64>, String> {
        let b = self.take(n * 8, field)?;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default()))
            .collect())
    }

    fn array<const N: usize>(&mut self, field: &str) -> Result<[f64; N], String> {
        let v = self.f64s(N, field)?;
        Ok(core::array::from_fn(|i| {
            v.get(i).copied().unwrap_or_default()
        }))
    }
}

fn model(r: &mut Reader<'_>, axis: usize, features: usize) -> Result<ModelData, String> {
    let f = |name: &str| format!("models[{axis}].{name}");
    let n = r.u32(&f("n"))?;
    if n == 0 || n as usize > UAMGPR_MAX_POINTS {
        return Err(format!(
            "{}: {n} training points, outside 1 … {UAMGPR_MAX_POINTS} (the C ABI's capacity)",
            f("n")
        ));
    }
    let dim = r.u32(&f("dim"))?;
    if dim as usize != features {
        return Err(format!(
            "{}: {dim} inputs, but the file names {features} features",
            f("dim")
        ));
    }
    let kernel = r.u32(&f("kernel"))?;
    if kernel > 1 {
        return Err(format!(
            "{}: {kernel} is neither 0 (isotropic) nor 1 (ARD)",
            f("kernel")
        ));
    }
    let (n_, d) = (n as usize, dim as usize);
    Ok(ModelData {
        n,
        dim,
        kernel,
        inputs: r.f64s(n_ * d, &f("inputs"))?,
        cholesky_factor: r.f64s(n_ * n_, &f("cholesky_factor"))?,
        alpha: r.f64s(n_, &f("alpha"))?,
        length_scales: r.f64s(d, &f("length_scales"))?,
        input_offset: r.f64s(d, &f("input_offset"))?,
        input_scale: r.f64s(d, &f("input_scale"))?,
        scalars: r.array::<5>(&f(
            "signal_variance, noise_variance, jitter, output_offset or output_scale",
        ))?,
    })
}

/// The configuration in `bytes` (a whole [`RESOURCE_FILE`]), or why not: a message naming
/// the field that is wrong (a wrong magic or version, a truncated field, a count out of
/// range, trailing bytes, a closing SHA-256 that does not match). The values themselves
/// (vehicle, gains, models, period) are checked when the controller is built.
pub fn parse(bytes: &[u8]) -> Result<FmuConfig, String> {
    if bytes.get(..8) != Some(&MAGIC[..]) {
        return Err(format!(
            "magic: the file does not start with {:?}: not a uamgpr FMU configuration",
            core::str::from_utf8(&MAGIC).unwrap_or_default()
        ));
    }
    let body_len = bytes.len().checked_sub(32).filter(|&n| n >= 12);
    let Some(body_len) = body_len else {
        return Err(format!(
            "the file has {} bytes, too few for a header and its SHA-256 (truncated)",
            bytes.len()
        ));
    };
    let (body, stored) = bytes.split_at(body_len);
    let mut r = Reader { bytes: body, at: 8 };
    let version = r.u32("version")?;
    if version != FORMAT_VERSION {
        return Err(format!(
            "version: format {version}, this FMU binary reads format {FORMAT_VERSION}: rebuild the FMU with the same uamgpr release"
        ));
    }
    if Sha256::digest(body).as_slice() != stored {
        return Err(
            "sha256: the file's closing SHA-256 does not match its contents: the file is corrupted or was edited (rebuild the FMU with uamgpr fmu)"
                .to_string(),
        );
    }
    let kind = r.u32("controller")?;
    let allocation = r.u32("allocation")?;
    if allocation > 1 {
        return Err(format!(
            "allocation: {allocation} is neither 0 (pseudo-inverse) nor 1 (saturation-aware)"
        ));
    }
    let dt = r.f64("dt")?;
    let v = r.array::<11>("vehicle")?;
    let vehicle = UamgprVehicle {
        mass: v[0],
        inertia: [v[1], v[2], v[3]],
        arm: [v[4], v[5]],
        actuator_time_constant: v[6],
        thrust_max: v[7],
        coaxial_efficiency: v[8],
        torque_coefficient: v[9],
        gravity: v[10],
    };
    let g = r.array::<6>("gains")?;
    let gains = UamgprGains {
        tau_outer: [g[0], g[1], g[2]],
        tau_inner: [g[3], g[4], g[5]],
    };
    let controller = match kind {
        0 => {
            let count = r.u32("num_features")? as usize;
            if count == 0 || count > UAMGPR_MAX_INPUTS {
                return Err(format!(
                    "num_features: {count}, outside 1 … {UAMGPR_MAX_INPUTS} (the C ABI's capacity)"
                ));
            }
            let mut features = Vec::with_capacity(count);
            for i in 0..count {
                features.push(r.u32(&format!("features[{i}]"))?);
            }
            let with_variance = match r.u32("with_variance")? {
                0 => false,
                1 => true,
                other => return Err(format!("with_variance: {other} is neither 0 nor 1")),
            };
            let lag = r.f64("feature_actuator_time_constant")?;
            let models = [
                model(&mut r, 0, count)?,
                model(&mut r, 1, count)?,
                model(&mut r, 2, count)?,
            ];
            let sha = r.take(32, "models_sha256")?;
            ControllerConfig::Gpr(Box::new(GprConfig {
                features,
                with_variance,
                feature_actuator_time_constant: lag,
                models,
                sha256: sha.try_into().unwrap_or_default(),
            }))
        }
        1 => ControllerConfig::Observer {
            gain: r.array::<3>("observer_gain")?,
        },
        2 => ControllerConfig::Indi {
            cutoff_hz: r.f64("indi_cutoff_hz")?,
        },
        other => {
            return Err(format!(
                "controller: {other} is none of 0 (gpr), 1 (observer), 2 (indi)"
            ));
        }
    };
    if r.at != body.len() {
        return Err(format!(
            "{} bytes after the end of the configuration (a file of another layout)",
            body.len() - r.at
        ));
    }
    Ok(FmuConfig {
        dt,
        allocation,
        vehicle,
        gains,
        controller,
    })
}

/// The bytes of `config` in the format [`parse`] reads, SHA-256 closed (what the Python
/// side writes; for tests and Rust tools).
pub fn encode(config: &FmuConfig) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    let u32s = |out: &mut Vec<u8>, v: &[u32]| v.iter().for_each(|x| out.extend(x.to_le_bytes()));
    let f64s = |out: &mut Vec<u8>, v: &[f64]| v.iter().for_each(|x| out.extend(x.to_le_bytes()));
    let kind = match config.controller {
        ControllerConfig::Gpr(_) => 0,
        ControllerConfig::Observer { .. } => 1,
        ControllerConfig::Indi { .. } => 2,
    };
    u32s(&mut out, &[FORMAT_VERSION, kind, config.allocation]);
    f64s(&mut out, &[config.dt]);
    let v = &config.vehicle;
    f64s(&mut out, &[v.mass]);
    f64s(&mut out, &v.inertia);
    f64s(&mut out, &v.arm);
    f64s(
        &mut out,
        &[
            v.actuator_time_constant,
            v.thrust_max,
            v.coaxial_efficiency,
            v.torque_coefficient,
            v.gravity,
        ],
    );
    f64s(&mut out, &config.gains.tau_outer);
    f64s(&mut out, &config.gains.tau_inner);
    match &config.controller {
        ControllerConfig::Gpr(g) => {
            u32s(&mut out, &[g.features.len() as u32]);
            u32s(&mut out, &g.features);
            u32s(&mut out, &[u32::from(g.with_variance)]);
            f64s(&mut out, &[g.feature_actuator_time_constant]);
            for m in &g.models {
                u32s(&mut out, &[m.n, m.dim, m.kernel]);
                for part in [
                    &m.inputs,
                    &m.cholesky_factor,
                    &m.alpha,
                    &m.length_scales,
                    &m.input_offset,
                    &m.input_scale,
                ] {
                    f64s(&mut out, part);
                }
                f64s(&mut out, &m.scalars);
            }
            out.extend(g.sha256);
        }
        ControllerConfig::Observer { gain } => f64s(&mut out, gain),
        ControllerConfig::Indi { cutoff_hz } => f64s(&mut out, &[*cutoff_hz]),
    }
    let digest = Sha256::digest(&out);
    out.extend(digest);
    out
}

/// The FMU's GUID for a configuration file: its closing SHA-256's first 16 bytes as
/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` (lower-case hex), as `uamgpr fmu` writes it
/// into modelDescription.xml; None for a file shorter than its SHA-256.
pub fn guid(bytes: &[u8]) -> Option<String> {
    let start = bytes.len().checked_sub(32)?;
    let h = bytes.get(start..start + 16)?;
    let hex: String = h.iter().map(|b| format!("{b:02x}")).collect();
    let part = |a: usize, b: usize| hex.get(a..b).unwrap_or_default().to_string();
    Some(format!(
        "{{{}-{}-{}-{}-{}}}",
        part(0, 8),
        part(8, 12),
        part(12, 16),
        part(16, 20),
        part(20, 32)
    ))
}

/// The directory a `fmuResourceLocation` URI names: `file:///dir`, `file://localhost/dir`
/// or `file:/dir`, percent-encoded bytes decoded (`%20` a space), a trailing `/`
/// ignored. Any other scheme or host is refused with a message.
pub fn resource_directory(uri: &str) -> Result<PathBuf, String> {
    let rest = if let Some(rest) = uri.strip_prefix("file://") {
        if rest.starts_with('/') {
            rest
        } else if let Some(rest) = rest.strip_prefix("localhost") {
            if !rest.starts_with('/') {
                return Err(format!(
                    "fmuResourceLocation {uri:?}: not an absolute file URI (file:///…)"
                ));
            }
            rest
        } else {
            return Err(format!(
                "fmuResourceLocation {uri:?}: a file URI of another host; the FMU reads its resources from a local directory (file:///…)"
            ));
        }
    } else if let Some(rest) = uri.strip_prefix("file:") {
        if !rest.starts_with('/') {
            return Err(format!(
                "fmuResourceLocation {uri:?}: not an absolute file URI (file:///…)"
            ));
        }
        rest
    } else {
        return Err(format!(
            "fmuResourceLocation {uri:?}: not a file URI (file:///…): the FMU reads its resources from a local directory"
        ));
    };
    let mut bytes = Vec::with_capacity(rest.len());
    let raw = rest.as_bytes();
    let mut i = 0;
    while let Some(&b) = raw.get(i) {
        if b == b'%' {
            let hex = raw
                .get(i + 1..i + 3)
                .and_then(|h| core::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            let Some(decoded) = hex else {
                return Err(format!(
                    "fmuResourceLocation {uri:?}: a '%' at byte {i} not followed by two hex digits"
                ));
            };
            bytes.push(decoded);
            i += 3;
        } else {
            bytes.push(b);
            i += 1;
        }
    }
    while bytes.len() > 1 && bytes.last() == Some(&b'/') {
        bytes.pop();
    }
    path_from_bytes(bytes)
}

#[cfg(unix)]
fn path_from_bytes(bytes: Vec<u8>) -> Result<PathBuf, String> {
    use std::os::unix::ffi::OsStringExt;
    Ok(PathBuf::from(std::ffi::OsString::from_vec(bytes)))
}

#[cfg(not(unix))]
fn path_from_bytes(bytes: Vec<u8>) -> Result<PathBuf, String> {
    String::from_utf8(bytes)
        .map(PathBuf::from)
        .map_err(|_| "fmuResourceLocation: the decoded path is not UTF-8".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_decode() {
        let d = |u: &str| resource_directory(u).map(|p| p.display().to_string());
        assert_eq!(
            d("file:///tmp/a%20b/resources"),
            Ok("/tmp/a b/resources".into())
        );
        assert_eq!(d("file:///tmp/x/resources/"), Ok("/tmp/x/resources".into()));
        assert_eq!(d("file://localhost/tmp/x"), Ok("/tmp/x".into()));
        assert_eq!(d("file:/tmp/x"), Ok("/tmp/x".into()));
        assert!(d("http://example.org/x").is_err_and(|e| e.contains("not a file URI")));
        assert!(d("file://server/x").is_err_and(|e| e.contains("another host")));
        assert!(d("file:///tmp/%zz").is_err_and(|e| e.contains("two hex digits")));
        assert!(d("file:relative").is_err());
    }

    #[test]
    fn guid_is_the_closing_hash() {
        let mut bytes = vec![0u8; 8];
        bytes.extend((0u8..32).collect::<Vec<_>>());
        assert_eq!(
            guid(&bytes).as_deref(),
            Some("{00010203-0405-0607-0809-0a0b0c0d0e0f}")
        );
        assert_eq!(guid(&[0; 3]), None);
    }
}
