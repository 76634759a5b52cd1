"""Scenarios: a :class:`Scenario` is configuration only: the vehicle the autopilot
believes in, what differs in the real plant (inertia error, centre-of-gravity offset,
aerodynamics), the flight conditions (a constant rate disturbance, wind, gusts,
turbulence, sensor errors; :mod:`uamgpr.sim.conditions`), events in mid-flight (rotor
faults, payload changes, disturbance changes), gains, allocation, the step commands,
duration and rate. :func:`uamgpr.simulate` flies it. A scenario is fully described by a
TOML file (:meth:`Scenario.to_toml`, :meth:`Scenario.from_toml`); this module also reads
and writes that document (:func:`scenario_from_dict`, :func:`line_of` for the lines a
message names).

Units: SI, angles in radians, disturbances in rad/s²; rotors numbered 1 … 8.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from .. import _core
from .._core import AutopilotGains, VehicleParams
from .._io import atomic_write, parse_toml, toml_source
from ..errors import ParameterError
from ..validation import check_type, finite, items, vec3, whole
from ..validation import rotor as rotor_number
from .conditions import (
    EVENT_KINDS,
    Disturbance,
    DisturbanceChange,
    Event,
    Gust,
    PayloadChange,
    RotorAero,
    RotorFault,
    Sensors,
    StepCommand,
    Turbulence,
    Wind,
)
from .vehicle import VEHICLE_FIELDS, gains_json, vehicle_json

__all__ = ["Scenario", "line_of", "scenario_from_dict"]

Vec3 = tuple[float, float, float]


def _set(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class Scenario:
    """A closed-loop flight to simulate (see the module docs). ``cg_offset`` is where the
    plant's centre of gravity is, from the geometric centre (body FRD, m); the autopilot
    assumes the geometric centre. ``aero`` is required for wind, gusts and turbulence to
    act (they act through it). ``events`` must be in time order. ``failed_rotors``:
    rotor numbers 1..8 failed from the start, known to the allocator.
    ``disturbance`` is the model mismatch (:class:`~uamgpr.sim.conditions.Disturbance`:
    constant d and inertia error), not the core's exogenous disturbance."""

    name: str = "custom"
    description: str = ""
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    gains: AutopilotGains = field(default_factory=AutopilotGains)
    steps: tuple[StepCommand, ...] = ()
    disturbance: Disturbance = field(default_factory=Disturbance)
    duration: float = 10.0
    rate_hz: float = 1000.0
    substeps: int = 1
    allocation: str = "saturation_aware"
    failed_rotors: tuple[int, ...] = ()
    cg_offset: Vec3 = (0.0, 0.0, 0.0)
    aero: RotorAero | None = None
    wind: Wind | None = None
    gusts: tuple[Gust, ...] = ()
    turbulence: Turbulence | None = None
    sensors: Sensors | None = None
    events: tuple[Event, ...] = ()

    def __post_init__(self) -> None:
        check_type("name", self.name, str)
        check_type("description", self.description, str)
        check_type("vehicle", self.vehicle, VehicleParams)
        check_type("gains", self.gains, AutopilotGains)
        check_type("disturbance", self.disturbance, Disturbance)
        steps = items("steps", self.steps, "StepCommand")
        for k, st in enumerate(steps):
            check_type(f"steps[{k}]", st, StepCommand)
        times = [st.time for st in steps]
        if times != sorted(times):
            raise ParameterError("steps", "must be sorted by time")
        _set(self, "steps", steps)
        _set(self, "duration", finite("duration", self.duration, low=0.0, strict_low=True))
        _set(self, "rate_hz", finite("rate_hz", self.rate_hz, low=0.0, strict_low=True))
        _set(self, "substeps", whole("substeps", self.substeps, 1, 10_000))
        if self.allocation not in ("saturation_aware", "pseudo_inverse"):
            raise ParameterError("allocation", f"must be 'saturation_aware' or 'pseudo_inverse', got {self.allocation!r}")
        rotors = items("failed_rotors", self.failed_rotors, "rotor numbers 1..8")
        failed = tuple(rotor_number(f"failed_rotors[{k}]", r) for k, r in enumerate(rotors))
        _set(self, "failed_rotors", failed)
        _set(self, "cg_offset", vec3("cg_offset", self.cg_offset))
        for name, cls in (("aero", RotorAero), ("wind", Wind), ("turbulence", Turbulence), ("sensors", Sensors)):
            if getattr(self, name) is not None:
                check_type(name, getattr(self, name), cls)
        gusts = items("gusts", self.gusts, "Gust")
        for k, g in enumerate(gusts):
            check_type(f"gusts[{k}]", g, Gust)
        if len(gusts) > _core.MAX_GUSTS:
            raise ParameterError("gusts", f"holds {len(gusts)} gusts; at most {_core.MAX_GUSTS}")
        _set(self, "gusts", gusts)
        events = items("events", self.events, "RotorFault, PayloadChange or DisturbanceChange")
        for k, e in enumerate(events):
            check_type(f"events[{k}]", e, (RotorFault, PayloadChange, DisturbanceChange))
        etimes = [e.time for e in events]
        if etimes != sorted(etimes):
            raise ParameterError("events", "must be sorted by time")
        _set(self, "events", events)
        has_wind = self.wind is not None or self.gusts or self.turbulence is not None or any(
            isinstance(e, DisturbanceChange) and e.wind is not None for e in events
        )
        if has_wind and self.aero is None:
            raise ParameterError(
                "aero",
                "is needed: wind, gusts and turbulence act on the vehicle only through its aerodynamics; "
                "pass aero=RotorAero() (the documented defaults)",
            )
        try:
            self.plant
        except ParameterError:
            raise ParameterError("disturbance.inertia_error", "makes the plant's inertia overflow") from None

    @property
    def plant(self) -> VehicleParams:
        """The real plant: the model with the inertia error applied."""
        e = self.disturbance.inertia_error
        if isinstance(e, tuple):
            v = self.vehicle
            inertia = tuple(i * (1.0 + x) for i, x in zip(v.inertia, e))
            return VehicleParams(**{**{f: getattr(v, f) for f in VEHICLE_FIELDS}, "inertia": inertia})
        return self.vehicle.with_inertia_scaled(1.0 + e)

    def autopilot(self) -> _core.Autopilot:
        """The autopilot this scenario flies."""
        return _core.Autopilot(
            self.vehicle, self.gains, allocation=self.allocation, failed_rotors=list(self.failed_rotors)
        )

    def disturbance_free(self) -> Scenario:
        """The same commands flown by the model's own vehicle with nothing disturbing it:
        no disturbance or model error, no wind, gusts or turbulence (and no rotor or body
        aerodynamics, which only they would excite), no CG offset, no event (payload
        change, fault, disturbance change), all rotors working, perfect sensors. The
        reference flight of ``rmse_vs_disturbance_free_deg`` (the ``nominal`` controller)."""
        return self.with_(
            disturbance=Disturbance.none(), aero=None, wind=None, gusts=(), turbulence=None, sensors=None,
            cg_offset=(0.0, 0.0, 0.0), events=(), failed_rotors=(),
        )  # fmt: skip

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (``dataclasses.replace``)."""
        return replace(self, **changes)

    # ------------------------------------------------------------------ TOML

    def to_dict(self) -> dict[str, Any]:
        """The scenario as plain data (the TOML document): every field, None omitted."""
        return _scenario_to_dict(self)

    def to_toml(self) -> str:
        """The scenario as a TOML document that :meth:`from_toml` reads back equal."""
        import tomli_w

        return tomli_w.dumps(self.to_dict())

    def save_toml(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`to_toml` to ``path``, atomically."""
        data = self.to_toml().encode()

        def write(f: Any) -> None:
            f.write(data)

        return atomic_write(path, write)

    @classmethod
    def from_toml(cls, source: str | os.PathLike[str]) -> Scenario:
        """A scenario from a TOML file path or a TOML string. Unknown keys, wrong types
        and invalid values raise :class:`ParameterError` naming the TOML key and line."""
        text, origin, _ = toml_source(source, "scenario", 16 * 2**20)
        return scenario_from_dict(parse_toml(text, origin), text, origin)


def _scenario_to_dict(sc: Scenario) -> dict[str, Any]:
    d: dict[str, Any] = {
        "name": sc.name, "description": sc.description, "duration": sc.duration, "rate_hz": sc.rate_hz,
        "substeps": sc.substeps, "allocation": sc.allocation, "failed_rotors": list(sc.failed_rotors),
        "cg_offset": list(sc.cg_offset),
        "vehicle": vehicle_json(sc.vehicle), "gains": gains_json(sc.gains),
        "disturbance": {"rate": list(sc.disturbance.rate), "inertia_error": _listed(sc.disturbance.inertia_error)},
        "steps": [{"time": s.time, "roll": s.roll, "pitch": s.pitch, "yaw": s.yaw} for s in sc.steps],
    }  # fmt: skip
    if sc.aero is not None:
        d["aero"] = _plain(sc.aero)
    if sc.wind is not None:
        d["wind"] = _plain(sc.wind)
    if sc.gusts:
        d["gusts"] = [_plain(g) for g in sc.gusts]
    if sc.turbulence is not None:
        d["turbulence"] = _plain(sc.turbulence)
    if sc.sensors is not None:
        d["sensors"] = _plain(sc.sensors)
    if sc.events:
        kinds = {v: k for k, v in EVENT_KINDS.items()}
        d["events"] = [{"kind": kinds[type(e)], **_plain(e)} for e in sc.events]
    return d


def _listed(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _plain(obj: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in fields(obj):
        if not f.init:  # the native configuration, not a key
            continue
        v = getattr(obj, f.name)
        if v is None:
            continue
        if isinstance(v, Wind):
            v = _plain(v)
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out


def line_of(text: str, path: Sequence[str | int]) -> int | None:
    """The 1-based line of the TOML key at ``path`` (table names, array indices, key): in
    the table's ``[t]`` or ``[[t]]`` section, else on the line of an inline ``t = ...``;
    the section's or the inline line when the key itself is not found; None when the
    table is not in the text."""
    lines = text.splitlines()
    keys = [p for p in path if isinstance(p, str)]
    index = next((p for p in path if isinstance(p, int)), None)
    if not keys:
        return None

    def assigns(line: str, key: str) -> bool:
        stripped = line.strip()
        return stripped.startswith(f"{key} ") or stripped.startswith(f"{key}=")

    top_end = next((i for i, ln in enumerate(lines) if ln.strip().startswith("[")), len(lines))
    table = keys[0]
    headers = [i for i, ln in enumerate(lines) if ln.strip() in (f"[{table}]", f"[[{table}]]")]
    if headers:
        start = headers[index if index is not None and index < len(headers) else 0]
        if len(keys) > 1:
            for i in range(start + 1, len(lines)):
                if lines[i].strip().startswith("["):
                    break
                if assigns(lines[i], keys[-1]):
                    return i + 1
        return start + 1
    for i in range(top_end):
        if assigns(lines[i], table):
            # An inline array of tables written one element per line (as to_toml does).
            if index is not None and lines[i].rstrip().endswith("[") and i + 1 + index < len(lines):
                return i + 2 + index
            return i + 1
    return None


def scenario_from_dict(doc: dict[str, Any], text: str = "", origin: str = "<dict>") -> Scenario:
    def where(path: Sequence[str | int], component: str = "") -> str:
        dotted = ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in path).replace(".[", "[") + component
        line = line_of(text, path) if text else None
        return f"{dotted} ({origin}, line {line})" if line else f"{dotted} ({origin})"

    def table(value: Any, path: list[str | int], allowed: Iterable[str]) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise ParameterError(where(path), f"must be a table, got {type(value).__name__}")
        unknown = sorted(set(value) - set(allowed))
        if unknown:
            raise ParameterError(where([*path, unknown[0]]), f"is not a known key; known keys: {', '.join(sorted(allowed))}")
        return value

    def build(path: list[str | int], make: Any, **kwargs: Any) -> Any:
        try:
            return make(**kwargs)
        except ParameterError as e:
            # The core names the field under the condition's path (``gust.length[1]``):
            # the same key, with its component, in the file's terms and with its line.
            last = e.field.split(".")[-1]
            key, bracket, index = last.partition("[")
            if key in kwargs:
                raise ParameterError(where([*path, key], bracket + index), e.problem) from None
            raise ParameterError(where(path), e.problem) from None
        except TypeError as e:
            raise ParameterError(where(path), f"is incomplete or has a wrong type: {e}") from None

    top = table(doc, [], [f.name for f in fields(Scenario)])
    kw: dict[str, Any] = {}
    for key in ("name", "description", "duration", "rate_hz", "substeps", "allocation"):
        if key in top:
            kw[key] = top[key]
    for key in ("failed_rotors", "cg_offset"):
        if key in top:
            if not isinstance(top[key], list):
                raise ParameterError(where([key]), "must be an array")
            kw[key] = tuple(top[key])
    if "vehicle" in top:
        v = table(top["vehicle"], ["vehicle"], VEHICLE_FIELDS)
        kw["vehicle"] = build(["vehicle"], VehicleParams, **v)
    if "gains" in top:
        g = table(top["gains"], ["gains"], ("tau_outer", "tau_inner"))
        kw["gains"] = build(["gains"], AutopilotGains, **g)
    if "disturbance" in top:
        d = table(top["disturbance"], ["disturbance"], ("rate", "inertia_error"))
        kw["disturbance"] = build(["disturbance"], Disturbance, **{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})
    if "steps" in top:
        if not isinstance(top["steps"], list):
            raise ParameterError(where(["steps"]), "must be an array of tables [[steps]]")
        kw["steps"] = tuple(
            build(["steps", k], StepCommand, **table(st, ["steps", k], ("time", "roll", "pitch", "yaw")))
            for k, st in enumerate(top["steps"])
        )

    def model(key: str, cls: type, value: Any, path: list[str | int]) -> Any:
        t = table(value, path, [f.name for f in fields(cls) if f.init])
        args = {k: (tuple(v) if isinstance(v, list) else v) for k, v in t.items()}
        if cls is DisturbanceChange and "wind" in args:
            args["wind"] = model("wind", Wind, t["wind"], [*path, "wind"])
        return build(path, cls, **args)

    for key, cls in (("aero", RotorAero), ("wind", Wind), ("turbulence", Turbulence), ("sensors", Sensors)):
        if key in top:
            kw[key] = model(key, cls, top[key], [key])
    if "gusts" in top:
        if not isinstance(top["gusts"], list):
            raise ParameterError(where(["gusts"]), "must be an array of tables [[gusts]]")
        kw["gusts"] = tuple(model("gusts", Gust, g, ["gusts", k]) for k, g in enumerate(top["gusts"]))
    if "events" in top:
        if not isinstance(top["events"], list):
            raise ParameterError(where(["events"]), "must be an array of tables [[events]]")
        events = []
        for k, e in enumerate(top["events"]):
            if not isinstance(e, dict) or not isinstance(e.get("kind"), str) or e["kind"] not in EVENT_KINDS:
                raise ParameterError(where(["events", k, "kind"]), f"must be one of {', '.join(EVENT_KINDS)}")
            rest = {a: b for a, b in e.items() if a != "kind"}
            events.append(model("events", EVENT_KINDS[e["kind"]], rest, ["events", k]))
        kw["events"] = tuple(events)
    try:
        return Scenario(**kw)
    except ParameterError as e:
        root = e.field.split(".")[0].split("[")[0]
        raise ParameterError(where([root]), e.problem) from None

