"""The autopilot as an FMI 2.0 co-simulation FMU, for Simulink, OpenModelica, Dymola and
any other FMI importer (``uamgpr fmu``; ``docs/fmu.md``).

:func:`build_fmu` writes one ``.fmu`` file (a zip, written atomically: complete or
absent), in the form of the Modelica Association's Reference-FMUs:

* ``modelDescription.xml``: FMI 2.0, ``<CoSimulation>`` with a fixed communication step
  (``canHandleVariableCommunicationStepSize="false"``, the ``DefaultExperiment`` step
  size the control period), unit and type definitions, the variables of
  :data:`VARIABLES` (value reference = index − 1), and the model structure (outputs and
  initial unknowns, none depending directly on an input: the outputs change only in
  ``fmi2DoStep``);
* ``binaries/linux64/<modelIdentifier>.so``: the shared library of ``crates/uam-fmu``,
  which exports every ``fmi2*`` function and runs the C ABI (GPR) or the core (observer,
  INDI); found by :func:`find_binary`;
* ``resources/uamgpr_config.bin``: the configuration the library reads at
  ``fmi2Instantiate``, little-endian (the layout is documented in
  ``crates/uam-fmu/src/resource.rs``): the controller, allocation, period, vehicle and
  gains, and for GPR the features and the three models with their SHA-256, the same
  data as ``uamgpr export``'s header, then the SHA-256 of the whole file, whose first 16
  bytes are the FMU's GUID;
* ``documentation/index.html``: a short description.

Controllers: ``gpr`` (three model files, p, q, r, of format version 3: the features,
vehicle and gains come from their training context, as for ``uamgpr export``),
``observer`` (Chen's, L = 10/s) and ``indi`` (50 Hz Butterworth), with the vehicle and
gains given (the paper's by default): the estimators ``uamgpr simulate --controller``
flies, predicting every step.
"""

from __future__ import annotations

import hashlib
import html
import os
import re
import struct
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from .. import _core
from .._io import atomic_write, check_output_file, path_argument
from ..errors import ParameterError
from ..learn.controllers import INDI_CUTOFF_HZ, OBSERVER_GAIN
from ..learn.integrity import core_parts, data_hash
from ..sim.vehicle import vehicle_json
from ..validation import choice, flag, real, reals3
from .export import MAX_INPUTS, MAX_POINTS, _common_context, _loaded

__all__ = [
    "BINARY_ENV", "CONTROLLERS", "FORMAT_VERSION", "MODEL_IDENTIFIER", "PACKAGED_BINARY", "RESOURCE_FILE",
    "VARIABLES", "Variable", "build_fmu", "config_bytes", "find_binary", "guid", "model_description",
]  # fmt: skip

#: The controllers an FMU flies.
CONTROLLERS = ("gpr", "observer", "indi")
#: The FMU's default model identifier (its binary's name).
MODEL_IDENTIFIER = "uamgpr_autopilot"
#: The configuration file in ``resources/`` and its format version (``crates/uam-fmu``).
RESOURCE_FILE = "uamgpr_config.bin"
FORMAT_VERSION = 1
_MAGIC = b"UAMGPRFM"
#: The environment variable naming the FMU binary to package.
BINARY_ENV = "UAMGPR_FMU_BINARY"
#: Where an installed package keeps the binary (tests/check.sh copies it there).
PACKAGED_BINARY = Path(__file__).resolve().parent / "_fmu" / "linux64" / "uamgpr_autopilot.so"
_SOURCE_ROOT = Path(__file__).resolve().parents[3]
_PLATFORM = "linux64"
_ALLOCATIONS = ("pseudo_inverse", "saturation_aware")
_FMI2_FUNCTIONS = (
    "GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment EnterInitializationMode "
    "ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean GetString SetReal SetInteger SetBoolean "
    "SetString GetFMUstate SetFMUstate FreeFMUstate SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate "
    "GetDirectionalDerivative SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus "
    "GetRealStatus GetIntegerStatus GetBooleanStatus GetStringStatus"
).split()


@dataclass(frozen=True)
class Variable:
    """One scalar variable of the FMU (``crates/uam-fmu/src/variables.rs`` has the same
    table): its value reference is its index in :data:`VARIABLES`."""

    name: str
    causality: str
    variability: str
    declared_type: str | None
    description: str
    start: float | None = None
    bounded: bool = False


def _vector(name: str, n: int, causality: str, variability: str, declared_type: str, what: Sequence[str],
            start: float | None = None, bounded: bool = False) -> list[Variable]:  # fmt: skip
    return [
        Variable(f"{name}[{i + 1}]", causality, variability, declared_type, what[i], start, bounded)
        for i in range(n)
    ]


_AXES3 = ("roll (about x, FRD)", "pitch (about y)", "yaw (about z)")
_ROTORS = tuple(f"rotor {i + 1}" for i in range(8))

#: Every variable, in value-reference order.
VARIABLES: tuple[Variable, ...] = (
    Variable("dt", "parameter", "fixed", "Time", "control period: the communication step, one control step each",
             start=None),  # fmt: skip
    *_vector("euler", 3, "input", "continuous", "Angle", ("measured roll angle phi (3-2-1, NED to FRD)",
             "measured pitch angle theta", "measured yaw angle psi"), 0.0),  # fmt: skip
    *_vector("rates", 3, "input", "continuous", "AngularVelocity", ("measured body rate p", "measured body rate q",
             "measured body rate r"), 0.0),  # fmt: skip
    *_vector("velocity", 3, "input", "continuous", "Velocity", ("body velocity u (FRD)", "body velocity v",
             "body velocity w"), 0.0),  # fmt: skip
    *_vector("command", 3, "input", "continuous", "Angle", ("commanded roll angle", "commanded pitch angle",
             "commanded yaw angle"), 0.0),  # fmt: skip
    *_vector("rotor_health", 8, "input", "discrete", "Fraction",
             [f"health of {r} (1 healthy, 0 failed)" for r in _ROTORS], 1.0, bounded=True),  # fmt: skip
    *_vector("throttle", 8, "output", "discrete", "Fraction", [f"throttle of {r}" for r in _ROTORS],
             bounded=True),  # fmt: skip
    *_vector("estimate", 3, "output", "discrete", "AngularAcceleration",
             [f"disturbance estimate on the {a} rate dynamics" for a in _AXES3]),  # fmt: skip
    *_vector("estimate_variance", 3, "output", "discrete", "AngularAccelerationVariance",
             [f"variance of the {a} estimate (GPR; zero otherwise)" for a in _AXES3]),  # fmt: skip
    *_vector("rate_command", 3, "output", "discrete", "AngularVelocity",
             [f"body-rate command of the attitude loop, {a}" for a in _AXES3]),  # fmt: skip
    *_vector("moment_command", 3, "output", "discrete", "Moment",
             [f"moment command of the rate loop, {a}" for a in _AXES3]),  # fmt: skip
    Variable("thrust_command", "output", "discrete", "Force", "collective force command (negative is up)"),
    Variable("status", "output", "discrete", None, "the C ABI status code of the last step (0 ok, 8 a measurement "
             "NaN or infinite, 9 the command, 11 beyond 85 deg, 14 rotor health refused; uamgpr.h)"),  # fmt: skip
)

#: (name, quantity, unit) of the type definitions.
_TYPES = (
    ("Time", "Time", "s"), ("Angle", "Angle", "rad"), ("AngularVelocity", "AngularVelocity", "rad/s"),
    ("Velocity", "Velocity", "m/s"), ("AngularAcceleration", "AngularAcceleration", "rad/s2"),
    ("AngularAccelerationVariance", "AngularAccelerationVariance", "rad2/s4"), ("Moment", "Moment", "N.m"),
    ("Force", "Force", "N"), ("Fraction", "Fraction", "1"),
)  # fmt: skip
#: Units and their SI base-unit exponents.
_UNITS: tuple[tuple[str, dict[str, int]], ...] = (
    ("s", {"s": 1}), ("rad", {"rad": 1}), ("rad/s", {"rad": 1, "s": -1}), ("m/s", {"m": 1, "s": -1}),
    ("rad/s2", {"rad": 1, "s": -2}), ("rad2/s4", {"rad": 2, "s": -4}), ("N.m", {"kg": 1, "m": 2, "s": -2}),
    ("N", {"kg": 1, "m": 1, "s": -2}), ("1", {}),
)  # fmt: skip
_UNIT_OF = {name: unit for name, _, unit in _TYPES}


def _linux64_library(path: Path, field: str) -> Path:
    """``path`` if it is an x86-64 ELF shared library exporting every fmi2 function."""
    try:
        data = path.read_bytes()
    except OSError as e:
        raise ParameterError(field, f"{os.fspath(path)!r}: cannot read the FMU binary: {e.strerror or e}") from None
    elf64 = len(data) >= 20 and data[:4] == b"\x7fELF" and data[4:5] == b"\x02"
    if not elf64 or struct.unpack_from("<H", data, 18)[0] != 62:
        raise ParameterError(field, f"{os.fspath(path)!r}: not an x86-64 Linux shared library (FMI 2.0's "
                             f"{_PLATFORM} platform)")  # fmt: skip
    missing = [f for f in _FMI2_FUNCTIONS if b"fmi2" + f.encode() + b"\0" not in data]
    if missing:
        raise ParameterError(field, f"{os.fspath(path)!r}: does not export fmi2{missing[0]}, so it is not the "
                             "uam-fmu library (cargo build --release -p uam-fmu)")  # fmt: skip
    return path


def find_binary(binary: str | os.PathLike[str] | None = None) -> Path:
    """The FMU's shared library: ``binary`` if given, else the file that the environment
    variable :data:`BINARY_ENV` names, else the one installed in the package
    (:data:`PACKAGED_BINARY`), else the source tree's ``target/release/libuam_fmu.so``
    (``$CARGO_TARGET_DIR/release`` when set). An explicit choice wins over an installed
    copy, which may be older. Refused with a :class:`ParameterError` that says how to
    build it when none is found, or when the file is not the x86-64 Linux uam-fmu
    library."""
    if binary is not None:
        return _linux64_library(path_argument("binary", binary), "binary")
    named = os.environ.get(BINARY_ENV)
    if named:
        return _linux64_library(Path(named), BINARY_ENV)
    target = Path(os.environ.get("CARGO_TARGET_DIR") or _SOURCE_ROOT / "target")
    candidates = [PACKAGED_BINARY]
    if (_SOURCE_ROOT / "crates" / "uam-fmu" / "Cargo.toml").is_file():
        candidates.append(target / "release" / "libuam_fmu.so")
    for path in candidates:
        if path.is_file():
            return _linux64_library(path, "binary")
    looked = ", ".join(map(str, candidates))
    raise ParameterError("binary", f"of the FMU not found (looked at {looked}; ${BINARY_ENV} is not set): build it "
                         f"with 'cargo build --release -p uam-fmu' in the source tree, or set {BINARY_ENV} to the "
                         "path of libuam_fmu.so")  # fmt: skip


def guid(config: bytes) -> str:
    """The FMU's GUID: the first 16 bytes of the configuration's closing SHA-256, as
    ``{8-4-4-4-12}`` lower-case hex (the library checks ``fmuGUID`` against it)."""
    h = config[-32:-16].hex()
    return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:]}" + "}"


def _f64(*values: float) -> bytes:
    return struct.pack(f"<{len(values)}d", *values)


def _u32(*values: int) -> bytes:
    return struct.pack(f"<{len(values)}I", *values)


def config_bytes(
    controller: str, *, dt: float, allocation: str, vehicle: Any, gains: Any, parts: Sequence[dict[str, Any]] = (),
    codes: Sequence[int] = (), with_variance: bool = True, actuator_time_constant: float = 0.0,
    observer_gain: Sequence[float] = (OBSERVER_GAIN,) * 3, indi_cutoff_hz: float = INDI_CUTOFF_HZ,
) -> bytes:  # fmt: skip
    """The configuration file (``crates/uam-fmu/src/resource.rs`` documents the layout):
    the values as given (checked by :func:`build_fmu`; ``parts`` as
    :func:`uamgpr.learn.integrity.core_parts` gives them)."""
    kind = CONTROLLERS.index(controller)
    v = vehicle_json(vehicle)
    out = [_MAGIC, _u32(FORMAT_VERSION, kind, _ALLOCATIONS.index(allocation)), _f64(dt)]
    out.append(_f64(v["mass"], *v["inertia"], *v["arm"], v["actuator_time_constant"], v["thrust_max"],
                    v["coaxial_efficiency"], v["torque_coefficient"], v["gravity"]))  # fmt: skip
    out.append(_f64(*gains.tau_outer, *gains.tau_inner))
    if controller == "gpr":
        out += [_u32(len(codes), *codes, 1 if with_variance else 0), _f64(actuator_time_constant)]
        for p in parts:
            out.append(_u32(p["n"], p["dim"], 1 if p["kernel"] == "ard" else 0))
            out.append(_f64(*(x for row in p["inputs"] for x in row), *p["cholesky_factor"], *p["alpha"],
                            *p["length_scales"], *p["input_offset"], *p["input_scale"], p["signal_variance"],
                            p["noise_variance"], p["jitter"], p["output_offset"], p["output_scale"]))  # fmt: skip
        out.append(bytes.fromhex(data_hash(parts, codes)))
    elif controller == "observer":
        out.append(_f64(*observer_gain))
    else:
        out.append(_f64(indi_cutoff_hz))
    body = b"".join(out)
    return body + hashlib.sha256(body).digest()


def _number(x: float) -> str:
    """Shortest round-trip decimal (exact as a double)."""
    return repr(float(x))


def model_description(
    config: bytes, *, dt: float, model_identifier: str = MODEL_IDENTIFIER, description: str = ""
) -> str:
    """The modelDescription.xml of an FMU of ``config`` (module docs)."""
    from .. import __version__

    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model_identifier, "guid": guid(config),
        "description": description or "uamgpr: GP-compensated attitude autopilot of an octa-rotor air taxi",
        "generationTool": f"uamgpr {__version__}", "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })  # fmt: skip
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "false", "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "false", "canSerializeFMUstate": "false", "providesDirectionalDerivative": "false",
    })  # fmt: skip
    units = ET.SubElement(root, "UnitDefinitions")
    for name, exponents in _UNITS:
        unit = ET.SubElement(units, "Unit", {"name": name})
        ET.SubElement(unit, "BaseUnit", {k: str(e) for k, e in exponents.items()})
    types = ET.SubElement(root, "TypeDefinitions")
    for name, quantity, unit_name in _TYPES:
        simple = ET.SubElement(types, "SimpleType", {"name": name})
        ET.SubElement(simple, "Real", {"quantity": quantity, "unit": unit_name})
    categories = ET.SubElement(root, "LogCategories")
    for name, what in (("logStatusError", "calls refused with fmi2Error (always logged)"),
                       ("logStatusDiscard", "steps discarded for a bad input value (always logged)"),
                       ("logEvents", "initialisation and rotor-health changes (debug logging)")):  # fmt: skip
        ET.SubElement(categories, "Category", {"name": name, "description": what})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stepSize": _number(dt)})
    variables = ET.SubElement(root, "ModelVariables")
    for vr, v in enumerate(VARIABLES):
        attrs = {"name": v.name, "valueReference": str(vr), "description": v.description,
                 "causality": v.causality, "variability": v.variability}  # fmt: skip
        attrs["initial"] = "calculated" if v.causality == "output" else "exact"
        element = ET.SubElement(variables, "ScalarVariable", attrs)
        if v.declared_type is None:
            ET.SubElement(element, "Integer")
            continue
        real_attrs = {"declaredType": v.declared_type, "unit": _UNIT_OF[v.declared_type]}
        if v.bounded:
            real_attrs.update(min="0.0", max="1.0")
        start = dt if v.name == "dt" else v.start
        if start is not None:
            real_attrs["start"] = _number(start)
        ET.SubElement(element, "Real", real_attrs)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    initial = ET.SubElement(structure, "InitialUnknowns")
    for vr, v in enumerate(VARIABLES):
        if v.causality == "output":
            # No direct feedthrough: an output changes only in fmi2DoStep.
            for parent in (outputs, initial):
                ET.SubElement(parent, "Unknown", {"index": str(vr + 1), "dependencies": ""})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _documentation(controller: str, dt: float, model_identifier: str) -> str:
    rows = "\n".join(
        f"<tr><td><code>{html.escape(v.name)}</code></td><td>{v.causality}</td>"
        f"<td>{_UNIT_OF.get(v.declared_type or '', '')}</td><td>{html.escape(v.description)}</td></tr>"
        for v in VARIABLES
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{model_identifier}</title></head>
<body>
<h1>{model_identifier}: uamgpr's attitude autopilot ({controller})</h1>
<p>The GP-compensated two-loop attitude autopilot of a 320 kg octa-rotor air taxi, as an FMI 2.0
co-simulation FMU (made by <code>uamgpr fmu</code>). One control step per communication step of
exactly <code>dt</code> = {_number(dt)} s: <code>fmi2DoStep(t, dt)</code> reads the inputs set at t and
leaves the commands of that step as outputs, read by the master at t + dt. A bad input value
(NaN, a refused rotor health) gives fmi2Discard with the safe output (the last valid throttles);
a step size other than <code>dt</code> gives fmi2Error; both are explained through the logger.</p>
<table border="1"><tr><th>variable</th><th>causality</th><th>unit</th><th>meaning</th></tr>
{rows}
</table>
<p>More: docs/fmu.md of the uamgpr sources.</p>
</body></html>
"""


def _stored(zf: zipfile.ZipFile, name: str, data: bytes, mode: int = 0o644) -> None:
    """``data`` as ``name``, with a fixed date (the same inputs give the same file)."""
    info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = (0o100000 | mode) << 16
    zf.writestr(info, data)


def build_fmu(
    out: str | os.PathLike[str], models: Sequence[Any] | None = None, *, controller: str | None = None,
    dt: float = 1e-3, allocation: str = "saturation_aware", with_variance: bool = True,
    actuator_time_constant: float = 0.0, vehicle: Any = None, gains: Any = None,
    observer_gain: Sequence[float] | None = None, indi_cutoff_hz: float | None = None,
    model_identifier: str = MODEL_IDENTIFIER, binary: str | os.PathLike[str] | None = None,
) -> Path:  # fmt: skip
    """Write an FMI 2.0 co-simulation FMU of the autopilot to ``out`` (a ``.fmu`` path,
    written atomically) and return its path.

    ``models``: three model files or fitted :class:`uamgpr.GaussianProcess` models (p, q,
    r; format version 3) for ``controller="gpr"`` (the default with models), whose
    training context gives the features, vehicle and gains (``with_variance`` and
    ``actuator_time_constant`` as for ``uamgpr export``). Without models,
    ``controller="observer"`` (gain ``observer_gain`` per axis, default L = 10/s) or
    ``"indi"`` (cutoff ``indi_cutoff_hz``, default 50 Hz), for ``vehicle`` and ``gains``
    (default the paper's). ``dt``: the control period (s), the FMU's step.
    ``allocation``: ``"saturation_aware"`` or ``"pseudo_inverse"``. ``binary``: the
    shared library to package (default :func:`find_binary`'s). Every value is checked
    before anything is written (:class:`ParameterError` naming the field), by the same
    core that the FMU's library runs."""
    from .. import AutopilotGains, VehicleParams

    if controller is None:
        if models is None:
            raise ParameterError("models", "are needed for controller 'gpr' (three model files, p, q, r); "
                                 "or give controller='observer' or 'indi', which fly no models")  # fmt: skip
        controller = "gpr"
    controller = choice("controller", controller, CONTROLLERS)
    dt = real("dt", dt, minimum=0.0, strict=True)
    allocation = choice("allocation", allocation, _ALLOCATIONS)
    if not isinstance(model_identifier, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", model_identifier):
        raise ParameterError(
            "model_identifier", f"must be a C identifier (letters, digits, _), got {model_identifier!r}"
        )
    target = check_output_file(out, "out")
    if target.suffix != ".fmu":
        raise ParameterError("out", f"{os.fspath(out)!r}: an FMU's file name ends in .fmu")
    library = find_binary(binary)
    # Checked for every controller (it applies to the GPR's features only): a bad value is
    # an error, never silently dropped.
    actuator_time_constant = real("actuator_time_constant", actuator_time_constant, minimum=0.0)
    if controller == "gpr":
        if models is None:
            raise ParameterError("models", "controller 'gpr' needs three models (p, q, r)")
        for name, value in (("vehicle", vehicle), ("gains", gains), ("observer_gain", observer_gain),
                            ("indi_cutoff_hz", indi_cutoff_hz)):  # fmt: skip
            if value is not None:
                raise ParameterError(name, "does not apply to controller 'gpr': the models' training context "
                                     "gives the vehicle and gains")  # fmt: skip
        named = _loaded(models)
        context = _common_context(named)
        parts = [core_parts(m) for _, m in named]
        for (name, _), p in zip(named, parts):
            if p["n"] > MAX_POINTS or p["dim"] > MAX_INPUTS:
                raise ParameterError(name, f"has {p['n']} points of {p['dim']} inputs; the FMU's C ABI holds at "
                                     f"most {MAX_POINTS} points of {MAX_INPUTS} inputs")  # fmt: skip
        vehicle, gains = context.vehicle, context.gains
        config = config_bytes(
            "gpr", dt=dt, allocation=allocation, vehicle=vehicle, gains=gains, parts=parts,
            codes=context.feature_codes, with_variance=flag("with_variance", with_variance),
            actuator_time_constant=actuator_time_constant,
        )  # fmt: skip
        _core.Autopilot(vehicle, gains, allocation=allocation)
    else:
        if models is not None:
            raise ParameterError("models", f"controller {controller!r} flies no models: give none")
        vehicle = VehicleParams() if vehicle is None else vehicle
        gains = AutopilotGains() if gains is None else gains
        if not isinstance(vehicle, VehicleParams):
            raise ParameterError("vehicle", f"must be a uamgpr.VehicleParams, got {type(vehicle).__name__}")
        if not isinstance(gains, AutopilotGains):
            raise ParameterError("gains", f"must be a uamgpr.AutopilotGains, got {type(gains).__name__}")
        gain = reals3("observer_gain", (OBSERVER_GAIN,) * 3 if observer_gain is None else observer_gain)
        cutoff = real("indi_cutoff_hz", INDI_CUTOFF_HZ if indi_cutoff_hz is None else indi_cutoff_hz)
        # The core checks what the FMU's library will build (vehicle, gains, estimator).
        _core.Autopilot(vehicle, gains, allocation=allocation)
        if controller == "observer":
            try:
                _core.Estimator.observer(vehicle, gain)
            except ParameterError as refused:  # the core names its own argument, gain[k]
                raise ParameterError(f"observer_{refused.field}", refused.problem) from None
        else:
            _core.Estimator.indi(vehicle, dt, cutoff)
        config = config_bytes(controller, dt=dt, allocation=allocation, vehicle=vehicle, gains=gains,
                              observer_gain=gain, indi_cutoff_hz=cutoff)  # fmt: skip
    what = f"uamgpr attitude autopilot, {controller} compensation, step {dt:g} s"
    xml = model_description(config, dt=dt, model_identifier=model_identifier, description=what)
    binary_data = library.read_bytes()
    docs = _documentation(controller, dt, model_identifier)

    def write(f: IO[bytes]) -> None:
        with zipfile.ZipFile(f, "w") as zf:
            _stored(zf, "modelDescription.xml", xml.encode())
            _stored(zf, f"binaries/{_PLATFORM}/{model_identifier}.so", binary_data, 0o755)
            _stored(zf, f"resources/{RESOURCE_FILE}", config)
            _stored(zf, "documentation/index.html", docs.encode())

    return atomic_write(target, write, "out")

