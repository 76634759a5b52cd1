"""Hostile-input probe of uamgpr's public surfaces.

Run: ``python benches/hostile_probe.py --cases 5000 --seed 0 --jobs 2``

(Long because it is one catalogue: every surface's generator of hostile inputs and its
expectations, side by side so that a reader compares what each surface is asked; it is
a benchmark script, imported by nothing.)

What it does
------------
Each *surface* (``SURFACES``) is a function ``case(rng) -> (description, source)``: it
draws one hostile call (a wrong type, NaN/±inf, 0 or a negative, 1e308, 10**400, a huge
duration, a wrong shape, an empty array, float32/int/non-contiguous arrays, a corrupted
file, a bad command-line flag or path, ...) and writes it as a small self-contained
Python snippet that imports uamgpr, makes the call (and one use of what it returned, so
that garbage shows) and leaves what to inspect in ``result``. The snippet also sets
``TARGETS`` (the names a good error message should mention: the argument, the field, the
TOML key, the flag, the file) and ``EXPECT`` (``"error"``: the input is invalid and must
be refused; ``"ok"``: a valid variant that should be accepted; ``"either"``: valid but
absurd or arguable, judged only by what comes back).

Every snippet runs in its own ``python`` subprocess (``--jobs`` at once, timeout
``--timeout`` s, address space limited to ``--memory-gb``), in its own scratch
directory, through ``CHILD_HARNESS``, which runs it and prints one JSON outcome line
(exception type, message, ``__notes__``, ``.field``, the file of the innermost traceback
frame, or: the path of the first non-finite number in ``result``).

Classification (``classify``), in this order:

* **hang**: the subprocess did not finish within the timeout;
* **abort**: a Rust panic (``panicked at``, ``PanicException``), a memory allocation
  failure (``memory allocation of``, ``MemoryError``) or a fatal runtime error;
* **crash**: killed by a signal, or exited without an outcome line (a non-Python exit);
* **silent_garbage**: no exception, but a NaN/inf in ``result`` or, with
  ``EXPECT == "error"``, an invalid input accepted (a CLI command that exits 0, or
  starts its expensive work, on an invalid argument); or the C ABI breaking its
  documented contract (``ContractViolation``: a status, a safe output or a state that is
  not what the header says, ``s_c_abi``);
* **unclear**: an exception (or a non-zero CLI exit) whose message does not name the
  offending input: for :class:`uamgpr.ParameterError` neither ``.field`` nor the message
  names a target; for any other exception no target in the message or ``__notes__``; a
  non-uamgpr exception raised from inside numpy, json, tomllib, bokeh, matplotlib, ...
  (the innermost frame's file); "internal error" in the message; a traceback printed by
  the CLI;
* **clear**: otherwise (a named refusal, or a valid input accepted with finite results).
  A refusal of an ``EXPECT == "ok"`` input is still clear/unclear by its message and is
  also listed as ``refused_valid``.

Outputs: ``--results`` (JSON lines: every snippet and its outcome) and ``--report``
(Markdown: counts per class and surface, every crash/hang/abort/silent-garbage case and
representative unclear ones with their snippets). Replay one snippet with
``python benches/hostile_probe.py --replay FILE.py``.

Safety: outputs go to scratch directories under ``--workdir``; the "character device as
output" case uses a copy of /dev/null made with ``mknod`` in the fixtures directory (the
probe may run as root, and the real /dev/null must never be a rename target); the real
/dev/null is only used as an input.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from collections import Counter, defaultdict
from pathlib import Path

HERE = Path(__file__).resolve()
DEFAULT_WORKDIR = "/tmp/hostile_probe"
FIX = f"{DEFAULT_WORKDIR}/fixtures"  # rewritten by --workdir (module global)

# ============================================================================ child harness

CHILD_HARNESS = r'''
import sys, os, json, math, traceback, resource, dataclasses
limit = int(sys.argv[1])
if limit > 0:
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
src = sys.stdin.read()
g = {"__name__": "__snippet__"}
MARK = "@@OUTCOME@@ "

def _nonfinite(obj, path="result", depth=0, seen=None, budget=[20000]):
    import numpy as np
    if seen is None:
        seen = set()
    budget[0] -= 1
    if budget[0] < 0 or depth > 6 or obj is None or isinstance(obj, (bool, str, bytes, int, np.bool_, np.integer)):
        return None
    if isinstance(obj, (float, np.floating)):
        return None if math.isfinite(obj) else f"{path} = {obj!r}"
    if isinstance(obj, (complex, np.complexfloating)):
        return None if (math.isfinite(obj.real) and math.isfinite(obj.imag)) else f"{path} = {obj!r}"
    if id(obj) in seen:
        return None
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fc":
            bad = ~np.isfinite(obj)
            if bad.any():
                idx = tuple(int(i) for i in np.argwhere(bad)[0])
                return f"{path}{list(idx)} = {obj[idx]!r} ({int(bad.sum())} of {obj.size} non-finite)"
            return None
        if obj.dtype == object:
            for i, v in enumerate(obj.ravel()[:1000]):
                r = _nonfinite(v, f"{path}.flat[{i}]", depth + 1, seen)
                if r:
                    return r
        return None
    if isinstance(obj, dict):
        for k, v in list(obj.items())[:2000]:
            r = _nonfinite(v, f"{path}[{k!r}]", depth + 1, seen)
            if r:
                return r
        return None
    if isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj[:5000]):
            r = _nonfinite(v, f"{path}[{i}]", depth + 1, seen)
            if r:
                return r
        return None
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            if f.name.startswith("_"):
                continue
            r = _nonfinite(getattr(obj, f.name, None), f"{path}.{f.name}", depth + 1, seen)
            if r:
                return r
        return None
    mod = type(obj).__module__ or ""
    if mod.startswith("uamgpr"):
        for name in dir(type(obj)):
            if name.startswith("_"):
                continue
            attr = getattr(type(obj), name, None)
            if callable(attr) and not isinstance(attr, property):
                continue
            try:
                v = getattr(obj, name)
            except Exception:
                continue
            if callable(v):
                continue
            r = _nonfinite(v, f"{path}.{name}", depth + 1, seen)
            if r:
                return r
    return None

out = {}
try:
    exec(compile(src, "<snippet>", "exec"), g)
    out["raised"] = False
    res = g.get("result")
    try:
        out["nonfinite"] = _nonfinite(res)
    except Exception as e:
        out["nonfinite"] = None
        out["inspect_error"] = f"{type(e).__name__}: {e}"[:300]
    if g.get("CLI"):
        out["cli"] = {k: (v[-4000:] if isinstance(v, str) else v) for k, v in dict(res).items()}
    try:
        out["result_repr"] = repr(res)[:300]
    except Exception as e:
        out["result_repr"] = f"<repr failed: {type(e).__name__}>"
except BaseException as e:
    out["raised"] = True
    t = type(e)
    out["type"] = f"{t.__module__}.{t.__qualname__}"
    out["mro"] = [f"{c.__module__}.{c.__qualname__}" for c in t.__mro__]
    try:
        out["message"] = str(e)[:3000]
    except Exception as e2:
        out["message"] = f"<str failed: {type(e2).__name__}>"
    out["notes"] = [str(n)[:500] for n in (getattr(e, "__notes__", None) or [])]
    fld = getattr(e, "field", None)
    out["field"] = fld if isinstance(fld, str) else (None if fld is None else repr(fld))
    if isinstance(e, SystemExit):
        out["exit_code"] = e.code if isinstance(e.code, (int, type(None))) else str(e.code)
    tb = traceback.extract_tb(e.__traceback__)
    out["frames"] = [f"{fr.filename}:{fr.lineno}" for fr in tb][-8:]
    out["innermost"] = tb[-1].filename if tb else None
    out["traceback_tail"] = "".join(traceback.format_exception(e)[-3:])[-1500:]
sys.stdout.flush()
print(MARK + json.dumps(out, default=repr), flush=True)
'''

HEADER = "import math, numpy as np, uamgpr\n"

# ============================================================================ value pools


def _fmt(v: float) -> str:
    return repr(float(v)) if isinstance(v, float) else repr(v)


TYPE_BAD = [
    ("'1.5'", "str"), ("b'1'", "bytes"), ("True", "bool"), ("False", "bool"), ("{}", "dict"),
    ("object()", "object"), ("[1.0]", "list of 1"), ("(1.0, 2.0)", "tuple"), ("1+2j", "complex"),
    ("'nan'", "str nan"), ("np.array([1.0, 2.0])", "array of 2"), ("set()", "set"), ("print", "function"),
    ("...", "Ellipsis"), ("np.datetime64('2020-01-01')", "datetime64"), ("np.bool_(True)", "np.bool_"),
    ("np.array([[1.0]])", "2-D array"), ("type", "a class"),
]
NONFINITE = [("float('nan')", "nan"), ("float('inf')", "inf"), ("-float('inf')", "-inf"), ("np.float64('nan')", "np.nan"),
             ("np.float32('inf')", "np.float32 inf"), ("np.array(np.nan)", "0-d nan array"), ("-float('nan')", "-nan")]
OVERFLOW = [("10**400", "10**400"), ("-10**400", "-10**400")]
BOUNDARY = [0, 0.0, -0.0, -1, -1.0, -1e-12, 1e308, -1e308, 5e-324, 1e-300, 2**64, 2**63, 1.7976931348623157e308, 1e12,
            -1e12, 1e6, 0.5, 1.5, 2.0, 100.0, 1e-6, 3]


def tag_number(kind: str, v: float, lo: float | None = None, hi: float | None = None) -> str:
    """'ok', 'either' or 'error' for a finite number v in a field of this kind."""
    huge = abs(v) >= 1e100
    tiny = 0 < abs(v) < 1e-100
    if kind == "pos":
        return "error" if v <= 0 else ("either" if huge or tiny else "ok")
    if kind == "nonneg":
        return "error" if v < 0 else ("either" if huge or tiny else "ok")
    if kind == "real":
        return "either" if huge or tiny else "ok"
    if kind == "frac":  # (0, 1]; > 1 arguable
        return "error" if v <= 0 else ("ok" if v <= 1 else "either")
    if kind == "unit":  # [0, 1]
        return "ok" if 0 <= v <= 1 else "error"
    if kind == "range":
        assert lo is not None and hi is not None
        return "ok" if lo <= v <= hi else "error"
    if kind == "time":  # an event time: negative (before the flight) or huge is arguable
        return "either" if v < 0 or huge or tiny else "ok"
    if kind == "loose":  # anything finite is arguable
        return "either"
    raise ValueError(kind)


def num_value(rng: random.Random, kind: str, nominal: float, optional: bool = False, lo=None, hi=None) -> tuple[str, str, str]:
    """(expression, expect, label) of one hostile scalar for a real-valued field."""
    r = rng.random()
    if r < 0.22:
        e, lab = rng.choice(TYPE_BAD)
        return e, "error", lab
    if r < 0.37:
        e, lab = rng.choice(NONFINITE)
        return e, "error", lab
    if r < 0.42:
        e, lab = rng.choice(OVERFLOW)
        return e, "error", lab
    if r < 0.47:
        return "None", ("ok" if optional else "error"), "None"
    if r < 0.80:
        v = rng.choice(BOUNDARY)
        return _fmt(v), tag_number(kind, float(v), lo, hi), f"{v!r}"
    # valid variants
    forms = [(f"np.float32({nominal!r})", "np.float32"), (f"np.float64({nominal!r})", "np.float64"), (repr(nominal), "nominal"),
             (f"np.array({nominal!r})", "0-d array"), (f"__import__('fractions').Fraction({nominal!r})", "Fraction"),
             (f"__import__('decimal').Decimal({str(nominal)!r})", "Decimal")]
    if float(nominal).is_integer():
        forms += [(f"np.int64({int(nominal)})", "np.int64"), (f"{int(nominal)}", "int")]
    e, lab = rng.choice(forms)
    exp = tag_number(kind, float(nominal), lo, hi)
    if lab in ("0-d array", "Fraction", "Decimal") and exp == "ok":
        exp = "either"
    return e, exp, lab


def int_value(rng: random.Random, lo: int, hi: int, nominal: int, optional: bool = False) -> tuple[str, str, str]:
    r = rng.random()
    if r < 0.2:
        e, lab = rng.choice(TYPE_BAD)
        return e, "error", lab
    if r < 0.3:
        e, lab = rng.choice(NONFINITE)
        return e, "error", lab
    if r < 0.35:
        return "None", ("ok" if optional else "error"), "None"
    cands = [lo - 1, lo, hi, hi + 1, -1, 0, 1, 2**31, 2**32, 2**63 - 1, 2**63, 2**64, 10**400, -(10**400), nominal]
    if r < 0.45:
        e, lab = rng.choice([("1.5", "float 1.5"), (f"{float(nominal)!r}", "integral float"), ("1e308", "1e308")])
        return e, ("error" if lab != "integral float" else "either"), lab
    if r < 0.85:
        v = rng.choice(cands)
        return repr(v), ("ok" if lo <= v <= hi else "error"), repr(v)
    e, lab = rng.choice([(f"np.int64({nominal})", "np.int64"), (f"np.uint8({nominal % 256})", "np.uint8"), (repr(nominal), "nominal")])
    v = nominal % 256 if lab == "np.uint8" else nominal
    return e, ("ok" if lo <= v <= hi else "error"), lab


def vec_value(rng: random.Random, n: int, kind: str, nominal, optional: bool = False) -> tuple[str, str, str]:
    """(expression, expect, label) of one hostile length-n vector."""
    nom = [float(x) for x in nominal]
    nl = repr(nom)
    r = rng.random()
    if r < 0.35:
        cands = [
            ("[]", "empty list"), ("np.empty(0)", "empty array"), (repr(nom[:-1]), f"{n - 1} numbers"), (repr(nom + [1.0]), f"{n + 1} numbers"),
            (f"[{nl}]", "nested (1, n)"), (f"np.array({nl}).reshape(-1, 1)", "(n, 1) array"), (f"np.ones(({n}, {n}))", "(n, n) array"),
            ("1.0", "a scalar"), ("'abc'", "str"), (f"b'{'x' * n}'", "bytes"), ("{}", "dict"), ("object()", "object"),
            (repr([str(x) for x in nom]), "list of str"), (f"np.array({[str(x) for x in nom]!r})", "str array"),
            (repr(nom[:-1] + [None]), "None component"), ("[[1.0], [1.0, 2.0]]", "ragged"), (f"np.ones({n}, dtype=complex)", "complex array"),
            (f"np.ones({n}, dtype=bool)", "bool array"), (repr([True] * n), "list of bool"),
            (f"np.array(['2020-01-01'] * {n}, dtype='datetime64[s]')", "datetime array"), (f"np.ones({n}) + 1j", "complex values"),
            (f"{{'x': 1.0}}", "dict"), ("np.ma.masked_all(%d)" % n, "fully masked array"),
        ]
        e, lab = rng.choice(cands)
        return e, ("either" if lab == "fully masked array" else "error"), lab
    if r < 0.40:
        return "None", ("ok" if optional else "error"), "None"
    if r < 0.62:
        i = rng.randrange(n)
        e, lab = rng.choice(NONFINITE[:5] + OVERFLOW)
        comps = [repr(x) for x in nom]
        comps[i] = e
        return "[" + ", ".join(comps) + "]", "error", f"component {i} {lab}"
    if r < 0.82:
        i = rng.randrange(n)
        v = rng.choice(BOUNDARY)
        vals = list(nom)
        vals[i] = float(v)
        return repr(vals), tag_number(kind, float(v)), f"component {i} = {v!r}"
    # valid variants of the nominal vector
    forms = [
        (f"np.array({nl}, dtype=np.float32)", "float32 array"), (f"np.array({nl})", "float64 array"), (f"tuple({nl})", "tuple"),
        (f"np.repeat(np.array({nl}), 2)[::2]", "non-contiguous (stride 2)"), (f"np.stack([np.array({nl})] * 2, axis=1)[:, 0]", "non-contiguous column"),
        (f"np.array({nl}, dtype='>f8')", "big-endian float64"), (f"np.array({nl}, dtype=object)", "object array"),
        (f"iter({nl})", "an iterator"), (f"np.array({nl})[::-1][::-1]", "double-reversed view"),
        (f"(lambda a: (a.setflags(write=False), a)[1])(np.array({nl}))", "read-only array"),
    ]
    if all(x.is_integer() for x in nom):
        forms.append((f"np.array({[int(x) for x in nom]!r})", "int array"))
        forms.append((repr([int(x) for x in nom]), "list of int"))
    e, lab = rng.choice(forms)
    exp = "ok" if all(tag_number(kind, x) == "ok" for x in nom) else "either"
    if lab in ("object array", "an iterator") and exp == "ok":
        exp = "either"
    return e, exp, lab


def pick(rng, items):
    return items[rng.randrange(len(items))]


def snippet(targets, expect, body: str) -> str:
    return HEADER + f"TARGETS = {list(targets)!r}\nEXPECT = {expect!r}\n" + textwrap.dedent(body).strip() + "\n"


# ============================================================================ surfaces

VP_FIELDS = [
    ("mass", "pos", 320.0), ("inertia", ("vec", 3, "pos"), (40.0, 240.0, 220.0)), ("arm", ("vec", 2, "pos"), (2.0, 1.0)),
    ("actuator_time_constant", "nonneg", 0.01), ("thrust_max", "pos", 925.0), ("coaxial_efficiency", "frac", 0.85),
    ("torque_coefficient", "loose", 0.05), ("gravity", "loose", 9.81),
]


def field_value(rng, kind, nominal, optional=False):
    if isinstance(kind, tuple) and kind[0] == "vec":
        return vec_value(rng, kind[1], kind[2], nominal, optional)
    if isinstance(kind, tuple) and kind[0] == "int":
        return int_value(rng, kind[1], kind[2], nominal, optional)
    return num_value(rng, kind, nominal, optional)


def s_vehicle_params(rng):
    r = rng.random()
    if r < 0.08:
        e, exp, lab = num_value(rng, "pos", 1.3)
        return (f"VehicleParams().with_inertia_scaled({lab})",
                snippet(["factor", "with_inertia_scaled", "inertia"], exp, f"""
                vp = uamgpr.VehicleParams().with_inertia_scaled({e})
                out = uamgpr.Autopilot(vp).step([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.1, 0.0])
                result = (vp, out)
                """))
    if r < 0.12:
        extra = pick(rng, [("320.0", ["positional", "argument"]), ("massx=1.0", ["massx"]), ("Mass=1.0", ["Mass"])])
        return (f"VehicleParams({extra[0]})", snippet(extra[1], "error", f"result = uamgpr.VehicleParams({extra[0]})"))
    name, kind, nom = pick(rng, VP_FIELDS)
    e, exp, lab = field_value(rng, kind, nom, optional=True)
    return (f"VehicleParams({name}={lab})", snippet([name], exp, f"""
        vp = uamgpr.VehicleParams({name}={e})
        ap = uamgpr.Autopilot(vp)
        out = ap.step([0.05, -0.05, 0.0], [0.1, 0.0, 0.0], [1.0, 0.0, 0.0], [0.1, 0.1, 0.0], dt=0.001)
        result = (vp, out, uamgpr.Allocator(vp).allocate(-vp.mass * vp.gravity, [10.0, -10.0, 1.0]))
        """))


def s_gains(rng):
    name = pick(rng, ["tau_outer", "tau_inner"])
    nom = (0.5, 0.5, 0.5) if name == "tau_outer" else (0.1, 0.1, 0.1)
    e, exp, lab = vec_value(rng, 3, "pos", nom, optional=True)
    return (f"AutopilotGains({name}={lab})", snippet([name], exp, f"""
        g = uamgpr.AutopilotGains({name}={e})
        out = uamgpr.Autopilot(uamgpr.VehicleParams(), g).step([0.05, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.1, 0.0])
        result = (g, out)
        """))


ROTOR_LISTS = [
    ("[]", "ok"), ("[1]", "ok"), ("[8]", "ok"), ("(2, 5)", "ok"), ("[0]", "error"), ("[9]", "error"), ("[-1]", "error"),
    ("[1, 1]", "either"), ("[1.0]", "error"), ("[True]", "error"), ("'1'", "error"), ("1", "error"), ("list(range(1, 9))", "error"),
    ("[1, 2, 3, 4, 5, 6, 7]", "either"), ("[1, 2, 3, 4]", "either"), ("np.array([1, 2])", "either"), ("[10**400]", "error"),
    ("[2**64]", "error"), ("[None]", "error"), ("{1: 2}", "either"), ("[float('nan')]", "error"), ("b'\\x01'", "error"),
    ("[np.int64(3)]", "ok"), ("[[1]]", "error"), ("['one']", "error"), ("set([1, 2])", "either"),
]
ALLOC_NAMES = [("'saturation_aware'", "ok"), ("'pseudo_inverse'", "ok"), ("''", "error"), ("'SATURATION_AWARE'", "either"),
               ("'saturation_aware '", "either"), ("3", "error"), ("None", "error"), ("b'pseudo_inverse'", "error"),
               ("'bogus'", "error"), ("'saturation\\x00aware'", "error"), ("['pseudo_inverse']", "error")]


def s_autopilot_ctor(rng):
    which = pick(rng, ["params", "gains", "allocation", "failed_rotors", "extra"])
    args = {"params": "uamgpr.VehicleParams()", "gains": "None", "allocation": "'saturation_aware'", "failed_rotors": "None"}
    if which == "params":
        e, exp = pick(rng, [("None", "error"), ("'vehicle'", "error"), ("uamgpr.AutopilotGains()", "error"), ("{}", "error"),
                            ("uamgpr.scenarios.get('case1')", "error"), ("3", "error"), ("uamgpr.VehicleParams(mass=1.0)", "either")])
    elif which == "gains":
        e, exp = pick(rng, [("'gains'", "error"), ("uamgpr.VehicleParams()", "error"), ("{}", "error"), ("(0.5, 0.1)", "error"),
                            ("uamgpr.AutopilotGains(tau_outer=[5.0, 5.0, 5.0])", "ok"), ("0", "error")])
    elif which == "allocation":
        e, exp = pick(rng, ALLOC_NAMES)
    elif which == "failed_rotors":
        e, exp = pick(rng, ROTOR_LISTS)
    else:
        return ("Autopilot(extra args)", snippet(["positional", "argument", "bogus"], "error",
                "result = uamgpr.Autopilot(uamgpr.VehicleParams(), None, 'pseudo_inverse')" if rng.random() < 0.5 else
                "result = uamgpr.Autopilot(uamgpr.VehicleParams(), bogus=1)"))
    args[which] = e
    call = f"uamgpr.Autopilot({args['params']}, {args['gains']}, allocation={args['allocation']}, failed_rotors={args['failed_rotors']})"
    return (f"Autopilot({which}={e})", snippet([which, "allocation" if which == "allocation" else which, "rotor"], exp, f"""
        ap = {call}
        out = ap.step([0.05, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.1, 0.0])
        result = (ap.allocation, ap.failed_rotors, out)
        """))


def s_autopilot_step(rng):
    arg = pick(rng, ["euler", "rates", "velocity", "command", "disturbance_estimate", "estimator", "dt", "time"])
    call = {"euler": "[0.05, -0.05, 0.1]", "rates": "[0.1, 0.0, -0.1]", "velocity": "[1.0, 0.0, 0.0]", "command": "[0.1, 0.1, 0.0]",
            "disturbance_estimate": "None", "estimator": "None", "dt": "0.001", "time": "0.0"}
    if arg in ("euler", "command"):
        if rng.random() < 0.25:
            v = pick(rng, [1.4835, 1.4836, 1.5707963267948966, 3.2, -2.0, 100.0, 1e308])
            i = rng.randrange(3)
            comps = [0.05, -0.05, 0.1]
            comps[i] = v
            e, lab = repr(comps), f"component {i} = {v}"
            exp = ("error" if (arg == "euler" and i < 2 and abs(v) > 1.48353) else "either")
        else:
            e, exp, lab = vec_value(rng, 3, "loose" if arg == "command" else "real", [0.05, -0.05, 0.1])
            if arg == "euler" and exp == "either" and "component" in lab and "1e+308" in lab and not lab.startswith("component 2"):
                exp = "error"
    elif arg in ("rates", "velocity", "disturbance_estimate"):
        e, exp, lab = vec_value(rng, 3, "real", [0.1, 0.0, -0.1], optional=(arg == "disturbance_estimate"))
    elif arg == "estimator":
        e, exp = pick(rng, [("'observer'", "error"), ("uamgpr.Estimator.none()", "ok"), ("uamgpr.Estimator.truth()", "either"),
                            ("uamgpr.Estimator.oracle([0.1, 0.2, 0.3])", "ok"), ("uamgpr.VehicleParams()", "error"), ("{}", "error"),
                            ("uamgpr.Estimator.observer(uamgpr.VehicleParams())", "ok"), ("uamgpr.Estimator.indi(uamgpr.VehicleParams(), 0.001)", "ok"),
                            ("uamgpr.Estimator.indi(uamgpr.VehicleParams(), 0.1)", "either"), ("True", "error")])
        lab = e
    elif arg == "dt":
        e, exp, lab = num_value(rng, "pos", 0.001, optional=True)
    else:
        e, exp, lab = num_value(rng, "loose", 0.5)
        if exp == "ok":
            exp = "either"
    if arg == "time" and e == "None":
        exp = "ok"  # time=None is the documented default (0 s)
    call[arg] = e
    # rates / velocity far out of any flight envelope are "either": garbage shows as inf
    targets = [arg, "dt", "cutoff_hz"] if arg == "estimator" else [arg]  # Estimator.indi's own arguments
    return (f"Autopilot.step({arg}={lab})", snippet(targets, exp, f"""
        ap = uamgpr.Autopilot(uamgpr.VehicleParams())
        out = ap.step({call['euler']}, {call['rates']}, {call['velocity']}, {call['command']}, {call['disturbance_estimate']},
                      estimator={call['estimator']}, dt={call['dt']}, time={call['time']})
        result = out
        """))


def s_allocator(rng):
    which = pick(rng, ["method", "failed_rotors", "params", "thrust", "moment", "moment", "thrust", "health", "health", "many", "many"])
    ctor = {"params": "uamgpr.VehicleParams()", "method": "'saturation_aware'", "failed_rotors": "None"}
    thrust, moment, health, extra = "-3000.0", "[100.0, -50.0, 10.0]", None, ""  # ΣF_z, negative up
    if which == "method":
        ctor["method"], exp = pick(rng, ALLOC_NAMES)
        tg = ["method"]
    elif which == "failed_rotors":
        ctor["failed_rotors"], exp = pick(rng, ROTOR_LISTS)
        tg = ["failed_rotors", "rotor"]
    elif which == "params":
        ctor["params"], exp = pick(rng, [("None", "error"), ("'x'", "error"), ("uamgpr.AutopilotGains()", "error"), ("1.0", "error")])
        tg = ["params"]
    elif which == "thrust":
        thrust, exp, _ = num_value(rng, "loose", -3000.0)  # any finite ΣF_z is a demand (beyond reach: unallocated)
        tg = ["thrust"]
    elif which == "moment":
        moment, exp, _ = vec_value(rng, 3, "real", [100.0, -50.0, 10.0])
        tg = ["moment"]
    elif which == "health":
        health, exp, _ = vec_value(rng, 8, "unit", [1.0, 0.5, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0])
        if rng.random() < 0.15:
            health, exp = pick(rng, [("[0.0] * 8", "either"), ("np.zeros(8)", "either"), ("[1.0] * 8", "ok"), ("[1.0001] + [1.0] * 7", "error")]), None
            health, exp = health
        tg = ["health"]
    else:
        r = rng.random()
        rows = pick(rng, [
            ("np.zeros((0, 4))", "either"), ("np.zeros((5, 3))", "error"), ("np.zeros(4)", "error"), ("np.zeros((2, 2, 4))", "error"),
            ("np.full((3, 4), np.nan)", "error"), ("np.array([[-3000.0, 1.0, 2.0, 3.0]] * 3, dtype=np.float32)", "ok"),
            ("np.array([[-3000, 1, 2, 3]])", "ok"), ("np.ones((4, 3)).T", "ok"), ("np.asfortranarray(np.ones((6, 4)))", "ok"),
            ("np.ones((8, 4))[::2]", "ok"), ("np.zeros((uamgpr._core.MAX_BATCH_ROWS + 1, 4))", "error"), ("[[1.0, 2.0, 3.0, 'x']]", "error"),
            ("'rows'", "error"), ("np.array([[1e308, 1e308, 1e308, 1e308]])", "either"), ("np.array([[-3000.0, 1e308, 0.0, 0.0]])", "either"),
            ("np.array([[1.0, 0.0, 0.0, 0.0]])", "either"), ("[[]]", "error"), ("np.ones((3, 4), dtype=complex)", "error"),
            ("np.array([[-3000.0, 1.0, float('inf'), 0.0]])", "error"),
        ])
        return (f"Allocator.allocate_many({rows[0][:60]})", snippet(["wrenches"], rows[1], f"""
            al = uamgpr.Allocator(uamgpr.VehicleParams())
            result = al.allocate_many({rows[0]})
            """))
    body = f"al = uamgpr.Allocator({ctor['params']}, method={ctor['method']}, failed_rotors={ctor['failed_rotors']})\n"
    if health is not None:
        body += f"al = al.with_health({health})\n"
    body += f"a = al.allocate({thrust}, {moment})\nresult = (al.health, al.failed_rotors, al.effectiveness, a)\n"
    desc = f"Allocator[{which}] " + (health or thrust if which in ("health", "thrust") else (moment if which == "moment" else ctor.get(which, "")))
    return (desc[:120], snippet(tg, exp, body))


GP_SETUP = """\
_X = np.random.default_rng(0).normal(size=(8, 2)); _y = np.sin(_X[:, 0]) + 0.1 * _X[:, 1]
gps = [uamgpr.GaussianProcess(optimize=False).fit(_X, _y * (k + 1)).to_core() for k in range(3)]
feats = ['phi', 'theta']
vp = uamgpr.VehicleParams()
"""


def s_estimator_ctor(rng):
    kind = pick(rng, ["observer", "indi", "gpr", "hybrid", "hybrid_indi", "online", "online_indi", "oracle"])
    base = {
        "observer": {"model": "vp", "gain": "None"},
        "indi": {"model": "vp", "dt": "0.001", "cutoff_hz": "None"},
        "gpr": {"models": "gps", "features": "feats", "with_variance": "True", "actuator_time_constant": "0.0", "dtype": "'float64'",
                "prediction_interval": "None", "variance_interval": "None"},
        "hybrid": {"models": "gps", "features": "feats", "model": "vp", "gain": "None", "prediction_interval": "None"},
        "hybrid_indi": {"models": "gps", "features": "feats", "model": "vp", "dt": "0.001", "cutoff_hz": "None"},
        "online": {"models": "gps", "features": "feats", "model": "vp", "gain": "None", "window": "None", "error_threshold": "None",
                   "variance_threshold": "None", "min_interval": "None", "max_rate": "None", "removal": "'nearest'",
                   "max_age": "None"},
        "online_indi": {"models": "gps", "features": "feats", "model": "vp", "dt": "0.001", "window": "None", "removal": "'nearest'"},
        "oracle": {"disturbance": "[0.1, 0.2, 0.3]"},
    }[kind]
    arg = pick(rng, list(base))
    if arg == "model":
        e, exp = pick(rng, [("None", "error"), ("'vp'", "error"), ("uamgpr.AutopilotGains()", "error"), ("uamgpr.VehicleParams(mass=10.0)", "ok")])
    elif arg == "gain":
        e, exp, _ = vec_value(rng, 3, "pos", [10.0, 10.0, 10.0], optional=True)
    elif arg in ("dt",):
        e, exp, _ = num_value(rng, "pos", 0.001)
    elif arg == "cutoff_hz":
        e, exp, _ = num_value(rng, "pos", 50.0, optional=True)
        if e in ("1000000.0", "1e+308", "1.7976931348623157e+308", "1000000000000.0", "18446744073709551616", "9223372036854775808", "100.0", "1e-300", "5e-324"):
            exp = "either"  # above Nyquist or absurd: either a refusal or a finite estimate
    elif arg == "models":
        e, exp = pick(rng, [("[]", "error"), ("gps[:2]", "error"), ("gps * 2", "error"), ("[None] * 3", "error"), ("'gps'", "error"),
                            ("tuple(gps)", "either"), ("[gps[0]] * 3", "ok"), ("[uamgpr.GaussianProcess(optimize=False).fit(_X, _y)] * 3", "either"),
                            ("[gps[0], gps[1], uamgpr.GaussianProcess(optimize=False).fit(np.ones((4, 3)) * np.arange(4)[:, None], np.arange(4.0)).to_core()]", "error"),
                            ("gps[0]", "error"), ("{0: gps[0]}", "error")])
    elif arg == "features":
        e, exp = pick(rng, [("[]", "error"), ("['phi']", "error"), ("['phi', 'phi']", "error"), ("['bogus', 'theta']", "error"),
                            ("[1, 2]", "error"), ("'phi'", "error"), ("('phi', 'theta')", "ok"), ("['PHI', 'theta']", "error"),
                            ("['phi', 'theta', 'psi']", "error"), ("[b'phi', b'theta']", "error"), ("['phi\\x00', 'theta']", "error"),
                            ("['u', 'command']", "either"), ("None", "error")])
    elif arg in ("with_variance",):
        e, exp = pick(rng, [("False", "ok"), ("'yes'", "error"), ("1", "either"), ("None", "either"), ("np.bool_(True)", "ok")])
    elif arg == "actuator_time_constant":
        e, exp, _ = num_value(rng, "nonneg", 0.01)
    elif arg == "dtype":
        e, exp = pick(rng, [("'float32'", "ok"), ("'float16'", "error"), ("'f8'", "error"), ("np.float64", "error"), ("''", "error"), ("None", "error")])
    elif arg in ("prediction_interval", "variance_interval", "window"):
        e, exp, _ = int_value(rng, 1, 2**64 - 1, 4, optional=True)
        if arg == "window" and e in ("4294967296", "2147483648", "9223372036854775807", "1000000"):
            exp = "either"
    elif arg in ("error_threshold", "variance_threshold", "min_interval"):
        e, exp, _ = num_value(rng, "nonneg", 0.05, optional=True)
    elif arg == "max_rate":
        e, exp, _ = num_value(rng, "pos", 50.0, optional=True)
    elif arg == "max_age":
        e, exp, _ = num_value(rng, "pos", 3.0, optional=True)
        if e in ("float('inf')", "np.float32('inf')"):
            exp = "ok"  # never forget
    elif arg == "removal":
        e, exp = pick(rng, [("'oldest'", "either"), ("'bogus'", "error"), ("''", "error"), ("None", "error"), ("'NEAREST'", "either"), ("3", "error")])
    else:  # disturbance
        e, exp, _ = vec_value(rng, 3, "real", [0.1, 0.2, 0.3])
    base[arg] = e
    tgs = [arg] + ([e.strip("'")] if arg == "dtype" and e.startswith("'") and len(e) > 4 else [])
    call = f"uamgpr.Estimator.{kind}(" + ", ".join(f"{k}={v}" for k, v in base.items()) + ")"
    return (f"Estimator.{kind}({arg}={e[:60]})", snippet(tgs, exp, GP_SETUP + textwrap.dedent(f"""
        est = {call}
        e1 = est.estimate([0.05, 0.02, 0.0], [0.1, 0.0, 0.0], [1.0, 0.0, 0.0], [0.1, 0.1, 0.0], 0.0)
        est.update([10.0, 5.0, 1.0], 0.001)
        e2 = est.estimate([0.06, 0.02, 0.0], [0.1, 0.01, 0.0], [1.0, 0.0, 0.0], [0.1, 0.1, 0.0], 0.001)
        result = (est.kind, e1, e2)
        """)))


def s_estimator_methods(rng):
    kind = pick(rng, ["none()", "oracle([0.1, 0.2, 0.3])", "observer(vp)", "indi(vp, 0.001)",
                      "gpr(gps, feats)", "online(gps, feats, vp)"])
    meth = pick(rng, ["estimate", "estimate", "update", "update"])
    if meth == "estimate":
        args = ["[0.05, 0.02, 0.0]", "[0.1, 0.0, 0.0]", "[1.0, 0.0, 0.0]", "[0.1, 0.1, 0.0]", "0.0"]
        names = ["euler", "rates", "velocity", "command", "time"]
        i = rng.randrange(5)
        if i == 4:
            e, exp, _ = num_value(rng, "loose", 0.5)
            exp = "either" if exp == "ok" else exp
            if e == "None":
                exp = "ok"  # time=None is the documented default (0 s)
        else:
            e, exp, _ = vec_value(rng, 3, "real", [0.05, 0.02, 0.0])
            if i == 0 and rng.random() < 0.2:
                e, exp = "[1.6, 0.0, 0.0]", "either"  # beyond 85 deg: the autopilot refuses it; an estimator may not need it
        args[i] = e
        body = f"est.estimate({', '.join(args)})"
        tg = [names[i]]
    else:
        if rng.random() < 0.5:
            e, exp, _ = vec_value(rng, 3, "real", [10.0, 5.0, 1.0])
            body = f"est.update({e}, 0.001)"
            tg = ["allocated_moment", "moment"]
        else:
            e, exp, _ = num_value(rng, "pos", 0.001)
            body = f"est.update([10.0, 5.0, 1.0], {e})"
            tg = ["dt"]
    return (f"Estimator.{kind}.{body[:80]}", snippet(tg, exp, GP_SETUP + textwrap.dedent(f"""
        est = uamgpr.Estimator.{kind}
        {'' if meth == 'estimate' else 'est.estimate([0.05, 0.02, 0.0], [0.1, 0.0, 0.0], [1.0, 0.0, 0.0], [0.1, 0.1, 0.0], 0.0)'}
        r0 = {body}
        r1 = est.estimate([0.05, 0.02, 0.0], [0.1, 0.0, 0.0], [1.0, 0.0, 0.0], [0.1, 0.1, 0.0], 0.002)
        result = (r0, r1)
        """)))


GP_CTOR = [
    ("kernel", lambda rng: pick(rng, [("'isotropic'", "ok"), ("'rbf'", "error"), ("''", "error"), ("None", "error"), ("3", "error"), ("'ARD'", "either")])),
    ("n_restarts", lambda rng: int_value(rng, 0, 1000, 0)[:2]),
    ("signal_variance_bounds", None), ("length_scale_bounds", None), ("noise_variance_bounds", None),
    ("signal_variance", lambda rng: num_value(rng, "pos", 1.0)[:2]),
    ("length_scale", lambda rng: (num_value(rng, "pos", 1.0)[:2] if rng.random() < 0.5 else vec_value(rng, 2, "pos", [1.0, 2.0])[:2])),
    ("noise_variance", lambda rng: num_value(rng, "pos", 0.01)[:2]),
    ("noise_floor", lambda rng: num_value(rng, "nonneg", 1e-6)[:2]),
    ("seed", lambda rng: int_value(rng, 0, 2**32 - 1, 3, optional=True)[:2]),
    ("optimize", lambda rng: pick(rng, [("False", "ok"), ("'no'", "error"), ("1", "either"), ("None", "error"), ("np.bool_(False)", "ok")])),
    ("max_points", lambda rng: int_value(rng, 1, 2**31 - 1, 100)[:2]),
]
BOUNDS = [("(1e-3, 1e3)", "ok"), ("(1e3, 1e-3)", "error"), ("(0.0, 1.0)", "error"), ("(-1.0, 1.0)", "error"), ("(1e-200, 1.0)", "error"),
          ("(1.0, 1e200)", "error"), ("(1.0, 1.0)", "ok"), ("(float('nan'), 1.0)", "error"), ("(1.0,)", "error"), ("(1.0, 2.0, 3.0)", "error"),
          ("'fixed'", "either"), ("None", "error"), ("[1e-3, 1e3]", "ok"), ("np.array([1e-3, 1e3], dtype=np.float32)", "ok"),
          ("(1e-100, 1e100)", "ok"), ("(10**400, 1.0)", "error"), ("('a', 'b')", "error")]


def s_gp_fit(rng):
    if rng.random() < 0.45:
        name, gen = pick(rng, GP_CTOR)
        e, exp = gen(rng) if gen else pick(rng, BOUNDS)
        if name == "length_scale" and e in ("1.0", "(1.0, 2.0)", "np.array([1.0, 2.0])", "tuple([1.0, 2.0])"):
            exp = "ok"  # a number or one value per input (d = 2)
        if name == "max_points" and e not in ("None",) and exp == "ok":
            exp = "either"  # max_points below the 12 training points refuses the fit, naming it
        return (f"GaussianProcess({name}={e[:60]}).fit", snippet([name], exp, f"""
            X = np.random.default_rng(1).normal(size=(12, 2)); y = np.cos(X[:, 0]) + X[:, 1]
            gp = uamgpr.GaussianProcess({name}={e}, **({{}} if {name!r} == 'n_restarts' else {{'n_restarts': 0}}))
            gp.fit(X, y)
            result = (gp.theta_, gp.predict(X[:4], return_std=True), gp.log_marginal_likelihood_value_)
            """))
    which = pick(rng, ["X", "X", "y", "y", "both"])
    Xs = [
        ("np.empty((0, 2))", "error"), ("np.ones((12, 0))", "error"), ("X[:, 0]", "either"), ("X[None]", "error"), ("X.tolist()", "ok"),
        ("X.astype(np.float32)", "ok"), ("np.asfortranarray(X)", "ok"), ("np.repeat(X, 2, axis=0)[::2]", "ok"), ("X.T.copy().T", "ok"),
        ("(X * 10).astype(int)", "ok"), ("np.where(np.arange(12)[:, None] == 3, np.nan, X)", "error"), ("np.where(np.arange(12)[:, None] == 5, np.inf, X)", "error"),
        ("X * 1e308", "either"), ("X * 1e-300", "either"), ("np.ones((12, 2))", "either"), ("X.astype(str)", "error"), ("X.astype(object)", "either"),
        ("X.astype(complex)", "error"), ("X[:11]", "error"), ("'X'", "error"), ("None", "error"), ("np.vstack([X] * 1)[:, :1]", "ok"),
        ("np.random.default_rng(2).normal(size=(12, 40))", "either"), ("np.random.default_rng(2).normal(size=(6001, 2))", "error"),
        ("[[1.0, 2.0]] * 11 + [[1.0]]", "error"), ("X.astype(bool)", "either"), ("X + 0j", "error"), ("np.full((12, 2), 10**15, dtype=np.int64)", "either"),
        ("X.astype('>f8')", "ok"), ("np.ma.masked_less(X, 0)", "either"),
    ]
    ys = [
        ("y[:, None]", "either"), ("np.stack([y, y], 1)", "error"), ("y[:11]", "error"), ("np.append(y, 1.0)", "error"), ("np.where(np.arange(12) == 0, np.nan, y)", "error"),
        ("np.where(np.arange(12) == 0, -np.inf, y)", "error"), ("y * 1e308", "either"), ("np.zeros(12)", "either"), ("y.astype(np.float32)", "ok"),
        ("y.tolist()", "ok"), ("y.astype(str)", "error"), ("None", "error"), ("y.astype(int)", "ok"), ("y[::-1]", "ok"), ("np.repeat(y, 2)[::2]", "ok"),
        ("3.0", "error"), ("y + 1j", "error"), ("[str(v) for v in y]", "error"), ("np.full(12, 1e-300)", "either"), ("y[None]", "either"),
    ]
    if which == "X":
        xe, exp = pick(rng, Xs)
        ye = "y" if "12" in xe or "X" in xe else "y"
        if xe == "np.random.default_rng(2).normal(size=(6001, 2))":
            ye = "np.zeros(6001)"
        elif xe == "X[:11]":
            exp = "error"
        tg = ["X"] if xe != "X[:11]" else ["X", "y"]
    elif which == "y":
        xe = "X"
        ye, exp = pick(rng, ys)
        tg = ["y"]
    else:
        xe, ye, exp = pick(rng, [("np.empty((0, 2))", "np.empty(0)", "error"), ("X[:1]", "y[:1]", "either"), ("X[:2]", "y[:2]", "either"),
                                 ("np.vstack([X, X])", "np.concatenate([y, y])", "either"), ("np.vstack([X, X])", "np.concatenate([y, y + 1])", "either"),
                                 ("X[:1] * 0", "y[:1] * np.nan", "error"), ("[[]]", "[]", "error")])
        tg = ["X", "y"]
    opt = pick(rng, ["True", "False"])
    tg = tg + ["dimension", "inputs"]  # the follow-up to_core() refuses d > CORE_GP_MAX_INPUTS, naming them
    return (f"GaussianProcess(optimize={opt}).fit(X={xe[:50]}, y={ye[:40]})", snippet(tg, exp, f"""
        X = np.random.default_rng(1).normal(size=(12, 2)); y = np.cos(X[:, 0]) + X[:, 1]
        gp = uamgpr.GaussianProcess(n_restarts=0, optimize={opt})
        gp.fit({xe}, {ye})
        Xq = np.asarray(gp.X_train_)[:3]
        result = (gp.theta_, gp.predict(Xq, return_std=True), gp.to_core().predict(Xq))
        """))


def s_gp_predict(rng):
    meth = pick(rng, ["predict", "predict", "predict_one", "to_core", "core_predict", "log_marginal_likelihood"])
    if meth in ("predict", "core_predict"):
        arg = pick(rng, ["X", "X", "X", "return_std", "include_noise"])
        if arg == "X":
            xe, exp = pick(rng, [
                ("np.empty((0, 2))", "either"), ("np.ones((3, 3))", "error"), ("np.ones(2)", "either"), ("np.ones((2, 2, 2))", "error"),
                ("[[np.nan, 0.0]]", "error"), ("[[0.0, np.inf]]", "error"), ("[[1e308, 1e308]]", "either"), ("[[1e300, -1e300]]", "either"),
                ("np.ones((5, 2), dtype=np.float32)", "ok"), ("np.ones((5, 2), dtype=int)", "ok"), ("np.ones((4, 4))[:, ::2]", "ok"),
                ("np.asfortranarray(np.ones((5, 2)))", "ok"), ("'X'", "error"), ("None", "error"), ("[[1.0, 'a']]", "error"),
                ("np.ones((5, 2)) + 1j", "error"), ("np.ones((200000, 2))", "either"), ("[[]]", "error"), ("np.ones((5, 1))", "error"),
                ("[[10**400, 0.0]]", "error")])
            call_args, tg = f"{xe}, return_std=True", ["X", "x"]
        else:
            v, exp = pick(rng, [("'yes'", "error"), ("1", "either"), ("None", "either"), ("np.bool_(True)", "ok"), ("[True]", "error")])
            call_args, tg = f"np.ones((3, 2)), {arg}={v}", [arg]
            xe = v
        target = "gp" if meth == "predict" else "gp.to_core()"
        return (f"GaussianProcess.{meth}({xe[:60]})", snippet(tg, exp, f"""
            X = np.random.default_rng(1).normal(size=(12, 2)); y = np.cos(X[:, 0]) + X[:, 1]
            gp = uamgpr.GaussianProcess(optimize=False).fit(X, y)
            result = {target}.predict({call_args})
            """))
    if meth == "predict_one":
        xe, exp, _ = vec_value(rng, 2, "real", [0.1, -0.2])
        return (f"GaussianProcess.predict_one({xe[:60]})", snippet(["x"], exp, f"""
            X = np.random.default_rng(1).normal(size=(12, 2)); y = np.cos(X[:, 0]) + X[:, 1]
            gp = uamgpr.GaussianProcess(optimize=False).fit(X, y)
            result = (gp.predict_one({xe}, return_std=True), gp.to_core().mean_and_variance({xe}))
            """))
    if meth == "to_core":
        v, exp = pick(rng, [("'float32'", "ok"), ("'float16'", "error"), ("'f4'", "error"), ("None", "error"), ("np.float32", "error"), ("''", "error")])
        n = pick(rng, [12, 257, 300])
        exp2 = exp if n <= 256 else "error"
        return (f"GaussianProcess(n={n}).to_core(dtype={v})", snippet(["dtype", "capacity", "256", "points"] if n > 256 else ["dtype"], exp2, f"""
            X = np.random.default_rng(1).normal(size=({n}, 2)); y = np.cos(X[:, 0]) + X[:, 1]
            gp = uamgpr.GaussianProcess(optimize=False).fit(X, y)
            c = gp.to_core({v})
            result = (c.n, c.predict(X[:3], return_std=True))
            """))
    th, exp = pick(rng, [("None", "ok"), ("np.zeros(4)", "ok"), ("np.zeros(3)", "error"), ("np.full(4, np.nan)", "error"), ("np.full(4, 800.0)", "either"),
                         ("np.full(4, -800.0)", "either"), ("'theta'", "error"), ("[[0.0] * 4]", "error"), ("np.zeros(4, dtype=np.float32)", "ok"),
                         ("np.array([0.0, 0.0, 0.0, 10**400])", "error")])
    return (f"GaussianProcess.log_marginal_likelihood({th})", snippet(["theta"], exp, f"""
        X = np.random.default_rng(1).normal(size=(12, 2)); y = np.cos(X[:, 0]) + X[:, 1]
        gp = uamgpr.GaussianProcess(optimize=False).fit(X, y)
        result = gp.log_marginal_likelihood({th})
        """))


GP_LOAD_SETUP = """\
import json, hashlib, os, shutil
shutil.copy(FIX + '/models/roll.json', 'm.json')
raw = open('m.json', 'rb').read()
head, body = raw.split(b'\\n', 1)
p = json.loads(body)
def enc(p, allow_nan=True):
    b = json.dumps(p, sort_keys=True, separators=(',', ':'), allow_nan=allow_nan).encode() + b'\\n'
    h = {'bytes': len(b), 'format': 'uamgpr.GaussianProcess', 'sha256': hashlib.sha256(b).hexdigest(), 'version': 3}
    return json.dumps(h, sort_keys=True).encode() + b'\\n' + b
"""

PAYLOAD_EDITS = [
    # (python statements editing p, targets, expect)
    ("p['alpha'][0] = float('nan')", ["alpha"], "error"),
    ("p['alpha'] = p['alpha'][:-1]", ["alpha"], "error"),
    ("p['alpha'] = 'x'", ["alpha"], "error"),
    ("p['X'] = p['X'][:-1]", ["X"], "error"),
    ("p['X'][0] = p['X'][0][:-1]", ["X"], "error"),
    ("p['X'][1][0] = float('inf')", ["X"], "error"),
    ("p['X'][1][0] = 1e308", ["X", "data_sha256", "sha256"], "error"),
    ("p['y'] = p['y'][:-1]", ["y"], "error"),
    ("p['y'][0] = None", ["y"], "error"),
    ("p['cholesky_factor'][0][0] = -1.0", ["cholesky_factor"], "error"),
    ("p['cholesky_factor'][0][0] = 0.0", ["cholesky_factor"], "error"),
    ("p['cholesky_factor'] = [[0.0] * len(p['y'])] * len(p['y'])", ["cholesky_factor"], "error"),
    ("p['cholesky_factor'] = p['cholesky_factor'][:-1]", ["cholesky_factor", "factor"], "error"),
    ("p['cholesky_factor'][0][1] = 5.0", ["cholesky_factor"], "error"),
    ("p['theta'] = [float('nan')] * len(p['theta'])", ["theta"], "error"),
    ("p['theta'] = p['theta'][:-1]", ["theta"], "error"),
    ("p['theta'][0] = 1e308", ["theta"], "error"),
    ("p['theta'][0] = p['theta'][0] + 0.5", ["theta", "cholesky_factor", "alpha", "log_marginal_likelihood"], "error"),
    ("p['kernel'] = 'rbf'", ["kernel"], "error"),
    ("p['kernel'] = 3", ["kernel"], "error"),
    ("p['noise_floor'] = -1.0", ["noise_floor"], "error"),
    ("p['noise_floor'] = 'x'", ["noise_floor"], "error"),
    ("p['jitter'] = float('nan')", ["jitter"], "error"),
    ("p['jitter'] = -1.0", ["jitter"], "error"),
    ("p['input_scale'] = [0.0] * len(p['input_scale'])", ["input_scale"], "error"),
    ("p['input_scale'][0] = -1.0", ["input_scale"], "error"),
    ("p['input_offset'] = p['input_offset'][:-1]", ["input_offset"], "error"),
    ("p['output_scale'] = 0.0", ["output_scale"], "error"),
    ("p['output_scale'] = float('inf')", ["output_scale"], "error"),
    ("p['output_offset'] = 'x'", ["output_offset"], "error"),
    ("p['log_marginal_likelihood'] = float('nan')", ["log_marginal_likelihood"], "error"),
    ("p['data_sha256'] = '0' * 64", ["data_sha256"], "error"),
    ("p['data_sha256'] = 5", ["data_sha256"], "error"),
    ("p['context']['features'] = ['bogus'] * len(p['context']['features'])", ["features"], "error"),
    ("p['context']['features'] = p['context']['features'][:-1]", ["features"], "error"),
    ("p['context']['features'] = p['context']['features'][:1] * len(p['context']['features'])", ["features"], "error"),
    ("p['context']['vehicle']['mass'] = -1.0", ["mass"], "error"),
    ("p['context']['vehicle']['mass'] = 'heavy'", ["mass"], "error"),
    ("p['context']['vehicle']['inertia'] = [1.0]", ["inertia"], "error"),
    ("p['context']['gains']['tau_inner'] = [0.0, 0.0, 0.0]", ["tau_inner"], "error"),
    ("p['context']['axis'] = 'sideways'", ["axis"], "error"),
    ("p['context'] = 'ctx'", ["context"], "error"),
    ("p['context'] = None", ["context"], "either"),
    ("p['settings'] = 'x'", ["settings"], "error"),
    ("p['settings'] = {}", ["settings"], "either"),
    ("p['extra_key'] = 1", ["extra_key"], "either"),
    ("p = []", ["payload", "object"], "error"),
    ("p = None", ["payload", "object"], "error"),
    ("p['X'] = [[[[[[]]]]]]", ["X"], "error"),
    ("p['alpha'] = [1e308] * len(p['alpha'])", ["alpha"], "error"),
    ("p['y'] = [10**400] * len(p['y'])", ["y"], "error"),
]


def s_gp_load(rng):
    mode = rng.random()
    maxb = ""
    if mode < 0.45:
        key = rng.choice(list({k for k in ("X", "alpha", "cholesky_factor", "context", "data_sha256", "input_offset", "input_scale", "jitter",
                                            "kernel", "log_marginal_likelihood", "noise_floor", "output_offset", "output_scale", "settings", "theta", "y")}))
        if rng.random() < 0.25:
            edit, tg, exp = f"del p[{key!r}]", [key], "error"
        else:
            edit, tg, exp = pick(rng, PAYLOAD_EDITS)
        body = GP_LOAD_SETUP + f"{edit}\nopen('m.json', 'wb').write(enc(p))\n"
        desc = f"GaussianProcess.load(re-signed edit: {edit[:70]})"
    elif mode < 0.80:
        cands = [
            ("open('m.json', 'wb').write(raw[:{k}])", ["m.json"], "error", "truncated"),
            ("b = bytearray(raw); b[{k}] ^= 0x20; open('m.json', 'wb').write(bytes(b))", ["m.json"], "error", "flipped byte"),
            ("open('m.json', 'wb').write(raw + b'garbage')", ["m.json"], "error", "trailing garbage"),
            ("open('m.json', 'wb').write(b'')", ["m.json"], "error", "empty"),
            ("open('m.json', 'wb').write(head)", ["m.json"], "error", "header only"),
            ("open('m.json', 'wb').write(b'\\xef\\xbb\\xbf' + raw)", ["m.json"], "either", "BOM"),
            ("open('m.json', 'wb').write(raw.replace(b'\\n', b'\\r\\n'))", ["m.json"], "either", "CRLF"),
            ("open('m.json', 'wb').write(b'\\xff\\xfe' * 100)", ["m.json"], "error", "non-UTF-8"),
            ("open('m.json', 'wb').write(b'[' * 100000 + b']' * 100000)", ["m.json"], "error", "deep nesting"),
            ("open('m.json', 'wb').write(head + b'\\n' + b'[' * 100000)", ["m.json"], "error", "deep nesting body"),
            ("open('m.json', 'wb').write(body)", ["m.json"], "error", "no header"),
            ("open('m.json', 'wb').write(head.replace(b'\"version\": 3', b'\"version\": 99') + b'\\n' + body)", ["m.json", "version"], "error", "version 99"),
            ("open('m.json', 'wb').write(head.replace(b'\"version\": 3', b'\"version\": \"3\"') + b'\\n' + body)", ["m.json", "version"], "error", "version str"),
            ("open('m.json', 'wb').write(head.replace(b'\"version\": 3', b'\"version\": 1') + b'\\n' + body)", ["m.json", "version"], "error", "version 1"),
            ("open('m.json', 'wb').write(head.replace(b'\"bytes\": ', b'\"bytes\": 1') + b'\\n' + body)", ["m.json", "bytes"], "error", "bytes wrong"),
            ("open('m.json', 'wb').write(head.replace(b'\"bytes\": ', b'\"bytes\": 1e999, \"x\": ') + b'\\n' + body)", ["m.json", "bytes"], "error", "bytes inf"),
            ("open('m.json', 'wb').write(head.replace(b'uamgpr.GaussianProcess', b'sklearn') + b'\\n' + body)", ["m.json", "format"], "error", "format"),
            ("open('m.json', 'wb').write(b'{\"version\": 3}\\n' + body)", ["m.json"], "error", "sparse header"),
            ("open('m.json', 'wb').write(enc(p).replace(b'\"alpha\":[', b'\"alpha\":[NaN,', 1))", ["m.json", "alpha", "NaN"], "error", "NaN literal"),
            ("open('m.json', 'wb').write(enc(p).replace(b'\"jitter\":', b'\"jitter\":1e999,\"z\":', 1))", ["m.json", "jitter", "z"], "error", "1e999"),
            ("open('m.json', 'wb').write(b'\\x00' * 4096)", ["m.json"], "error", "NULs"),
            ("open('m.json', 'wb').write(raw * 2)", ["m.json"], "error", "doubled"),
        ]
        stmt, tg, exp, lab = pick(rng, cands)
        stmt = stmt.replace("{k}", str(rng.randrange(1, 1700)))
        body = GP_LOAD_SETUP + stmt + "\n"
        desc = f"GaussianProcess.load(raw corruption: {lab})"
    else:
        path, tg, exp = pick(rng, [
            ("'missing.json'", ["missing.json"], "error"), ("'/dev/null'", ["/dev/null"], "error"), ("'.'", ["."], "error"),
            ("FIX + '/devnull'", ["devnull"], "error"), ("''", ["path", "empty"], "error"), ("'a\\x00b.json'", ["path", "null", "NUL"], "error"),
            ("3", ["path"], "error"), ("None", ["path"], "error"), ("b'm.json'", ["path", "bytes"], "either"), ("__import__('pathlib').Path('m.json')", ["m.json"], "ok"),
            ("'é✓.json'", ["é✓.json"], "ok"), ("'a' * 300 + '.json'", ["aaaa"], "error"), ("FIX + '/text.txt'", ["text.txt"], "error"),
            ("'m.json'", ["m.json"], "ok")])
        if "é" in path:
            body = GP_LOAD_SETUP + "shutil.copy('m.json', 'é✓.json')\n"
        else:
            body = GP_LOAD_SETUP
        mb = rng.random()
        if mb < 0.3:
            v, e2 = pick(rng, [("0", "error"), ("-1", "error"), ("10", "error"), ("10**400", "error"), ("'x'", "error"), ("True", "error"), ("1.5", "error"), ("2**62", "ok")])
            maxb = f", max_bytes={v}"
            if exp != "error":
                exp, tg = e2, (["max_bytes"] if e2 == "error" else tg)
            else:
                tg = tg + ["max_bytes"]
        body += f"gp = uamgpr.GaussianProcess.load({path}{maxb})\nresult = (gp.theta_, gp.predict(gp.X_train_[:3], return_std=True))\n"
        return (f"GaussianProcess.load({path[:50]}{maxb})", snippet(tg, exp, f"FIX = {FIX!r}\n" + body))
    body += "gp = uamgpr.GaussianProcess.load('m.json')\nresult = (gp.theta_, gp.predict(gp.X_train_[:3], return_std=True), gp.to_core().predict(gp.X_train_[:2]))\n"
    return (desc, snippet(tg, exp, f"FIX = {FIX!r}\n" + body))


SCENARIO_NAMES = ["case1", "case1_nominal", "case2_plus30", "rotor_failure", "gust", "turbulence", "cg_offset", "payload_drop",
                  "rotor_failure_midflight", "sensor_noise"]


def scenario_field_value(rng, name):
    """(expr, expect, label) of a hostile value for Scenario field ``name``."""
    if name == "duration":
        r = rng.random()
        if r < 0.3:
            v, exp = pick(rng, [("1e12", "error"), ("1e308", "error"), ("2001.0", "error"), ("600.0", "ok"), ("1e-9", "either"), ("1e-3", "either"),
                                ("3.6e6", "error"), ("float(2**53)", "error")])
            return v, exp, v
        return num_value(rng, "pos", 2.0)
    if name == "rate_hz":
        if rng.random() < 0.3:
            v, exp = pick(rng, [("1e7", "error"), ("1e6", "either"), ("1e5", "either"), ("0.1", "either"), ("1e-300", "either"), ("2000.0", "ok"), ("7.0", "either")])
            return v, exp, v
        return num_value(rng, "pos", 1000.0)
    if name == "substeps":
        return int_value(rng, 1, 10000, 2)
    if name == "allocation":
        return pick(rng, ALLOC_NAMES) + ("allocation",)
    if name == "failed_rotors":
        return pick(rng, ROTOR_LISTS) + ("failed",)
    if name == "cg_offset":
        return vec_value(rng, 3, "loose", [0.1, 0.0, 0.05])
    if name in ("name", "description"):
        return pick(rng, [("3", "error", "int"), ("b'x'", "error", "bytes"), ("None", "error", "None"), ("'x' * 100000", "ok", "long"),
                          ("'a\\x00b'", "either", "NUL"), ("'é✓\\n[vehicle]'", "either", "toml-ish"), ("'\\ud800'", "either", "lone surrogate")])
    if name == "steps":
        return pick(rng, [
            ("()", "ok", "none"), ("(uamgpr.StepCommand(0.5, 0.1), uamgpr.StepCommand(0.2, 0.0))", "error", "unsorted"),
            ("[{'time': 0.0, 'roll': 0.1}]", "error", "dicts"), ("(uamgpr.StepCommand(1e6, 0.1),)", "either", "after end"),
            ("(uamgpr.StepCommand(-5.0, 0.1),)", "either", "negative time"), ("uamgpr.StepCommand(0.0, 0.1)", "error", "bare StepCommand"),
            ("(uamgpr.StepCommand(0.0, 1.6),)", "either", "roll 1.6 rad"), ("(uamgpr.StepCommand(0.0, 0.0, 0.0, 1e308),)", "either", "yaw 1e308"),
            ("[uamgpr.StepCommand(0.1 * k, 0.01 * (k % 5)) for k in range(20000)]", "either", "20000 steps"),
            ("'steps'", "error", "str"), ("(None,)", "error", "None step"), ("((0.0, 0.1, 0.1, 0.0),)", "error", "tuple step"),
            ("5", "error", "int"), ("(uamgpr.StepCommand(0.0, 0.1),) * 2", "either", "duplicate")])
    if name == "disturbance":
        return pick(rng, [
            ("uamgpr.Disturbance(rate=(float('nan'), 0.0, 0.0))", "error", "nan rate"), ("uamgpr.Disturbance(rate=(1e308, 0.0, 0.0))", "either", "1e308 rate"),
            ("uamgpr.Disturbance(inertia_error=-1.0)", "error", "inertia_error -1"), ("uamgpr.Disturbance(inertia_error=-0.999999)", "either", "inertia -0.999999"),
            ("uamgpr.Disturbance(inertia_error=1e308)", "error", "inertia 1e308"), ("uamgpr.Disturbance(inertia_error=(0.1, 0.2))", "error", "2 errors"),
            ("uamgpr.Disturbance(inertia_error='0.1')", "error", "str"), ("(0.1, 0.2, 0.3)", "error", "bare tuple"), ("None", "error", "None"),
            ("uamgpr.Disturbance(rate=[0.1, 0.2])", "error", "2 rates"), ("uamgpr.Disturbance(inertia_error=1e6)", "either", "1e6"),
            ("uamgpr.Disturbance(rate=np.array([1.0, 2.0, 3.0], dtype=np.float32))", "ok", "float32"),
            ("uamgpr.Disturbance(rate=(100.0, 100.0, 100.0))", "either", "huge d")])
    if name == "vehicle":
        return pick(rng, [("uamgpr.AutopilotGains()", "error", "gains"), ("{'mass': 1.0}", "error", "dict"), ("None", "error", "None"),
                          ("uamgpr.VehicleParams(mass=1e-6)", "either", "tiny mass"), ("uamgpr.VehicleParams(thrust_max=1.0)", "either", "too weak"),
                          ("uamgpr.VehicleParams(inertia=[1e-9, 1e-9, 1e-9])", "either", "tiny inertia"), ("uamgpr.VehicleParams(mass=1e300)", "either", "mass 1e300"),
                          ("uamgpr.VehicleParams(inertia=[1e300, 1e300, 1e300])", "either", "inertia 1e300")])
    if name == "gains":
        return pick(rng, [("uamgpr.VehicleParams()", "error", "vehicle"), ("None", "error", "None"), ("(0.5, 0.1)", "error", "tuple"),
                          ("uamgpr.AutopilotGains(tau_inner=[1e-9] * 3)", "either", "tiny tau"), ("uamgpr.AutopilotGains(tau_outer=[1e300] * 3)", "either", "huge tau")])
    if name in ("aero", "wind", "turbulence", "sensors"):
        return pick(rng, [("'x'", "error", "str"), ("{}", "error", "dict"), ("uamgpr.Gust(0.1, (1.0, 0.0, 0.0))", "error", "a Gust"),
                          ("uamgpr.Wind(1.0, 0.0, 0.0)", "ok" if name == "wind" else "error", "a Wind"), ("3", "error", "int")])
    if name == "gusts":
        return pick(rng, [("uamgpr.Gust(0.1, (1.0, 0.0, 0.0))", "error", "bare Gust"), ("(uamgpr.Wind(),)", "error", "Wind in gusts"),
                          ("[uamgpr.Gust(0.1 * k, (1.0, 0.0, 0.0)) for k in range(uamgpr._core.MAX_GUSTS + 1)]", "error", "too many"),
                          ("'gust'", "error", "str"), ("(None,)", "error", "None")])
    if name == "events":
        return pick(rng, [("(uamgpr.RotorFault(0.5, 3), uamgpr.RotorFault(0.2, 4))", "error", "unsorted"), ("(uamgpr.Wind(),)", "error", "Wind"),
                          ("uamgpr.RotorFault(0.5, 3)", "error", "bare"), ("(uamgpr.RotorFault(0.5, 3),) * 2", "either", "same rotor twice"),
                          ("tuple(uamgpr.RotorFault(0.1 * k, k) for k in range(1, 9))", "either", "all rotors fail"), ("'ev'", "error", "str"),
                          ("(uamgpr.StepCommand(0.1),)", "error", "StepCommand")])
    raise ValueError(name)


SC_FIELDS = ["duration", "rate_hz", "substeps", "allocation", "failed_rotors", "cg_offset", "steps", "disturbance", "vehicle", "gains",
             "aero", "wind", "gusts", "turbulence", "sensors", "events", "name", "description"]


def s_scenario_with(rng):
    base = pick(rng, SCENARIO_NAMES)
    if rng.random() < 0.12:
        e, exp = pick(rng, [("'case3'", "error"), ("''", "error"), ("None", "error"), ("3", "error"), ("'CASE1'", "either"), ("'case1\\x00'", "error"),
                            ("'../case1'", "error"), ("b'case1'", "error")])
        return (f"scenarios.get({e})", snippet(["scenario", "name"], exp, f"""
            sc = uamgpr.scenarios.get({e})
            result = uamgpr.simulate(sc.with_(duration=0.5))
            """))
    if rng.random() < 0.15:
        which = pick(rng, ["estimator", "max_samples", "scenario"])
        if which == "estimator":
            e, exp = pick(rng, [("'gpr'", "error"), ("uamgpr.VehicleParams()", "error"), ("uamgpr.Estimator.truth()", "ok"),
                                ("uamgpr.Estimator.indi(uamgpr.VehicleParams(), 0.5)", "either"), ("uamgpr.Estimator.oracle([1e308, 0, 0])", "either")])
            call = f"uamgpr.simulate(sc, {e})"
        elif which == "max_samples":
            e, exp, _ = int_value(rng, 1, 2**64 - 1, 100000, optional=True)
            if e in ("1", "0", "-1"):
                exp = "error"
            call = f"uamgpr.simulate(sc, max_samples={e})"
        else:
            e, exp = pick(rng, [("'case1'", "error"), ("None", "error"), ("sc.to_dict()", "error"), ("sc.to_toml()", "error")])
            call = f"uamgpr.simulate({e})"
        # An estimator's own argument (Estimator.indi's dt) or what it produced (the
        # disturbance estimate) is what a good message names for an estimator given here.
        targets = [which, "dt", "disturbance_estimate"] if which == "estimator" else [which]
        return (f"simulate({which}={e[:50]})", snippet(targets, exp, f"""
            sc = uamgpr.scenarios.get({base!r}).with_(duration=1.0)
            result = {call}
            """))
    name = pick(rng, SC_FIELDS)
    e, exp, lab = scenario_field_value(rng, name)
    dur = "" if name == "duration" else ", duration=min(uamgpr.scenarios.get(%r).duration, 2.0)" % base
    aero = ", aero=uamgpr.RotorAero()" if name in ("wind", "gusts", "turbulence") and exp != "error" else ""
    tgs = [name, name.rstrip("s")] + (["rate", "dt", "period"] if name == "rate_hz" else []) + (["rotor"] if name == "events" else [])
    return (f"scenarios.get({base!r}).with_({name}={lab})", snippet(tgs, exp, f"""
        sc = uamgpr.scenarios.get({base!r}).with_({name}={e}{dur}{aero})
        result = uamgpr.simulate(sc)
        """))


def s_scenario_ctor(rng):
    if rng.random() < 0.08:
        return ("Scenario(bogus kwarg)", snippet(["bogus"], "error", "result = uamgpr.Scenario(bogus=1)"))
    name = pick(rng, SC_FIELDS)
    if name in ("wind", "turbulence") and rng.random() < 0.3:
        # wind without aerodynamics: refused, naming aero
        obj = "uamgpr.Wind(1.0)" if name == "wind" else "uamgpr.Turbulence()"
        return (f"Scenario({name}=... without aero)", snippet(["aero"], "error", f"result = uamgpr.simulate(uamgpr.Scenario({name}={obj}, duration=1.0))"))
    e, exp, lab = scenario_field_value(rng, name)
    kw = {name: e}
    if name != "duration":
        kw["duration"] = "1.0"
    if name != "steps":
        kw["steps"] = "(uamgpr.StepCommand(0.0, 0.1),)"
    if name in ("wind", "gusts", "turbulence") and exp != "error":
        kw["aero"] = "uamgpr.RotorAero()"
    call = "uamgpr.Scenario(" + ", ".join(f"{k}={v}" for k, v in kw.items()) + ")"
    tgs = [name, name.rstrip("s")] + (["rate", "dt", "period"] if name == "rate_hz" else []) + (["rotor"] if name == "events" else [])
    return (f"Scenario({name}={lab})", snippet(tgs, exp, f"""
        sc = {call}
        result = uamgpr.simulate(sc)
        """))


COND = {
    "Wind": ([("north", "loose", 3.0), ("east", "loose", -2.0), ("down", "loose", 0.5)], "wind"),
    "Gust": ([("onset", "time", 0.2), ("amplitude", ("vec", 3, "loose"), (3.0, 0.0, 1.0)), ("length", ("vec", 3, "pos"), (30.0, 30.0, 30.0)),
              ("speed", "pos", 10.0), ("shape", "choice", ["full", "ramp_hold"])], "gusts"),
    "Turbulence": ([("intensity", "turb", None), ("altitude", "turbalt", 30.0), ("airspeed", "nonneg", 10.0), ("min_airspeed", "pos", 1.0),
                    ("direction_deg", "loose", 45.0), ("seed", ("int", 0, 2**63 - 1, 7), None)], "turbulence"),
    "RotorAero": ([("rotor_drag", "nonneg", 6.3), ("flapping", "nonneg", 0.5), ("reference_thrust", "pos", 392.4), ("rotor_height", "loose", 0.25),
                   ("drag_area", ("vec", 3, "nonneg"), (1.5, 2.0, 5.0)), ("centre_of_pressure", ("vec", 3, "loose"), (0.0, 0.0, 0.0)),
                   ("air_density", "pos", 1.225)], "aero"),
    "Sensors": ([("gyro_noise_density", "nonneg", 0.003), ("gyro_bias_random_walk", "nonneg", 1e-5), ("gyro_bias", ("vec", 3, "loose"), (0.001, 0.0, 0.0)),
                 ("attitude_noise", "nonneg", 0.001), ("attitude_bias", ("vec", 3, "loose"), (0.0, 0.001, 0.0)), ("delay_steps", ("int", 0, 64, 1), None),
                 ("seed", ("int", 0, 2**63 - 1, 7), None)], "sensors"),
    "RotorFault": ([("time", "time", 0.5), ("rotor", ("int", 1, 8, 3), None), ("effectiveness", "unit", 0.3), ("detection_delay", "nonneg", 0.2)], "events"),
    "PayloadChange": ([("time", "time", 0.5), ("mass", "loose", -20.0), ("position", ("vec", 3, "loose"), (0.5, 0.0, 0.0))], "events"),
    "DisturbanceChange": ([("time", "time", 0.5), ("rate", ("vec", 3, "loose"), (0.2, 0.0, 0.0)), ("wind", "windobj", None)], "events"),
    "StepCommand": ([("time", "time", 0.3), ("roll", "loose", 0.1), ("pitch", "loose", -0.1), ("yaw", "loose", 0.2)], "steps"),
    "Disturbance": ([("rate", ("vec", 3, "loose"), (0.5, 0.5, 0.0)), ("inertia_error", "inerr", None)], "disturbance"),
}
COND_REQUIRED = {"Gust": ["onset", "amplitude"], "RotorFault": ["time", "rotor"], "PayloadChange": ["time", "mass"], "DisturbanceChange": ["time"],
                 "StepCommand": ["time"]}


def s_conditions(rng):
    cls = pick(rng, list(COND))
    fields, slot = COND[cls]
    if rng.random() < 0.12:
        # helpers: Wind.from_direction, StepCommand.degrees, Turbulence.series, Sensors.gyro_errors / adis16470
        h = pick(rng, ["from_direction", "degrees", "series", "gyro_errors", "adis16470", "rate_deg", "constant_deg"])
        if h == "from_direction":
            i = rng.randrange(2)
            e, exp, lab = num_value(rng, "nonneg" if i == 0 else "loose", 5.0)
            args = [e, "90.0"] if i == 0 else ["5.0", e]
            call, tg, slot2 = f"uamgpr.Wind.from_direction({', '.join(args)})", ["speed" if i == 0 else "from_deg", "wind"], "wind"
        elif h == "degrees":
            e, exp, lab = num_value(rng, "loose", 10.0)
            call, tg, slot2 = f"uamgpr.StepCommand.degrees(0.1, {e})", ["roll", "steps"], "steps"
        elif h == "rate_deg":
            e, exp, lab = num_value(rng, "loose", 10.0)
            call, tg, slot2 = f"uamgpr.DisturbanceChange.rate_deg(0.1, {e}, 0.0, 0.0)", ["rate", "dp"], "events"
        elif h == "constant_deg":
            e, exp, lab = num_value(rng, "loose", 10.0)
            call, tg, slot2 = f"uamgpr.Disturbance.constant_deg({e}, 0.0, 0.0)", ["rate", "dp"], "disturbance"
        elif h == "adis16470":
            e, exp, lab = int_value(rng, 0, 64, 1)
            which = pick(rng, ["seed", "delay_steps"])
            if which == "seed" and exp == "error" and e in ("65",):
                exp = "ok"
            if which == "seed" and e in ("4294967296", "2147483648", "9223372036854775807"):
                exp = "ok"
            call, tg, slot2 = f"uamgpr.Sensors.adis16470({which}={e})", [which], "sensors"
        else:
            i = rng.randrange(2)
            e, exp, lab = num_value(rng, "pos", 1.0 if i == 0 else 0.01)
            if i == 0 and e in ("1e+308", "1.7976931348623157e+308", "1000000000000.0", "18446744073709551616", "9223372036854775808", "1000000.0"):
                exp = "error"  # too many samples must be refused, not allocated
            args = [e, "0.01"] if i == 0 else ["1.0", e]
            obj = "uamgpr.Turbulence()" if h == "series" else "uamgpr.Sensors.adis16470()"
            return (f"{obj}.{h}({', '.join(args)})", snippet(["duration" if i == 0 else "dt"], exp, f"result = {obj}.{h}({', '.join(args)})"))
        return (call, snippet(tg, exp, f"""
            obj = {call}
            sc = uamgpr.scenarios.get('case1').with_(duration=1.0, aero=uamgpr.RotorAero(), {slot2}={'obj' if slot2 in ('wind', 'sensors', 'disturbance') else '(obj,)'})
            result = (obj, uamgpr.simulate(sc))
            """))
    fname, kind, nom = pick(rng, fields)
    if kind == "choice":
        e, exp = pick(rng, [("'ramp_hold'", "ok"), ("'square'", "error"), ("''", "error"), ("None", "error"), ("3", "error"), ("'FULL'", "either")])
        lab = e
    elif kind == "turb":
        r = rng.random()
        if r < 0.4:
            e, exp = pick(rng, [("'light'", "ok"), ("'severe'", "ok"), ("'extreme'", "error"), ("''", "error"), ("'Moderate'", "either"), ("None", "error"), ("b'light'", "error")])
            lab = e
        else:
            e, exp, lab = num_value(rng, "nonneg", 15.0)
    elif kind == "turbalt":
        e, exp, lab = num_value(rng, "range", 30.0, lo=3.048, hi=304.8)
    elif kind == "windobj":
        e, exp = pick(rng, [("uamgpr.Wind(1.0)", "ok"), ("(1.0, 0.0, 0.0)", "error"), ("'wind'", "error"), ("uamgpr.Gust(0.1, (1.0, 0.0, 0.0))", "error"), ("{}", "error")])
        lab = e
    elif kind == "inerr":
        if rng.random() < 0.4:
            e, exp, lab = vec_value(rng, 3, "real", [0.1, -0.1, 0.0])
            if exp == "ok" and "component" in lab and ("-1" in lab or "1e+308" in lab):
                exp = "error"
        else:
            e, exp, lab = num_value(rng, "real", 0.2)
            if e in ("-1", "-1.0", "-1e+308", "-1000000000000.0", "1e+308", "1.7976931348623157e+308"):
                exp = "error"
            elif e in ("1000000000000.0", "18446744073709551616", "9223372036854775808", "1000000.0"):
                exp = "either"
    elif isinstance(kind, tuple) and kind[0] == "int":
        e, exp, lab = int_value(rng, kind[1], kind[2], kind[3])
    else:
        e, exp, lab = field_value(rng, kind, nom)
    # other required fields
    req = {f: v for f, v in {"onset": "0.2", "amplitude": "(3.0, 0.0, 1.0)", "time": "0.3", "rotor": "3", "mass": "-20.0"}.items()
           if f in COND_REQUIRED.get(cls, [])}
    if cls == "DisturbanceChange" and fname not in ("rate", "wind"):
        req["rate"] = "(0.2, 0.0, 0.0)"
    req[fname] = e
    args = ", ".join(f"{k}={v}" for k, v in req.items())
    if cls == "Disturbance" or slot == "disturbance":
        sc_slot = "disturbance=obj"
    elif slot in ("wind", "turbulence", "aero", "sensors"):
        sc_slot = f"{slot}=obj"
    else:
        sc_slot = f"{slot}=(obj,)"
    if cls == "StepCommand":
        sc_slot = "steps=(obj,)"
    prefix = {"Wind": "wind", "Gust": "gust", "Turbulence": "turbulence", "RotorAero": "aero", "Sensors": "sensors", "RotorFault": "rotor_fault",
              "PayloadChange": "payload_change", "DisturbanceChange": "disturbance_change", "StepCommand": "steps", "Disturbance": "disturbance"}[cls]
    aero = "" if cls == "RotorAero" else "aero=uamgpr.RotorAero(), "
    return (f"{cls}({fname}={lab})", snippet([fname, f"{prefix}.{fname}", "effectiveness" if fname == "effectiveness" else fname], exp, f"""
        obj = uamgpr.{cls}({args})
        sc = uamgpr.scenarios.get('case1').with_(duration=1.0, {aero}{sc_slot})
        result = (obj, uamgpr.simulate(sc))
        """))


def base_toml() -> str:
    import uamgpr

    sc = uamgpr.scenarios.get("case1").with_(
        duration=1.0, aero=uamgpr.RotorAero(), wind=uamgpr.Wind(1.0, 0.5, 0.0), gusts=(uamgpr.Gust(0.2, (2.0, 0.0, 0.5)),),
        turbulence=uamgpr.Turbulence(), sensors=uamgpr.Sensors.adis16470(seed=3, delay_steps=1),
        events=(uamgpr.RotorFault(0.3, 2, 0.5), uamgpr.PayloadChange(0.5, -10.0, (0.2, 0.0, 0.0)),
                uamgpr.DisturbanceChange(0.7, rate=(0.1, 0.0, 0.0), wind=uamgpr.Wind(0.0, 1.0, 0.0))),
        failed_rotors=(8,),
    )
    return sc.to_toml()


POSITIVE_KEYS = {"mass", "inertia", "arm", "thrust_max", "duration", "rate_hz", "substeps", "air_density", "length", "speed", "reference_thrust",
                 "tau_outer", "tau_inner", "min_airspeed"}
TOML_VALUES = [
    ("nan", "error"), ("inf", "error"), ("-inf", "error"), ("'str'", "error"), ("true", "error"), ("1e999", "error"), ("1" + "0" * 400, "error"),
    ("[]", "error"), ("[1.0, 2.0]", "error"), ("{ a = 1 }", "error"), ("1979-05-27T07:32:00Z", "error"), ('""', "error"), ("0", "num0"),
    ("-1", "numneg"), ("1e308", "either"), ("-1e308", "numneg"), ("0x7fffffffffffffff", "either"), ("5e-324", "either"), ("[[1.0, 2.0, 3.0]]", "error"),
    ("[nan, 0.0, 0.0]", "error"), ("'a\\u0000b'", "error"),
]


def toml_mutation(rng, text: str, kinds: dict | None = None) -> tuple[str, list[str], str, str]:
    """(python expression of the mutated text, targets, expect, label)."""
    lines = text.split("\n")
    assign = [i for i, ln in enumerate(lines) if "=" in ln and not ln.lstrip().startswith("#")]
    r = rng.random()
    if r < 0.55 and assign:
        i = rng.choice(assign)
        ln = lines[i]
        inline = ln.lstrip().startswith("{") or ln.lstrip().startswith("steps = [") and False
        key, _, val = ln.partition("=")
        key = key.strip()
        if key.startswith("{") or "{" in val and "}" in val:
            # inline table (steps or events): mutate one of its values
            import re

            m = list(re.finditer(r"(\w+) = ([^,}]+)", ln))
            if m:
                mm = rng.choice(m)
                newv, tag = pick(rng, TOML_VALUES)
                tag = {"num0": "either", "numneg": "either"}.get(tag, tag)
                if mm.group(1) in ("rotor", "health", "effectiveness", "detection_delay") and tag == "either" and newv in ("-1", "-1e308"):
                    tag = "error"
                if mm.group(1) == "kind" or mm.group(2).startswith('"'):
                    tag = "error" if newv not in ('""',) else "error"
                new = ln[: mm.start(2)] + newv + ln[mm.end(2):]
                lines[i] = new
                return repr("\n".join(lines)), [mm.group(1)], tag, f"{mm.group(1)} = {newv} (inline, line {i + 1})"
        newv, tag = pick(rng, TOML_VALUES)
        orig = val.strip()
        section = next((lines[j].strip("[] ") for j in range(i, -1, -1) if lines[j].startswith("[")), "")
        if orig.startswith('"'):
            tag = "error" if newv != "'str'" and newv != '""' else "error"
            if key in ("name", "description") and newv in ("'str'", '""'):
                tag = "ok"
            if key == "kind" and newv == "'str'":
                tag = "error"
        if tag in ("num0", "numneg"):
            tag = "error" if key in POSITIVE_KEYS and (key != "mass" or section == "vehicle") else "either"
            if tag == "either" and key in ("altitude", "airspeed", "delay_steps", "seed", "health", "rotor", "gyro_noise_density",
                                            "attitude_noise", "gyro_bias_random_walk", "detection_delay") and newv in ("-1", "-1e308"):
                tag = "error"
        if orig == "[" and newv not in ("[]", "[1.0, 2.0]", "[[1.0, 2.0, 3.0]]", "[nan, 0.0, 0.0]"):
            # multi-line array start: replace the whole array with a scalar
            j = i
            while j < len(lines) and lines[j].strip() != "]":
                j += 1
            lines[i: j + 1] = [f"{key} = {newv}"]
            tag = "error" if key not in ("length", "inertia_error") else ("either" if tag != "error" else "error")
        elif orig == "[":
            j = i
            while j < len(lines) and lines[j].strip() != "]":
                j += 1
            lines[i: j + 1] = [f"{key} = {newv}"]
            if key == "failed_rotors" and newv == "[]":
                tag = "ok"
            elif key in ("steps", "gusts", "events") and newv == "[]":
                tag = "ok"
        else:
            lines[i] = f"{key} = {newv}"
        if key in ("seed",) and newv in ("0x7fffffffffffffff",):
            tag = "ok"
        if key in ("seed", "delay_steps", "substeps", "rotor") and newv in ("1e308", "5e-324"):
            tag = "error"
        return repr("\n".join(lines)), [key], tag, f"{key} = {newv} (line {i + 1})"
    structural = [
        ("unknown key", lambda: lines.insert(rng.randrange(len(lines) + 1), "bogus_key = 1"), ["bogus_key", "line"], "error"),
        ("duplicate line", None, None, "error"),
        ("deleted line", None, None, "either"),
        ("renamed table", None, None, "error"),
        ("truncated", None, ["toml", "TOML", "line"], "either"),
        ("deep nesting", lambda: lines.insert(0, "x = " + "[" * 5000 + "]" * 5000), ["x", "nest", "deep", "TOML"], "error"),
        ("NUL byte", lambda: lines.insert(rng.randrange(len(lines)), "name = \"a\x00b\""), ["toml", "TOML", "line", "name"], "error"),
        ("empty", lambda: lines.clear(), [], "either"),
        ("only a comment", lambda: (lines.clear(), lines.append("# nothing")), [], "either"),
        ("bad syntax", lambda: lines.insert(rng.randrange(len(lines)), "= = ="), ["toml", "TOML", "line"], "error"),
        ("array of tables misuse", lambda: lines.append("[[vehicle]]\nmass = 1.0"), ["vehicle", "TOML", "toml"], "error"),
        ("table for scalar", lambda: lines.append("[duration]\nvalue = 1.0"), ["duration", "TOML", "toml"], "error"),
        ("huge string", lambda: lines.insert(0, "description = \"" + "x" * 200000 + "\""), ["description", "line"], "either"),
        ("CRLF", None, [], "either"),
    ]
    lab, act, tg, tag = pick(rng, structural)
    if lab == "duplicate line":
        i = rng.choice(assign)
        lines.insert(i + 1, lines[i])
        key = lines[i].partition("=")[0].strip()
        tg = [key, "TOML", "toml"]
        if lines[i].strip().startswith("{"):
            tag = "either"
    elif lab == "deleted line":
        i = rng.choice(assign)
        key = lines[i].partition("=")[0].strip()
        del lines[i]
        tg = [key, "TOML", "toml", "missing"]
    elif lab == "renamed table":
        heads = [j for j, ln in enumerate(lines) if ln.startswith("[") and not ln.startswith("[[")]
        if not heads:
            return repr("\n".join(lines + ["[bogus_table]"])), ["bogus_table"], "error", "unknown table"
        j = rng.choice(heads)
        new = lines[j].replace("[", "[x", 1)
        lines[j] = new
        import re

        name = re.match(r"\[([^\]]+)\]", new).group(1)
        tg = [name, name.split(".")[0]]
        lab = f"renamed table {new}"
    elif lab == "truncated":
        t = "\n".join(lines)
        k = rng.randrange(1, len(t))
        return repr(t[:k]), tg, "either", f"truncated at {k}"
    elif lab == "CRLF":
        return repr("\r\n".join(lines)), [], "ok", "CRLF"
    else:
        act()
    if lab in ("empty", "only a comment"):
        tag = "either"
    return repr("\n".join(lines)), tg or ["toml"], tag, lab


_BASE_TOML: str | None = None


def s_scenario_toml(rng):
    global _BASE_TOML
    if _BASE_TOML is None:
        _BASE_TOML = base_toml()
    r = rng.random()
    if r < 0.1:
        how, tg, exp = pick(rng, [
            ("open('s.toml', 'wb').write(b'\\xff\\xfe\\x00' + TEXT.encode())", ["s.toml"], "error"),
            ("open('s.toml', 'wb').write(b'\\xef\\xbb\\xbf' + TEXT.encode())", ["s.toml"], "either"),
            ("open('s.toml', 'wb').write(TEXT.encode('utf-16'))", ["s.toml"], "error"),
            ("open('s.toml', 'wb').write(TEXT.encode() + b'\\nx = \"\\xc3\\x28\"')", ["s.toml"], "error"),
            ("open('s.toml', 'wb').write(b' ' * (17 * 2**20))", ["s.toml"], "error"),
        ])
        body = f"TEXT = {_BASE_TOML!r}\n{how}\nsc = uamgpr.Scenario.from_toml('s.toml')\nresult = uamgpr.simulate(sc)\n"
        return (f"Scenario.from_toml(encoding: {how[30:80]})", snippet(tg, exp, body))
    if r < 0.18:
        path, tg, exp = pick(rng, [("'missing.toml'", ["missing.toml"], "error"), ("'/dev/null'", ["/dev/null"], "error"), ("'.'", ["."], "error"),
                                   ("FIX + '/devnull'", ["devnull"], "error"), ("''", ["source", "path", "empty"], "error"), ("'a\\x00b.toml'", ["path", "NUL", "null", "a"], "error"),
                                   ("3", ["source", "path"], "error"), ("None", ["source", "path"], "error"), ("b's.toml'", ["source", "path"], "either"),
                                   ("'é✓.toml'", ["é✓.toml"], "error"), ("FIX + '/garbage.bin'", ["garbage.bin"], "error"), ("'a' * 5000", ["aaaa", "source"], "error")])
        body = f"FIX = {FIX!r}\nsc = uamgpr.Scenario.from_toml({path})\nresult = uamgpr.simulate(sc)\n"
        return (f"Scenario.from_toml({path[:40]})", snippet(tg, exp, body))
    texpr, tg, exp, lab = toml_mutation(rng, _BASE_TOML)
    as_text = rng.random() < 0.2
    if as_text:
        body = f"TEXT = {texpr}\nsc = uamgpr.Scenario.from_toml(TEXT)\nresult = uamgpr.simulate(sc)\n"
    else:
        body = f"TEXT = {texpr}\nopen('s.toml', 'w', encoding='utf-8', newline='').write(TEXT)\nsc = uamgpr.Scenario.from_toml('s.toml')\nresult = uamgpr.simulate(sc)\n"
    if exp == "either" and lab in ("empty", "only a comment"):
        exp = "either"
    return (f"Scenario.from_toml({'text' if as_text else 'file'}: {lab[:80]})", snippet(tg, exp, body))


_BASE_SPEC: str | None = None

SPEC_EDITS = [
    ("runs = 3", "runs = 0", ["runs"], "error"), ("runs = 3", "runs = -5", ["runs"], "error"), ("runs = 3", "runs = 1e9", ["runs"], "error"),
    ("runs = 3", "runs = 10000000000", ["runs"], "error"), ("runs = 3", "runs = \"3\"", ["runs"], "error"), ("runs = 3", "runs = true", ["runs"], "error"),
    ("runs = 3", "runs = nan", ["runs"], "error"), ("seed = 2026", "seed = -1", ["seed"], "error"), ("seed = 2026", "seed = 18446744073709551615", ["seed"], "error"),
    ("seed = 2026", "seed = 1.5", ["seed"], "error"), ("seed = 2026", "seed = \"x\"", ["seed"], "error"),
    ('scenario = "case1"', 'scenario = "case9"', ["scenario", "case9"], "error"), ('scenario = "case1"', 'scenario = ""', ["scenario"], "error"),
    ('scenario = "case1"', 'scenario = "/dev/null"', ["scenario", "/dev/null"], "error"), ('scenario = "case1"', 'scenario = "."', ["scenario"], "error"),
    ('scenario = "case1"', 'scenario = "missing.toml"', ["scenario", "missing.toml"], "error"), ('scenario = "case1"', 'scenario = 3', ["scenario"], "error"),
    ('scenario = "case1"', 'scenario = "FIXDIR/garbage.bin"', ["scenario", "garbage.bin"], "error"),
    ('controllers = ["baseline", "observer", "gpr"]', "controllers = []", ["controllers"], "error"),
    ('controllers = ["baseline", "observer", "gpr"]', 'controllers = ["bogus"]', ["controllers", "bogus"], "error"),
    ('controllers = ["baseline", "observer", "gpr"]', 'controllers = "baseline"', ["controllers"], "error"),
    ('controllers = ["baseline", "observer", "gpr"]', 'controllers = ["baseline", "baseline"]', ["controllers", "baseline"], "error"),
    ('controllers = ["baseline", "observer", "gpr"]', 'controllers = [1, 2]', ["controllers"], "error"),
    ("seed = 0                         # ... on", "seed = -3 # on", ["models", "seed"], "error"),
    ('# files = ["roll.json", "pitch.json", "yaw.json"]', 'files = ["roll.json", "pitch.json", "yaw.json"]', ["files", "roll.json"], "error"),
    ('# files = ["roll.json", "pitch.json", "yaw.json"]', 'files = ["FIXDIR/models/roll.json"]', ["files"], "error"),
    ('# files = ["roll.json", "pitch.json", "yaw.json"]', 'files = "roll.json"', ["files"], "error"),
    ('metric = "roll.peak_error_deg"', 'metric = "roll.bogus"', ["metric", "roll.bogus"], "error"),
    ('metric = "roll.peak_error_deg"', "metric = 5", ["metric"], "error"),
    ('path = "disturbance.inertia_error"', 'path = "disturbance.bogus"', ["path", "disturbance.bogus", "bogus"], "error"),
    ('path = "disturbance.inertia_error"', 'path = "vehicle.mass[3]"', ["path", "vehicle.mass"], "error"),
    ('path = "disturbance.inertia_error"', 'path = ""', ["path"], "error"),
    ('path = "disturbance.inertia_error"', 'path = "disturbance.inertia_error]["', ["path"], "error"),
    ('path = "disturbance.inertia_error"', 'path = "duration"', ["path", "duration"], "either"),
    ('path = "disturbance.inertia_error"', 'path = "name"', ["path", "name"], "error"),
    ('path = "disturbance.rate[0]"', 'path = "disturbance.rate[7]"', ["path", "rate[7]", "disturbance.rate"], "error"),
    ('path = "disturbance.rate[0]"', 'path = "disturbance.rate[-1]"', ["path", "rate[-1]", "disturbance.rate"], "error"),
    ('path = "disturbance.rate[0]"', 'path = "disturbance.rate[99999999999999999999]"', ["path", "disturbance.rate"], "error"),
    ('path = "steps[0].roll"', 'path = "steps[5].roll"', ["path", "steps[5]", "steps"], "error"),
    ('dist = "uniform"', 'dist = "cauchy"', ["dist", "cauchy"], "error"), ('dist = "uniform"', "dist = 3", ["dist"], "error"),
    ("low = -0.3\nhigh = 0.3", "low = 0.3\nhigh = -0.3", ["low", "high"], "error"), ("low = -0.3\nhigh = 0.3", "low = nan\nhigh = 0.3", ["low"], "error"),
    ("low = -0.3\nhigh = 0.3", "low = -0.3\nhigh = inf", ["high"], "error"), ("low = -0.3\nhigh = 0.3", "low = -5.0\nhigh = 0.3", ["inertia_error", "low"], "error"),
    ("low = -0.3\nhigh = 0.3", "low = -0.3", ["high"], "error"), ("low = -0.3\nhigh = 0.3", "low = -0.3\nhigh = 0.3\nstd = 1.0", ["std"], "error"),
    ("low = -0.3\nhigh = 0.3", 'low = "a"\nhigh = 0.3', ["low"], "error"),
    ("mean = 0.873\nstd = 0.1", "mean = 0.873\nstd = -0.1", ["std"], "error"), ("mean = 0.873\nstd = 0.1", "mean = 0.873\nstd = 0.0", ["std"], "either"),
    ("mean = 0.873\nstd = 0.1", "mean = 1e308\nstd = 1e308", ["mean", "std"], "either"), ("mean = 0.873\nstd = 0.1", "mean = nan\nstd = 0.1", ["mean"], "error"),
    ("mean = 0.1745\nstd = 0.05\nlow = 0.0873\nhigh = 0.2618", "mean = 0.1745\nstd = 0.05\nlow = 0.5\nhigh = 0.6", ["low", "mean", "high"], "either"),
    ("mean = 0.1745\nstd = 0.05\nlow = 0.0873\nhigh = 0.2618", "mean = 0.1745\nstd = 0.05\nlow = 0.3\nhigh = 0.2", ["low", "high"], "error"),
    ("mean = 0.1745\nstd = 0.05\nlow = 0.0873\nhigh = 0.2618", "mean = 0.1745\nstd = 1e-300\nlow = 50.0\nhigh = 60.0", ["low", "high", "mean", "std"], "either"),
    ("mean = 0.1745\nstd = 0.05\nlow = 0.0873\nhigh = 0.2618", "mean = 0.1745\nstd = 0.05\nlow = 2.0\nhigh = 3.0", ["roll", "steps", "low"], "either"),
    ('values = ["saturation_aware", "pseudo_inverse"]', "values = []", ["values"], "error"),
    ('values = ["saturation_aware", "pseudo_inverse"]', 'values = ["bogus", "pseudo_inverse"]', ["allocation", "bogus", "values"], "error"),
    ("weights = [0.8, 0.2]", "weights = [-1.0, 2.0]", ["weights"], "error"), ("weights = [0.8, 0.2]", "weights = [0.0, 0.0]", ["weights"], "error"),
    ("weights = [0.8, 0.2]", "weights = [1.0]", ["weights"], "error"), ("weights = [0.8, 0.2]", "weights = [nan, 1.0]", ["weights"], "error"),
    ("weights = [0.8, 0.2]", "weights = [1e308, 1e308]", ["weights"], "either"),
    ('name = "case1-dispersed"', "name = 5", ["name"], "error"), ('name = "case1-dispersed"', 'name = "a\\u0000b"', ["name"], "either"),
    ('name = "case1-dispersed"', 'bogus = 1\nname = "x"', ["bogus"], "error"),
    ("[report]", "[reprot]", ["reprot"], "error"), ("[[dispersions]]", "[dispersions]", ["dispersions", "TOML", "toml"], "error"),
    ("[models]", "[models]\nbogus = 2", ["bogus", "models"], "error"),
]


def s_campaign(rng):
    global _BASE_SPEC
    if _BASE_SPEC is None:
        from uamgpr.campaign import EXAMPLE_SPEC

        _BASE_SPEC = EXAMPLE_SPEC.replace("runs = 200", "runs = 3")
    old, new, tg, exp = pick(rng, SPEC_EDITS)
    if rng.random() < 0.15:
        texpr, tg, exp, lab = toml_mutation(rng, _BASE_SPEC)
        if exp in ("ok", "either") and lab not in ("CRLF",):
            exp = "either"
    else:
        assert old in _BASE_SPEC, old
        text = _BASE_SPEC.replace(old, new.replace("FIXDIR", FIX), 1)
        texpr, lab = repr(text), f"{old[:40]!r} -> {new.replace('FIXDIR', '<fixtures>')[:60]!r}"
    as_file = rng.random() < 0.5
    runs_kw = ""
    if rng.random() < 0.1:
        rv, e2 = pick(rng, [("0", "error"), ("-1", "error"), ("1.5", "error"), ("'3'", "error"), ("10**400", "error"), ("True", "error")])
        runs_kw = f", runs={rv}"
        tg = tg + ["runs"]
        exp = "error"
    src = "'spec.toml'" if as_file else "TEXT"
    body = f"TEXT = {texpr}\n" + ("open('spec.toml', 'w', encoding='utf-8').write(TEXT)\n" if as_file else "")
    body += f"c = uamgpr.campaign.Campaign.from_toml({src}{runs_kw})\nv = c.draw(0)\nsc = c.scenario(v)\nresult = (v, sc, c.plan().__dict__ if hasattr(c.plan(), '__dict__') else None)\n"
    return (f"Campaign.from_toml({'file' if as_file else 'text'}: {lab}{runs_kw})", snippet(tg, exp, "import uamgpr.campaign\n" + body))


def s_gym(rng):
    which = pick(rng, ["scenario", "level", "estimator", "reset_seed", "options", "action", "action", "action", "action", "before_reset", "flags"])
    sc, level, est, seed, opts, action, pre = "uamgpr.scenarios.get('case1').with_(duration=0.5)", "'rates'", "None", "0", "None", None, ""
    flags = ""
    tg = [which]
    if which == "scenario":
        tg = ["scenario", "duration"]
        sc, exp = pick(rng, [("'case1'", "error"), ("None", "error"), ("uamgpr.VehicleParams()", "error"), ("uamgpr.scenarios.get('case1').with_(duration=1e12)", "error"),
                             ("uamgpr.scenarios.get('rotor_failure').with_(duration=0.5)", "ok")])
    elif which == "level":
        level, exp = pick(rng, [("'attitude'", "either"), ("'moments'", "ok"), ("'throttles'", "ok"), ("''", "error"), ("None", "error"), ("3", "error"),
                                ("'RATES'", "either"), ("b'rates'", "error")])
    elif which == "estimator":
        est, exp = pick(rng, [("'observer'", "error"), ("uamgpr.Estimator.observer(uamgpr.VehicleParams())", "ok"), ("uamgpr.Estimator.truth()", "either"), ("3", "error")])
    elif which == "reset_seed":
        seed, exp, _ = int_value(rng, 0, 2**128, 5, optional=True)
        tg = ["seed"]
        if seed in ("-1",):
            exp = "error"
    elif which == "options":
        opts, exp = pick(rng, [("{'bogus': 1}", "either"), ("'opts'", "either"), ("{}", "ok")])
    elif which == "before_reset":
        pre, exp = "skip_reset", "error"
        tg = ["reset", "step"]
    elif which == "flags":
        f, v = pick(rng, ["resample_seeds", "info_sample"]), pick(rng, ["'yes'", "None", "2", "True"])
        flags, exp = f", {f}={v}", ("ok" if v == "True" else "either")
        tg = [f]
    if which == "action" or action is None:
        lvl = pick(rng, ["rates", "moments", "throttles"]) if which == "action" else level.strip("'")
        n = 8 if lvl == "throttles" else 3
        if which == "action":
            level = repr(lvl)
            nom = [0.5] * 8 if lvl == "throttles" else [0.01, -0.01, 0.0]
            r = rng.random()
            if r < 0.25:
                action, exp = pick(rng, [(f"np.full({n}, 10.0)" if lvl != "moments" else f"np.full({n}, 1e7)", "error"), (f"-np.ones({n}) * 1e6", "error"),
                                         (f"np.full({n}, 1e308)", "error"), (f"np.full({n}, np.nextafter(1.0, 2.0))" if lvl == "throttles" else f"np.full({n}, 0.0)", "error" if lvl == "throttles" else "ok"),
                                         ("env.action_space.sample()", "ok"), ("env.action_space.high", "ok"), ("env.action_space.low", "ok")])
            else:
                action, exp, _ = vec_value(rng, n, "unit" if lvl == "throttles" else "loose", nom)
                if lvl != "throttles" and exp == "either" and "1e+308" in action:
                    exp = "error"
        else:
            action = "env.action_space.sample()"
        tg = ["action"] if which == "action" else tg
    body = f"""
        import uamgpr.gym
        env = uamgpr.gym.AttitudeEnv({sc}, {level}, {est}{flags})
        {'obs, info = env.reset(seed=%s, options=%s)' % (seed, opts) if pre != 'skip_reset' else 'obs, info = None, None'}
        out = env.step({action})
        out2 = env.step(env.action_space.sample()) if {pre != 'skip_reset'} else None
        result = (obs, out[:4], out2[:4] if out2 else None)
        """
    return (f"gym.AttitudeEnv[{which}] level={level} action={str(action)[:50]}", snippet(tg, exp, body))


def s_fmu(rng):
    which = pick(rng, ["out", "out", "models", "controller", "dt", "allocation", "with_variance", "actuator_time_constant", "vehicle", "gains",
                       "observer_gain", "indi_cutoff_hz", "model_identifier", "binary"])
    kw = {"out": "'a.fmu'", "models": "None", "controller": "'observer'", "dt": "0.001"}
    tg = [which]
    if which == "out":
        kw["out"], exp, tg = pick(rng, [("'.'", "error", ["out", "."]), ("FIX + '/devnull'", "error", ["out", "devnull"]), ("''", "error", ["out"]),
                                        ("'a\\x00.fmu'", "error", ["out", "NUL", "null"]), ("'é✓.fmu'", "ok", ["out"]), ("'x.zip'", "either", ["out"]),
                                        ("'new/dir/a.fmu'", "either", ["out", "new/dir"]), ("'a' * 300 + '.fmu'", "error", ["out", "aaaa", "name"]),
                                        ("3", "error", ["out"]), ("None", "error", ["out"]), ("FIX + '/text.txt/a.fmu'", "error", ["out", "text.txt"]),
                                        ("'d'", "error", ["out", "d"])])
    elif which == "models":
        kw["controller"] = pick(rng, ["None", "'gpr'"])
        kw["models"], exp, tg = pick(rng, [("[]", "error", ["models"]), ("[FIX + '/models/roll.json'] * 2", "error", ["models"]),
                                           ("[FIX + '/models/roll.json'] * 3", "error", ["models", "axis", "pitch", "roll"]),
                                           ("[FIX + '/models/%s.json' % a for a in ('roll', 'pitch', 'yaw')]", "ok", ["models", "binary"]),
                                           ("[FIX + '/models/%s.json' % a for a in ('yaw', 'pitch', 'roll')]", "error", ["models", "axis", "roll", "yaw"]),
                                           ("['missing.json'] * 3", "error", ["missing.json", "models"]), ("'models'", "error", ["models"]),
                                           ("[None] * 3", "error", ["models"]), ("[FIX + '/garbage.bin'] * 3", "error", ["garbage.bin", "models"]),
                                           ("[uamgpr.GaussianProcess()] * 3", "error", ["models", "fitted", "fit"])])
        if kw["controller"] == "None" and kw["models"] == "None":
            exp = "error"
    elif which == "controller":
        kw["controller"], exp = pick(rng, [("'indi'", "ok"), ("'gpr'", "error"), ("'bogus'", "error"), ("''", "error"), ("3", "error"), ("'OBSERVER'", "either")])
        tg = ["controller", "models"]
    elif which == "dt":
        kw["dt"], exp, _ = num_value(rng, "pos", 0.001)
    elif which == "allocation":
        kw["allocation"], exp = pick(rng, ALLOC_NAMES)
    elif which == "with_variance":
        kw["with_variance"], exp = pick(rng, [("'yes'", "either"), ("None", "either"), ("False", "ok")])
    elif which == "actuator_time_constant":
        kw["actuator_time_constant"], exp, _ = num_value(rng, "nonneg", 0.01)
    elif which == "vehicle":
        kw["vehicle"], exp = pick(rng, [("'vp'", "error"), ("uamgpr.AutopilotGains()", "error"), ("uamgpr.VehicleParams(mass=100.0)", "ok"), ("{}", "error")])
    elif which == "gains":
        kw["gains"], exp = pick(rng, [("'g'", "error"), ("uamgpr.VehicleParams()", "error"), ("uamgpr.AutopilotGains()", "ok")])
    elif which == "observer_gain":
        kw["observer_gain"], exp, _ = vec_value(rng, 3, "pos", [10.0, 10.0, 10.0], optional=True)
    elif which == "indi_cutoff_hz":
        kw["controller"] = "'indi'"
        kw["indi_cutoff_hz"], exp, _ = num_value(rng, "pos", 50.0, optional=True)
        if kw["indi_cutoff_hz"] in ("1e+308", "1000000.0", "1000000000000.0", "1.7976931348623157e+308", "18446744073709551616", "9223372036854775808"):
            exp = "error"  # above Nyquist at dt = 1 ms
    elif which == "model_identifier":
        kw["model_identifier"], exp = pick(rng, [("''", "error"), ("'1abc'", "error"), ("'a-b'", "error"), ("'ä'", "error"), ("'a' * 10000", "either"),
                                                 ("'ok_name'", "ok"), ("None", "error"), ("'a\\x00'", "error"), ("'con'", "either")])
    else:
        kw["binary"], exp, tg = pick(rng, [("'missing.so'", "error", ["binary", "missing.so"]), ("'.'", "error", ["binary"]), ("'/dev/null'", "error", ["binary", "/dev/null"]),
                                           ("FIX + '/text.txt'", "error", ["binary", "text.txt"]), ("3", "error", ["binary"]), ("''", "error", ["binary"])])
    if exp in ("ok", "either"):
        tg = tg + ["binary"]  # a valid call may still miss the library: a clear refusal names it
    call = "uamgpr.firmware.fmu.build_fmu(" + ", ".join(f"{k}={v}" for k, v in kw.items()) + ")"
    return (f"build_fmu({which}={kw.get(which, '')[:50]})", snippet(tg, exp, f"""
        import uamgpr.firmware.fmu, zipfile
        FIX = {FIX!r}
        p = {call}
        result = (str(p), zipfile.ZipFile(p).namelist())
        """))


CLI_PATCH = """\
import io, contextlib, uamgpr.cli, uamgpr.study.reproduce as _r, uamgpr.study.survey as _s, uamgpr.campaign as _c
class AcceptedAndStarted(Exception):
    pass
def _stop(*a, **k):
    raise AcceptedAndStarted('the command accepted its arguments and started its work')
_r.reproduce = _stop; _s._job = _stop; _s.summarise = _stop; _s.ProcessPoolExecutor = _stop; _c.Campaign.run = _stop
"""

OUT_PATHS = [("'.'", "error"), ("'d'", "error"), ("FIX + '/devnull'", "error"), ("''", "error"), ("'a\\x00b.npz'", "error"), ("'é✓ü.npz'", "ok"),
             ("'a' * 300 + '.npz'", "error"), ("'new/dir/x.npz'", "either"), ("'x.npz/'", "error"), ("'-'", "either"), ("FIX + '/text.txt/x.npz'", "error"),
             ("'x.npz'", "ok"), ("'x.txt'", "either")]
IN_PATHS = [("'missing.toml'", "error"), ("'/dev/null'", "error"), ("'.'", "error"), ("FIX + '/devnull'", "error"), ("''", "error"), ("'a\\x00b'", "error"),
            ("'é✓.toml'", "error"), ("FIX + '/garbage.bin'", "error"), ("FIX + '/text.txt'", "error"), ("'a' * 300", "error")]


def s_cli(rng):
    cmd = pick(rng, ["simulate"] * 6 + ["scenarios", "reproduce", "reproduce", "study", "study", "campaign run", "campaign run", "campaign example",
                     "campaign table", "campaign replay", "campaign report", "export", "fmu", "upgrade-model", "toplevel"])
    pre = "import shutil\n"
    tg: list[str]
    if cmd == "simulate":
        args = {"SCENARIO": "'case1'", "--out": "'x.npz'", "--duration": "'0.5'"}
        which = pick(rng, ["SCENARIO", "--out", "--plot", "--html", "--ulog", "--controller", "--model", "--seed", "--duration", "--duration", "--allocation", "unknown"])
        if which == "SCENARIO":
            v, exp = pick(rng, IN_PATHS + [("'case9'", "error"), ("'CASE1'", "either"), ("'-x'", "error"), ("FIX + '/scenario.toml'", "ok"), ("'x.toml'", "error")])
        elif which in ("--out", "--plot", "--html", "--ulog"):
            v, exp = pick(rng, OUT_PATHS)
            if which == "--plot":
                v, exp = pick(rng, OUT_PATHS[:5] + [("'x.bmp'", "error"), ("'x'", "error"), ("'x.png'", "ok"), ("'x.svg'", "ok"), ("'.png'", "either")])
            if which == "--html":
                v, exp = pick(rng, OUT_PATHS[:5] + [("'r.html'", "ok"), ("'r.txt'", "either")])
            if which == "--ulog" and v in ("'x.npz'", "'é✓ü.npz'"):
                exp = "either"
        elif which == "--controller":
            v, exp = pick(rng, [("'bogus'", "error"), ("''", "error"), ("'observer'", "ok"), ("'truth'", "ok"), ("'GPR'", "error"), ("'hybrid'", "error")])
        elif which == "--model":
            v = pick(rng, ["[FIX + '/models/roll.json']", "[FIX + '/models/%s.json' % a for a in ('roll', 'pitch', 'yaw')]", "['missing.json'] * 3",
                           "[FIX + '/garbage.bin'] * 3", "[FIX + '/models/roll.json'] * 3", "['.', '.', '.']"])
            exp = "ok" if "a in" in v else "error"
            args["--controller"] = pick(rng, ["'gpr'", "'observer'"])
            if args["--controller"] == "'observer'":
                exp = "either"
        elif which == "--seed":
            v, exp = pick(rng, [("'-1'", "error"), ("'x'", "error"), ("'1.5'", "error"), ("'2147483648'", "error"), ("'1" + "0" * 400 + "'", "error"), ("'3'", "ok")])
            args["--controller"] = "'gpr'"
        elif which == "--duration":
            v, exp = pick(rng, [("'nan'", "error"), ("'inf'", "error"), ("'-1'", "error"), ("'0'", "error"), ("'601'", "error"), ("'1e12'", "error"), ("'x'", "error"),
                                ("'1e-9'", "either"), ("'0x10'", "error"), ("'1_0'", "either"), ("' 1'", "either"), ("'１'", "either"), ("'1e308'", "error"), ("'1" + "0" * 400 + "'", "error")])
        elif which == "--allocation":
            v, exp = pick(rng, [("'bogus'", "error"), ("'pseudo_inverse'", "ok"), ("''", "error")])
        else:
            v, exp = pick(rng, [("'--bogus'", "error"), ("'--out=x.npz'", "either"), ("'--duration'", "error")])
        if which == "unknown":
            argv = f"['simulate', 'case1', '--out', 'x.npz', {v}]"
            tg = ["bogus", "--duration", "--out", "argument", "unrecognized"]
        else:
            if which != "SCENARIO":
                args[which] = v
            else:
                args["SCENARIO"] = v
            parts = ["'simulate'", args.pop("SCENARIO")]
            for k, val in args.items():
                if k == "--model":
                    parts.append(f"'--model', *{val}")
                else:
                    parts += [repr(k), val]
            argv = "[" + ", ".join(parts) + "]"
            tg = [which, which.lstrip("-"), "scenario" if which == "SCENARIO" else which]
            if which in ("--out", "--plot", "--html", "--ulog", "SCENARIO", "--model") and v not in ("''",):
                tg += [v.strip("'").split("/")[-1][:20]] if "FIX" not in v else [v.split("'")[-2].strip("/")]
    elif cmd == "scenarios":
        argv, exp, tg = pick(rng, [("['scenarios']", "ok", []), ("['scenarios', 'extra']", "error", ["extra", "unrecognized"]), ("['list', '--all']", "error", ["--all"])])
    elif cmd == "reproduce":
        which = pick(rng, ["--out", "--seed", "--n-points", "flag"])
        a = {"--out": "'r'", "--seed": "'0'", "--n-points": "'5'"}
        if which == "--out":
            a["--out"], exp = pick(rng, [("FIX + '/devnull'", "error"), ("FIX + '/text.txt'", "error"), ("''", "error"), ("'a\\x00'", "error"), ("'.'", "either"), ("'é✓'", "ok")])
        elif which == "--seed":
            a["--seed"], exp = pick(rng, [("'-1'", "error"), ("'2147483648'", "error"), ("'x'", "error"), ("'1.0'", "error"), ("'nan'", "error"), ("'7'", "ok")])
        elif which == "--n-points":
            a["--n-points"], exp = pick(rng, [("'0'", "error"), ("'257'", "error"), ("'-5'", "error"), ("'1e3'", "error"), ("'50.5'", "error"), ("'1'", "ok"), ("'256'", "ok")])
        else:
            a["--bogus"], exp = "'1'", "error"
        argv = "['reproduce', " + ", ".join(f"{k!r}, {v}" for k, v in a.items()) + ", '--no-figures']"
        tg = [which, which.lstrip("-"), "bogus"]
    elif cmd == "study":
        which = pick(rng, ["--seeds", "--scenarios", "--workers", "--out"])
        a = {"--out": "'s'", "--seeds": "'0-1'", "--scenarios": "'case1'", "--workers": "'1'"}
        if which == "--seeds":
            a[which], exp = pick(rng, [("'5-1'", "error"), ("'-1'", "error"), ("'0-1000000000'", "error"), ("'a,b'", "error"), ("''", "error"), ("','", "error"),
                                       ("'1,1'", "either"), ("'0--1'", "error"), ("'3'", "ok"), ("'2147483648'", "error")])
        elif which == "--scenarios":
            a[which], exp = pick(rng, [("'case9'", "error"), ("''", "either"), ("','", "either"), ("'case1,case1'", "either"), ("'case1,bogus'", "error"), ("'gust'", "ok")])
        elif which == "--workers":
            a[which], exp = pick(rng, [("'0'", "error"), ("'-1'", "error"), ("'x'", "error"), ("'100000'", "either"), ("'2'", "ok"), ("'1.5'", "error")])
        else:
            a[which], exp = pick(rng, [("FIX + '/devnull'", "error"), ("FIX + '/text.txt'", "error"), ("''", "error"), ("'a\\x00'", "error")])
        argv = "['study', " + ", ".join(f"{k!r}, {v}" for k, v in a.items()) + ", '--no-figures']"
        tg = [which, which.lstrip("-")]
        if a[which].startswith("'") and a[which] not in ("''",):
            tg.append(a[which].strip("'"))
            tg += [x for x in a[which].strip("'").split(",") if len(x) >= 3]
    elif cmd == "campaign run":
        which = pick(rng, ["SPEC", "--out", "--workers", "--runs", "--pool", "--scheduler", "--dry-run"])
        a = {"SPEC": "FIX + '/spec.toml'", "--out": "'cdir'"}
        extra = []
        if which == "SPEC":
            a["SPEC"], exp = pick(rng, IN_PATHS + [("FIX + '/scenario.toml'", "error")])
            spec_name = a["SPEC"].split("'")[-2].strip("/") if "'" in a["SPEC"] else ""
        elif which == "--out":
            a["--out"], exp = pick(rng, [("FIX + '/devnull'", "error"), ("FIX + '/text.txt'", "error"), ("''", "error"), ("'a\\x00'", "error"),
                                         ("'store_copy'", "error"), ("'.'", "either")])
            if a["--out"] == "'store_copy'":
                pre += "shutil.copytree(FIX + '/store_other', 'store_copy')\n"
        elif which == "--workers":
            extra, exp = pick(rng, [(["'--workers'", "'0'"], "error"), (["'--workers'", "'-2'"], "error"), (["'--workers'", "'x'"], "error"), (["'--workers'", "'2'"], "ok"),
                                    (["'--workers'", "'1000000'"], "either")])
        elif which == "--runs":
            extra, exp = pick(rng, [(["'--runs'", "'0'"], "error"), (["'--runs'", "'-1'"], "error"), (["'--runs'", "'1e3'"], "error"), (["'--runs'", "'99999999999'"], "error"),
                                    (["'--runs'", "'2'"], "ok")])
        elif which == "--pool":
            extra, exp = pick(rng, [(["'--pool'", "'gpu'"], "error"), (["'--pool'", "'processes'"], "ok")])
        elif which == "--scheduler":
            extra, exp = pick(rng, [(["'--scheduler'", "'tcp://127.0.0.1:1'"], "error"), (["'--scheduler'", "'not a url'"], "error"),
                                    (["'--scheduler'", "'tcp://127.0.0.1:1'", "'--workers'", "'2'"], "error")])
        else:
            extra, exp = pick(rng, [(["'--dry-run'", "'--runs'", "'0'"], "error"), (["'--dry-run'"], "ok")])
        argv = "['campaign', 'run', " + a["SPEC"] + ", '--out', " + a["--out"] + (", " + ", ".join(extra) if extra else "") + "]"
        tg = [which, which.lstrip("-"), "spec", "SPEC"] + [x.strip("'") for x in extra]
        if which == "SPEC" and spec_name:
            tg.append(spec_name)
    elif cmd == "campaign example":
        argv, exp, tg = pick(rng, [("['campaign', 'example']", "ok", []), ("['campaign', 'example', 'x']", "error", ["x", "unrecognized"])])
    elif cmd in ("campaign table", "campaign replay", "campaign report"):
        pre += "shutil.copytree(FIX + '/store', 'st')\n"
        sub = cmd.split()[1]
        if sub == "table":
            argv, exp, tg = pick(rng, [("['campaign', 'table', 'st']", "ok", []), ("['campaign', 'table', 'missing']", "error", ["missing"]),
                                       ("['campaign', 'table', FIX + '/text.txt']", "error", ["text.txt"]), ("['campaign', 'table', 'st', '--format', 'xlsx']", "error", ["--format", "xlsx"]),
                                       ("['campaign', 'table', 'st', '--out', '.']", "error", ["--out", "."]), ("['campaign', 'table', 'st', '--out', FIX + '/devnull']", "error", ["--out", "devnull"]),
                                       ("['campaign', 'table', 'st', '--format', 'parquet', '--out', 't.parquet']", "either", ["parquet", "pyarrow"]),
                                       ("['campaign', 'table', '/dev/null']", "error", ["/dev/null"]), ("['campaign', 'table', '']", "error", ["DIR", "directory", "''"])])
        elif sub == "replay":
            rid, exp = pick(rng, [("'-1'", "error"), ("'99'", "error"), ("'x'", "error"), ("'1" + "0" * 400 + "'", "error"), ("'1.0'", "error"), ("'0'", "ok"), ("'２'", "either")])
            ctl, e2 = pick(rng, [("'baseline'", None), ("'gpr'", "error"), ("'bogus'", "error"), ("''", "error"), ("'observer'", None)])
            out, e3 = pick(rng, [("'r.npz'", None), ("'.'", "error"), ("FIX + '/devnull'", "error")])
            exp = next((e for e in (e2, e3) if e), exp) if exp != "error" else exp
            argv = f"['campaign', 'replay', 'st', {rid}, '--out', {out}, '--controller', {ctl}]"
            tg = ["RUN_ID", "run", rid.strip("'")[:10], "--controller", ctl.strip("'"), "--out", "controller"]
        else:
            argv, exp, tg = pick(rng, [("['campaign', 'report', 'st', '--worst', '0']", "either", ["--worst"]), ("['campaign', 'report', 'st', '--worst', '-1']", "error", ["--worst"]),
                                       ("['campaign', 'report', 'st', '--worst', 'x']", "error", ["--worst"]), ("['campaign', 'report', 'st', '--html', '--replay', '99']", "error", ["--replay", "99"]),
                                       ("['campaign', 'report', 'st', '--html', '--replay', 'x']", "error", ["--replay"]), ("['campaign', 'report', 'st', '--out', FIX + '/text.txt']", "error", ["--out", "text.txt"]),
                                       ("['campaign', 'report', 'st', '--html', '.']", "error", ["--html", "."]), ("['campaign', 'report', 'missing']", "error", ["missing"]),
                                       ("['campaign', 'report', 'st', '--worst', '3']", "either", ["--worst", "--html"]), ("['campaign', 'report', 'st']", "ok", [])])
    elif cmd == "export":
        m = "[FIX + '/models/%s.json' % a for a in ('roll', 'pitch', 'yaw')]"
        argv, exp, tg = pick(rng, [
            (f"['export', *{m}, '--out', 'e']", "ok", []), (f"['export', *{m}, '--out', FIX + '/text.txt']", "error", ["--out", "text.txt"]),
            (f"['export', *{m}, '--out', 'e', '--dtype', 'f16']", "error", ["--dtype", "f16"]), ("['export', FIX + '/models/roll.json', '--out', 'e']", "error", ["MODEL", "model", "three", "3"]),
            ("['export', *[FIX + '/models/roll.json'] * 3, '--out', 'e']", "error", ["axis", "pitch", "roll"]), ("['export', 'a', 'b', 'c', '--out', 'e']", "error", ["a", "'a'"]),
            ("['export', *[FIX + '/garbage.bin'] * 3, '--out', 'e']", "error", ["garbage.bin"]), (f"['export', *{m}, '--out', '']", "error", ["--out"]),
            (f"['export', *{m}, '--out', 'a\\x00']", "error", ["--out", "NUL", "null"]), (f"['export', *{m}]", "error", ["--out"]),
            ("['export', *[FIX + '/models/%s.json' % a for a in ('yaw', 'pitch', 'roll')], '--out', 'e']", "error", ["axis", "yaw", "roll"])])
    elif cmd == "fmu":
        argv, exp, tg = pick(rng, [
            ("['fmu', '--out', 'a.fmu', '--controller', 'observer']", "ok", []), ("['fmu', '--out', 'a.fmu', '--controller', 'observer', '--dt', '0']", "error", ["--dt"]),
            ("['fmu', '--out', 'a.fmu', '--controller', 'indi', '--dt', 'nan']", "error", ["--dt"]), ("['fmu', '--out', 'a.fmu', '--controller', 'indi', '--dt', '-1']", "error", ["--dt"]),
            ("['fmu', '--out', 'a.fmu', '--controller', 'indi', '--dt', '1e308']", "either", ["--dt", "dt"]), ("['fmu', '--out', 'a.fmu']", "error", ["MODEL", "models", "controller"]),
            ("['fmu', '--out', 'a.fmu', '--controller', 'observer', FIX + '/models/roll.json']", "error", ["MODEL", "models", "observer"]),
            ("['fmu', '--out', '.', '--controller', 'observer']", "error", ["--out", "."]), ("['fmu', '--out', FIX + '/devnull', '--controller', 'observer']", "error", ["--out", "devnull"]),
            ("['fmu', '--out', 'a.fmu', '--controller', 'gpr', *['missing.json'] * 3]", "error", ["missing.json"]),
            ("['fmu', '--out', 'a.fmu', *[FIX + '/models/%s.json' % a for a in ('roll', 'pitch', 'yaw')]]", "ok", []),
            ("['fmu', '--out', 'a.fmu', '--controller', 'indi', '--dt', '1e-300']", "either", ["--dt", "dt"])])
    elif cmd == "upgrade-model":
        argv, exp, tg = pick(rng, [
            ("['upgrade-model', FIX + '/models/roll.json', '--out', 'u.json', '--features', 'phi', 'theta', 'psi']", "either", ["version", "3"]),
            ("['upgrade-model', 'missing.json', '--out', 'u.json', '--features', 'phi']", "error", ["missing.json"]),
            ("['upgrade-model', FIX + '/garbage.bin', '--out', 'u.json', '--features', 'phi']", "error", ["garbage.bin"]),
            ("['upgrade-model', FIX + '/models/v2.json', '--out', 'u.json', '--features', 'bogus']", "error", ["bogus", "--features", "features"]),
            ("['upgrade-model', FIX + '/models/v2.json', '--out', 'u.json', '--features', 'phi', 'phi']", "error", ["--features", "features", "phi"]),
            ("['upgrade-model', FIX + '/models/v2.json', '--out', 'u.json', '--features', 'phi']", "error", ["--features", "features"]),
            ("['upgrade-model', FIX + '/models/v2.json', '--out', 'u.json', '--features', 'phi', 'theta', '--axis', 'z']", "error", ["--axis", "z"]),
            ("['upgrade-model', FIX + '/models/v2.json', '--out', 'u.json', '--features', 'phi', 'theta', '--scenario', 'case9']", "error", ["--scenario", "case9"]),
            ("['upgrade-model', FIX + '/models/v2.json', '--out', '.', '--features', 'phi', 'theta']", "error", ["--out", "."]),
            ("['upgrade-model', FIX + '/models/v2.json', '--out', 'u.json', '--features', 'phi', 'theta']", "ok", []),
            ("['upgrade-model', FIX + '/models/v2.json', '--out', 'u.json']", "error", ["--features"])])
    else:
        argv, exp, tg = pick(rng, [("[]", "error", ["command", "required", "usage"]), ("['bogus']", "error", ["bogus"]), ("['--version']", "ok", []),
                                   ("['simulate']", "error", ["SCENARIO", "--out"]), ("['\\x00']", "error", ["invalid choice", "\\x00"]), ("['simulate', '--help']", "ok", []),
                                   ("['campaign']", "error", ["command", "run", "required"])])
    return (f"cli {cmd}: {argv[:140]}", snippet(tg, exp, f"FIX = {FIX!r}\n" + pre + CLI_PATCH + textwrap.dedent(f"""
        _err, _out = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stderr(_err), contextlib.redirect_stdout(_out):
                _code = uamgpr.cli.main({argv})
        except SystemExit as _e:
            _code = _e.code
        CLI = True
        result = {{'exit': _code, 'stderr': _err.getvalue(), 'stdout': _out.getvalue()[-2000:]}}
        """)))


# ---------------------------------------------------------------------------- the C ABI

#: The C ABI's shared library (cargo build --release -p uam-ffi; make_fixtures builds it).
FFI_LIBRARY = HERE.parents[1] / "target" / "release" / "libuam_ffi.so"

#: ctypes mirrors of crates/uam-ffi/include/uamgpr.h, a valid configuration from the
#: fixture models (their parts, feature codes, vehicle, gains and SHA-256, as `uamgpr
#: export` writes them), two storages initialised from it (``ap`` and its twin ``twin``)
#: and ``check``, which raises ContractViolation when the library breaks its documented
#: contract (the status, the safe output, an unchanged state: the twin, which never sees
#: the hostile call, must then step bit for bit as ``ap``).
CABI_SETUP = """\
import ctypes as C
from uamgpr.learn.integrity import core_parts, data_hash
class ContractViolation(Exception):
    pass
LIB = C.CDLL(FFI)
D, U32, P = C.c_double, C.c_uint32, C.POINTER(C.c_double)
class Vehicle(C.Structure):
    _fields_ = [("mass", D), ("inertia", D * 3), ("arm", D * 2), ("actuator_time_constant", D), ("thrust_max", D),
                ("coaxial_efficiency", D), ("torque_coefficient", D), ("gravity", D)]
class Gains(C.Structure):
    _fields_ = [("tau_outer", D * 3), ("tau_inner", D * 3)]
class Model(C.Structure):
    _fields_ = [("n", U32), ("dim", U32), ("kernel", U32), ("inputs", P), ("cholesky_factor", P), ("alpha", P),
                ("length_scales", P), ("input_offset", P), ("input_scale", P), ("signal_variance", D),
                ("noise_variance", D), ("jitter", D), ("output_offset", D), ("output_scale", D)]
class Config(C.Structure):
    _fields_ = [("abi_version", U32), ("num_features", U32), ("features", U32 * 8), ("with_variance", U32),
                ("allocation", U32), ("feature_actuator_time_constant", D), ("vehicle", Vehicle), ("gains", Gains),
                ("models", Model * 3), ("sha256", C.c_uint8 * 32)]
class Measurement(C.Structure):
    _fields_ = [("euler", D * 3), ("rates", D * 3), ("velocity", D * 3)]
class Output(C.Structure):
    _fields_ = [("throttle", D * 8), ("estimate", D * 3), ("estimate_variance", D * 3), ("rate_command", D * 3),
                ("moment_command", D * 3), ("thrust_command", D)]
WORDS = 16896
Storage = C.c_uint64 * WORDS
for name, res in (("uamgpr_init", C.c_int32), ("uamgpr_step", C.c_int32), ("uamgpr_reset", C.c_int32),
                  ("uamgpr_set_rotor_health", C.c_int32), ("uamgpr_is_initialised", C.c_uint32),
                  ("uamgpr_status_message", C.c_char_p), ("uamgpr_abi_version", C.c_uint32)):
    getattr(LIB, name).restype = res
LIB.uamgpr_step.argtypes = [C.c_void_p, C.c_void_p, C.c_void_p, D, D, C.c_void_p]
LIB.uamgpr_status_message.argtypes = [C.c_int32]
KEEP = []
def array(values):
    values = np.asarray(values, dtype=np.float64).ravel().tolist()
    a = (D * max(len(values), 1))(*values)
    KEEP.append(a)
    return C.cast(a, P)
models = [uamgpr.GaussianProcess.load(FIX + "/models/%s.json" % a) for a in ("roll", "pitch", "yaw")]
ctx = models[0].context_
parts = [core_parts(m, "float64") for m in models]
def config():
    c = Config()
    c.abi_version = LIB.uamgpr_abi_version()
    codes = ctx.feature_codes
    c.num_features = len(codes)
    for k, code in enumerate(codes):
        c.features[k] = code
    c.with_variance, c.allocation, c.feature_actuator_time_constant = 1, 1, 0.0
    v = ctx.vehicle
    c.vehicle = Vehicle(v.mass, (D * 3)(*v.inertia), (D * 2)(*v.arm), v.actuator_time_constant, v.thrust_max,
                        v.coaxial_efficiency, v.torque_coefficient, v.gravity)
    g = ctx.gains
    c.gains = Gains((D * 3)(*g.tau_outer), (D * 3)(*g.tau_inner))
    for k, q in enumerate(parts):
        kernel = {"isotropic": 0, "ard": 1}[q["kernel"]]
        c.models[k] = Model(q["n"], q["dim"], kernel, array(q["inputs"]), array(q["cholesky_factor"]),
                            array(q["alpha"]), array(q["length_scales"]), array(q["input_offset"]),
                            array(q["input_scale"]), q["signal_variance"], q["noise_variance"], q["jitter"],
                            q["output_offset"], q["output_scale"])
    digest = bytes.fromhex(data_hash(parts, codes, "float64"))
    c.sha256 = (C.c_uint8 * 32)(*digest)
    return c
def measurement(euler=(0.05, -0.05, 0.0), rates=(0.1, 0.0, -0.1), velocity=(1.0, 0.0, 0.0)):
    return Measurement((D * 3)(*euler), (D * 3)(*rates), (D * 3)(*velocity))
COMMAND = (D * 3)(0.1, 0.1, 0.0)
def step(storage, m=None, command=COMMAND, time=0.0, dt=0.001):
    out = Output()
    status = LIB.uamgpr_step(storage, C.byref(m if m is not None else measurement()), command, time, dt, C.byref(out))
    return status, out
def throttles(out):
    return list(out.throttle)
def initialised():
    s = Storage()
    status = LIB.uamgpr_init(s, C.byref(config()))
    if status != 0:
        raise ContractViolation("the fixture configuration was refused: %d %s" % (status, LIB.uamgpr_status_message(status)))
    return s
def check(ok, what):
    if not ok:
        raise ContractViolation(what)
ap, twin = initialised(), initialised()
first = step(ap, time=0.0)[1]
check(throttles(first) == throttles(step(twin, time=0.0)[1]), "two identical inits step differently")
"""


def _cabi(targets, body: str, tail: str = "") -> str:
    code = textwrap.dedent(body).strip() + "\n" + textwrap.dedent(tail).strip() + "\n"
    return snippet(targets, "ok", f"FIX = {FIX!r}\nFFI = {str(FFI_LIBRARY)!r}\n" + CABI_SETUP + code)


def s_c_abi(rng):
    """The C ABI through ctypes: each hostile call must return its documented status, leave
    the documented safe output (throttles at the last valid command, all zero on storage
    that is not initialised), and leave the state as it was (the twin steps bit for bit
    as the autopilot after it). A broken contract is silent garbage; a crash is a crash."""
    kind = pick(rng, ["uninitialised", "garbage", "null", "misaligned", "init", "init", "init", "step", "step", "step",
                      "health", "health", "message", "reset"])
    after_error = """
        s, o = step(ap, time=0.002)
        s2, o2 = step(twin, time=0.002)
        check(s == 0 and throttles(o) == throttles(o2), "the state changed on an error: the next step differs from the twin's")
        result = {"status": status}
        """
    if kind in ("uninitialised", "garbage"):
        fill = "0" if kind == "uninitialised" else f"__import__('random').Random({rng.randrange(10**6)}).getrandbits(64)"
        return (f"C ABI step on {kind} storage", _cabi(["storage"], f"""
            bad = Storage(*[{fill} for _ in range(WORDS)])
            check(LIB.uamgpr_is_initialised(bad) == 0, "is_initialised says 1 for {kind} storage")
            status, out = step(bad)
            check(status == 4, "step on {kind} storage returned %d, not NOT_INITIALISED (4)" % status)
            check(throttles(out) == [0.0] * 8, "the throttles of storage that is not initialised are not all zero")
            check(LIB.uamgpr_reset(bad) == 4 and LIB.uamgpr_set_rotor_health(bad, (D * 8)(*[1.0] * 8)) == 4,
                  "reset / set_rotor_health on {kind} storage is not NOT_INITIALISED")
            result = {{"status": status}}
            """))
    if kind == "null":
        which = pick(rng, ["storage", "measurement", "command", "out", "health", "config", "init storage"])
        lines = []
        if which == "out":
            lines.append("status = LIB.uamgpr_step(ap, C.byref(measurement()), COMMAND, 0.001, 0.001, None)")
        elif which in ("storage", "measurement", "command"):
            args = {"storage": "None, C.byref(measurement()), COMMAND", "measurement": "ap, None, COMMAND",
                    "command": "ap, C.byref(measurement()), None"}[which]
            lines += ["out = Output()", f"status = LIB.uamgpr_step({args}, 0.001, 0.001, C.byref(out))"]
        elif which == "health":
            lines.append("status = LIB.uamgpr_set_rotor_health(ap, None)")
        elif which == "config":
            lines.append("status = LIB.uamgpr_init(Storage(), None)")
        else:
            lines.append("status = LIB.uamgpr_init(None, C.byref(config()))")
        lines.append(f'check(status == 1, "a null {which} returned %d, not NULL_POINTER (1)" % status)')
        if which in ("measurement", "command"):
            lines.append(f'check(throttles(out) == throttles(first), "a null {which} did not give the throttles at the last '
                         'valid command")')
        tail = after_error if which not in ("config", "init storage") else 'result = {"status": status}'
        return (f"C ABI null {which}", _cabi([which], "\n".join(lines), tail))
    if kind == "misaligned":
        fn = pick(rng, ["init", "step", "reset", "health"])
        call = {"init": "LIB.uamgpr_init(odd, C.byref(config()))", "step": "LIB.uamgpr_step(odd, C.byref(measurement()), COMMAND, 0.0, 0.001, C.byref(Output()))",
                "reset": "LIB.uamgpr_reset(odd)", "health": "LIB.uamgpr_set_rotor_health(odd, (D * 8)(*[1.0] * 8))"}[fn]
        return (f"C ABI misaligned storage ({fn})", _cabi(["storage"], f"""
            raw = (C.c_uint8 * (8 * WORDS + 16))()
            odd = C.c_void_p(C.addressof(raw) + (8 - C.addressof(raw) % 8) % 8 + {pick(rng, [1, 2, 4])})
            status = {call}
            check(status == 2, "misaligned storage returned %d, not MISALIGNED (2)" % status)
            result = {{"status": status}}
            """))
    if kind == "init":
        edit, want = pick(rng, [
            ("c.abi_version = 0", "3"), ("c.abi_version = 2", "3"), ("c.abi_version = 2**32 - 1", "3"),
            ("c.num_features = 0", "5"), ("c.num_features = 9", "5"), ("c.num_features = 2", "5"),
            ("c.features[0] = 18", "5"), ("c.features[1] = 2**32 - 1", "5"), ("c.allocation = 2", "5"),
            ("c.models[1].kernel = 2", "5"), ("c.models[0].n = 0", "5"), ("c.models[2].n = 65", "5"),
            ("c.models[0].dim = 0", "5"), ("c.models[0].dim = 9", "5"), ("c.models[1].dim = 2", "5"),
            ("c.feature_actuator_time_constant = float('nan')", "5"), ("c.feature_actuator_time_constant = -1.0", "5"),
            ("c.vehicle.mass = -1.0", "7"), ("c.vehicle.mass = float('nan')", "7"), ("c.vehicle.mass = 5e-324", "7"),
            ("c.vehicle.gravity = 1e308", "7"), ("c.vehicle.inertia[1] = 0.0", "7"), ("c.vehicle.coaxial_efficiency = 1.5", "7"),
            ("c.gains.tau_inner[2] = 0.0", "7"), ("c.gains.tau_outer[0] = float('inf')", "7"), ("c.gains.tau_inner[0] = 5e-324", "7"),
            ("c.models[0].alpha[0] = float('nan')", "6 15"), ("c.models[1].length_scales[0] = -1.0", "6 15"),
            ("c.models[2].input_scale[0] = 0.0", "6 15"), ("c.models[0].cholesky_factor[0] *= 1.0 + 2**-40", "6 15"),
            ("c.models[1].signal_variance = -1.0", "6 15"), ("c.models[2].jitter = float('inf')", "6 15"),
            ("c.sha256[5] ^= 1", "15"), ("c.models[0].alpha[3] += 1e-300", "15"), ("c.models[1].inputs = None", "1"),
            ("c.models[2].alpha = None", "1"),
        ])
        return (f"C ABI init with {edit}", _cabi(["config"], f"""
            c = config()
            {edit}
            s = Storage()
            status = LIB.uamgpr_init(s, C.byref(c))
            check(status in ({want.replace(' ', ', ')},), "init with {edit!s} returned %d, not {want}" % status)
            check(LIB.uamgpr_is_initialised(s) == 0, "a refused init left the storage initialised")
            s2, out = step(s)
            check(s2 == 4 and throttles(out) == [0.0] * 8, "a refused init's storage steps (%d)" % s2)
            result = {{"status": status}}
            """))
    if kind == "step":
        nan, inf, huge = "float('nan')", "float('inf')", "1e308"
        edit, want = pick(rng, [
            (f"m = measurement(euler=(0.0, {nan}, 0.0))", "8"), (f"m = measurement(rates=({inf}, 0.0, 0.0))", "8"),
            (f"m = measurement(velocity=(0.0, 0.0, -{inf}))", "8"), ("m = measurement(euler=(1.5, 0.0, 0.0))", "11"),
            ("m = measurement(euler=(0.0, -1.49, 0.0))", "11"), (f"m = measurement(rates=(0.0, 0.0, {huge}))", "8 12"),
            (f"command = (D * 3)({nan}, 0.0, 0.0)", "9"), (f"command = (D * 3)(0.0, {inf}, 0.0)", "9"),
            (f"command = (D * 3)({huge}, 0.0, 0.0)", "9 12"), (f"time = {nan}", "10"), (f"time = -{inf}", "10"),
            ("dt = 0.0", "10"), ("dt = -0.001", "10"), (f"dt = {nan}", "10"), (f"dt = {inf}", "10"),
        ])
        return (f"C ABI step with {edit}", _cabi(["measurement", "command", "time", "dt"], f"""
            m, command, time, dt = measurement(), COMMAND, 0.001, 0.001
            {edit}
            out = Output()
            status = LIB.uamgpr_step(ap, C.byref(m), command, time, dt, C.byref(out))
            check(status in ({want.replace(' ', ', ')},), "step with {edit!s} returned %d, not {want}" % status)
            check(throttles(out) == throttles(first), "an error's throttles are not those of the last valid command")
            rest = [*out.estimate, *out.estimate_variance, *out.rate_command, *out.moment_command, out.thrust_command]
            check(rest == [0.0] * 13, "an error's other outputs are not zero: %r" % rest)
            """, after_error))
    if kind == "health":
        values, want = pick(rng, [("[float('nan')] + [1.0] * 7", "14"), ("[1.0] * 7 + [-0.1]", "14"), ("[1.5] + [1.0] * 7", "14"),
                                  ("[0.0] * 8", "14"), ("[0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0]", "14 0"),
                                  ("[1.0] * 8", "0"), ("[1.0, 0.0] + [1.0] * 6", "0")])
        return (f"C ABI set_rotor_health({values})", _cabi(["health"], f"""
            status = LIB.uamgpr_set_rotor_health(ap, (D * 8)(*{values}))
            check(status in ({want.replace(' ', ', ')},), "set_rotor_health({values}) returned %d, not {want}" % status)
            if status == 0:
                LIB.uamgpr_set_rotor_health(twin, (D * 8)(*{values}))
            """, after_error))
    if kind == "message":
        code = pick(rng, [0, 1, 8, 15, 16, -1, 2**31 - 1, -(2**31), 255])
        return (f"C ABI status_message({code})", _cabi(["status"], f"""
            text = LIB.uamgpr_status_message({code})
            check(isinstance(text, bytes) and text.isascii() and 0 < len(text) < 200, "no readable message for {code}: %r" % text)
            check(({code} in range(16)) != (text == b"unknown status"), "status {code}'s message is %r" % text)
            result = {{"message": text.decode()}}
            """))
    return ("C ABI reset then step", _cabi(["reset"], """
        status = LIB.uamgpr_reset(ap)
        check(status == 0 and LIB.uamgpr_reset(twin) == 0, "reset of an initialised storage returned %d" % status)
        check(LIB.uamgpr_reset(None) == 1, "reset(NULL) is not NULL_POINTER")
        """, after_error))


SURFACES = {
    "vehicle_params": s_vehicle_params,
    "autopilot_gains": s_gains,
    "autopilot_ctor": s_autopilot_ctor,
    "autopilot_step": s_autopilot_step,
    "allocator": s_allocator,
    "estimator_ctor": s_estimator_ctor,
    "estimator_methods": s_estimator_methods,
    "gp_fit": s_gp_fit,
    "gp_predict": s_gp_predict,
    "gp_load": s_gp_load,
    "scenario_with_simulate": s_scenario_with,
    "scenario_ctor": s_scenario_ctor,
    "conditions": s_conditions,
    "scenario_toml": s_scenario_toml,
    "campaign_toml": s_campaign,
    "gym": s_gym,
    "fmu": s_fmu,
    "cli": s_cli,
    "c_abi": s_c_abi,
}
WEIGHTS = {"cli": 2.0, "conditions": 1.5, "scenario_toml": 1.3, "gp_load": 1.2}

# ============================================================================ fixtures


def make_fixtures(fix: Path) -> None:
    import numpy as np

    if not FFI_LIBRARY.exists():  # the C ABI surface's library
        subprocess.run(["cargo", "build", "--quiet", "--release", "-p", "uam-ffi"], cwd=HERE.parents[1], check=True)

    import uamgpr
    from uamgpr.campaign import EXAMPLE_SPEC

    fix.mkdir(parents=True, exist_ok=True)
    (fix / "models").mkdir(exist_ok=True)
    rng = np.random.default_rng(0)
    X = rng.normal(size=(10, 3)) * 0.1
    for k, axis in enumerate(("roll", "pitch", "yaw")):
        if not (fix / "models" / f"{axis}.json").exists():
            ctx = uamgpr.TrainingContext(("phi", "theta", "psi"), uamgpr.VehicleParams(), uamgpr.AutopilotGains(), axis)
            gp = uamgpr.GaussianProcess(optimize=False).fit(X, np.sin(X[:, k] * 10), context=ctx)
            gp.save(fix / "models" / f"{axis}.json")
    # an upgradable file: the v3 payload without its context, written as format version 2
    # (best effort: if the package refuses it, the CLI cases on it are still hostile inputs)
    raw = (fix / "models" / "roll.json").read_bytes()
    head, body = raw.split(b"\n", 1)
    p = json.loads(body)
    p.pop("context", None)
    p.pop("data_sha256", None)
    b = json.dumps(p, sort_keys=True, separators=(",", ":")).encode() + b"\n"
    import hashlib

    h = {"bytes": len(b), "format": "uamgpr.GaussianProcess", "sha256": hashlib.sha256(b).hexdigest(), "version": 2}
    (fix / "models" / "v2.json").write_bytes(json.dumps(h, sort_keys=True).encode() + b"\n" + b)
    (fix / "garbage.bin").write_bytes(bytes(range(256)) * 64)
    (fix / "text.txt").write_text("just some text\n")
    (fix / "empty.json").write_bytes(b"")
    dn = fix / "devnull"
    if not dn.exists():
        try:
            os.mknod(dn, 0o666 | __import__("stat").S_IFCHR, os.makedev(1, 3))
        except OSError:  # not root: a FIFO is another non-regular file
            os.mkfifo(dn)
    (fix / "scenario.toml").write_text(uamgpr.scenarios.get("case1").with_(duration=0.5).to_toml())
    spec = EXAMPLE_SPEC.replace("runs = 200", "runs = 3")
    (fix / "spec.toml").write_text(spec)
    small = spec.replace('controllers = ["baseline", "observer", "gpr"]', 'controllers = ["baseline", "observer"]')
    (fix / "spec_small.toml").write_text(small)
    other = small.replace("seed = 2026", "seed = 7")
    (fix / "spec_other.toml").write_text(other)
    import contextlib
    import io

    import uamgpr.cli

    for name, sp in (("store", "spec_small.toml"), ("store_other", "spec_other.toml")):
        if not (fix / name / "campaign.sqlite").exists():
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
                code = uamgpr.cli.main(["campaign", "run", str(fix / sp), "--out", str(fix / name), "--no-progress"])
            if code != 0:
                raise SystemExit(f"fixture campaign {name} failed: {code}")


# ============================================================================ running

ABORT_MARKERS = ("panicked at", "PanicException", "memory allocation of", "fatal runtime error", "Rust cannot catch", "thread caused non-unwinding panic")
FOREIGN = ("numpy", "json", "tomllib", "bokeh", "matplotlib", "zipfile", "argparse", "scipy", "gymnasium", "sqlite3", "pathlib", "shutil",
           "tempfile", "os", "re", "decimal", "fractions", "importlib", "_pytest", "io", "csv")


def run_one(idx: int, surface: str, desc: str, src: str, workdir: Path, timeout: float, mem: int) -> dict:
    d = workdir / "scratch" / f"c{idx:05d}"
    d.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", RAYON_NUM_THREADS="2",
               MPLBACKEND="Agg", PYTHONFAULTHANDLER="1", PYTHONWARNINGS="ignore", RUST_BACKTRACE="0")
    t0 = time.perf_counter()
    rec = {"idx": idx, "surface": surface, "description": desc, "snippet": src}
    try:
        p = subprocess.Popen([sys.executable, "-c", CHILD_HARNESS, str(mem)], cwd=d, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, start_new_session=True)
        try:
            out, err = p.communicate(src.encode(), timeout=timeout)
            rec["returncode"] = p.returncode
            rec["timeout"] = False
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            out, err = p.communicate()
            rec["returncode"] = p.returncode
            rec["timeout"] = True
    finally:
        rec["seconds"] = round(time.perf_counter() - t0, 3)
        shutil.rmtree(d, ignore_errors=True)
    text = out.decode("utf-8", "replace")
    rec["stderr"] = err.decode("utf-8", "replace")[-4000:]
    outcome = None
    for line in text.splitlines():
        if line.startswith("@@OUTCOME@@ "):
            try:
                outcome = json.loads(line[len("@@OUTCOME@@ "):])
            except json.JSONDecodeError:
                outcome = None
    rec["outcome"] = outcome
    rec["class"], rec["reason"] = classify(rec)
    return rec


def _targets_and_expect(src: str) -> tuple[list[str], str]:
    g: dict = {}
    for line in src.splitlines():
        if line.startswith("TARGETS = ") or line.startswith("EXPECT = "):
            exec(line, g)
    return list(g.get("TARGETS", [])), g.get("EXPECT", "either")


def _names(text: str, targets: list[str]) -> str | None:
    import re

    low = text.lower()
    for t in targets:
        if not t:
            continue
        if text.startswith((t + " ", t + ":")):
            return t
        if len(t) < 3:
            # a short target (X, y, '.', 'd') must stand alone or be quoted, not be any letter of the text
            if re.search(rf"(?<![A-Za-z0-9_]){re.escape(t)}(?![A-Za-z0-9_])", text) and (t.isalnum() or f"'{t}'" in text or f'"{t}"' in text):
                return t
            continue
        for form in {t, t.replace("_", "-"), t.replace("-", "_"), t.lstrip("-")}:
            if form and form.lower() in low:
                return t
    return None


def classify(rec: dict) -> tuple[str, str]:
    targets, expect = _targets_and_expect(rec["snippet"])
    rec["expect"] = expect
    err = rec.get("stderr", "")
    o = rec.get("outcome")
    cli_err = (o or {}).get("cli", {}).get("stderr", "") if o and not o.get("raised") else ""
    if rec["timeout"]:
        return "hang", f"no result within the timeout ({rec['seconds']} s)"
    for m in ABORT_MARKERS:
        if m in err or m in cli_err:
            return "abort", f"{m!r} in stderr"
    if o and o.get("raised"):
        mro = o.get("mro", [])
        if any(c.endswith("PanicException") for c in mro):
            return "abort", "PanicException (a Rust panic) raised"
        if any(c == "builtins.MemoryError" for c in mro):
            return "abort", "MemoryError"
    rc = rec["returncode"]
    if rc is not None and rc < 0:
        return "crash", f"killed by signal {-rc} ({signal.Signals(-rc).name if -rc in signal.valid_signals() else '?'})"
    if o is None:
        return "crash", f"exit status {rc} without an outcome line (non-Python exit)"
    if not o.get("raised"):
        if o.get("cli") is not None:
            c = o["cli"]
            code = c.get("exit")
            if code in (0, None):
                if expect == "error":
                    return "silent_garbage", "invalid CLI argument accepted (exit 0)"
                return "clear", "accepted (exit 0)"
            msg = c.get("stderr", "")
            if "Traceback (most recent call last)" in msg:
                return "unclear", "the CLI printed a traceback"
            if "internal error" in msg.lower():
                return "unclear", "'internal error'"
            hit = _names(msg, targets) if targets else "(no target)"
            if hit:
                return "clear", f"exit {code}, names {hit!r}"
            return "unclear", f"exit {code}, message names none of {targets}"
        if o.get("nonfinite"):
            return "silent_garbage", f"non-finite in the result: {o['nonfinite']}"
        if expect == "error":
            return "silent_garbage", "invalid input accepted without an error"
        return "clear", "accepted, finite result"
    # an exception
    typ = o.get("type", "")
    mro = o.get("mro", [])
    if typ.endswith("ContractViolation"):  # the C ABI broke its documented contract (s_c_abi)
        return "silent_garbage", f"C ABI contract broken: {o.get('message')}"
    if typ.endswith("AcceptedAndStarted"):
        if expect == "error":
            return "silent_garbage", "invalid CLI argument accepted: the command started its work"
        return "clear", "accepted (the command started its work)"
    msg = o.get("message") or ""
    notes = " ".join(o.get("notes") or [])
    field = o.get("field")
    if "internal error" in (msg + notes).lower():
        return "unclear", "'internal error' in the message"
    is_ours = any(c.startswith("uamgpr.errors.") for c in mro)
    inner = o.get("innermost") or ""
    if not is_ours and inner and "<snippet>" not in inner and "/uamgpr/" not in inner:
        mod = inner
        for part in FOREIGN:
            if f"/{part}/" in inner or inner.endswith(f"/{part}.py"):
                mod = part
                break
        return "unclear", f"{typ} raised from inside {mod} ({inner.rsplit('/', 2)[-2:]})"
    if expect != "error" and any(c.endswith(("DivergenceError", "SingularityError")) for c in mro) and "(at t = " in msg:
        return "clear", f"flight outcome of an accepted (valid or absurd) input: {typ.rsplit('.', 1)[-1]}"
    if typ == "builtins.SystemExit":
        return ("clear", "SystemExit 0") if o.get("exit_code") in (0, None) else ("unclear", f"SystemExit {o.get('exit_code')}")
    if is_ours and any(c.endswith("ParameterError") for c in mro):
        if not field:
            return "unclear", "ParameterError without a field"
        hit = field if field in targets else _names(field + " " + msg, targets)
        if not hit:  # a field that is the tail of the argument's name (indi_cutoff_hz -> cutoff_hz)
            hit = next((t for t in targets if len(field) >= 3 and t.endswith("_" + field)), None)
        if hit:
            return "clear", f"ParameterError field {field!r} names {hit!r}"
        return "unclear", f"ParameterError field {field!r} names none of {targets}"
    hit = _names(msg + " " + notes, targets)
    if hit:
        return "clear", f"{typ.rsplit('.', 1)[-1]} names {hit!r}"
    return "unclear", f"{typ.rsplit('.', 1)[-1]} names none of {targets}"


def generate(n: int, seed: int) -> list[tuple[int, str, str, str]]:
    names = list(SURFACES)
    weights = [WEIGHTS.get(s, 1.0) for s in names]
    out = []
    for i in range(n):
        rng = random.Random(f"{seed}:{i}")
        surface = rng.choices(names, weights)[0]
        desc, src = SURFACES[surface](rng)
        out.append((i, surface, desc, src))
    return out


# ============================================================================ report

CLASSES = ["crash", "hang", "abort", "silent_garbage", "unclear", "clear"]


def _outcome_text(r: dict) -> str:
    o = r.get("outcome") or {}
    if r["timeout"]:
        return f"timeout after {r['seconds']} s"
    if not o:
        return f"returncode {r['returncode']}; stderr tail:\n{r.get('stderr', '')[-1500:]}"
    if o.get("raised"):
        s = f"{o.get('type')}: {o.get('message', '')[:800]}"
        if o.get("field") is not None:
            s += f"\n.field = {o.get('field')!r}"
        if o.get("notes"):
            s += f"\n__notes__ = {o.get('notes')}"
        s += f"\ninnermost frame: {o.get('innermost')}"
        return s
    if o.get("cli") is not None:
        c = o["cli"]
        return f"exit {c.get('exit')!r}; stderr: {c.get('stderr', '')[-800:]!r}"
    return f"returned {o.get('result_repr', '')[:300]}\nnon-finite: {o.get('nonfinite')}"


def write_report(results: list[dict], path: Path, elapsed: float, args) -> str:
    by_class = Counter(r["class"] for r in results)
    by_surface: dict[str, Counter] = defaultdict(Counter)
    for r in results:
        by_surface[r["surface"]][r["class"]] += 1
    n = len(results)
    lines = [f"# Hostile-input probe of uamgpr ({n} cases, seed {args.seed}, {args.jobs} jobs)", "",
             f"Total time: {elapsed:.0f} s ({elapsed / 60:.1f} min); timeout {args.timeout} s per case; "
             f"mean {sum(r['seconds'] for r in results) / max(n, 1):.2f} s per subprocess.", "",
             "Target: 0 crashes, 0 hangs, 0 aborts, 0 silent garbage, at most 1 % unclear.", "",
             "| class | count | share |", "|---|---:|---:|"]
    for c in CLASSES:
        lines.append(f"| {c} | {by_class.get(c, 0)} | {100 * by_class.get(c, 0) / max(n, 1):.2f} % |")
    lines += ["", "## Per surface", "", "| surface | n | " + " | ".join(CLASSES) + " | refused valid |", "|---|---:|" + "---:|" * (len(CLASSES) + 1)]
    for s in SURFACES:
        c = by_surface.get(s, Counter())
        rv = sum(1 for r in results if r["surface"] == s and r.get("expect") == "ok" and (r.get("outcome") or {}).get("raised")
                 and not r["outcome"].get("type", "").endswith("AcceptedAndStarted") and not r["reason"].startswith("flight outcome"))
        lines.append(f"| {s} | {sum(c.values())} | " + " | ".join(str(c.get(k, 0)) for k in CLASSES) + f" | {rv} |")
    for cls in ("crash", "hang", "abort", "silent_garbage"):
        rs = [r for r in results if r["class"] == cls]
        lines += ["", f"## {cls} ({len(rs)})", ""]
        # group identical reasons per description to keep the list readable, but show every case
        for r in rs:
            lines += [f"### case {r['idx']} [{r['surface']}] {r['description']}", "", f"- reason: {r['reason']}", f"- expect: {r.get('expect')}", "",
                      "```python", r["snippet"].rstrip(), "```", "", "```", _outcome_text(r), "```", ""]
    un = [r for r in results if r["class"] == "unclear"]
    lines += ["", f"## unclear ({len(un)}): up to 30 representative", ""]
    seen: set = set()
    shown = 0
    for r in un:
        key = (r["surface"], r["reason"][:60], ((r.get("outcome") or {}).get("message") or "")[:50])
        if key in seen:
            continue
        seen.add(key)
        lines += [f"### case {r['idx']} [{r['surface']}] {r['description']}", "", f"- reason: {r['reason']}", "",
                  "```python", r["snippet"].rstrip(), "```", "", "```", _outcome_text(r), "```", ""]
        shown += 1
        if shown >= 30:
            break
    rv = [r for r in results if r.get("expect") == "ok" and (r.get("outcome") or {}).get("raised")
          and not r["outcome"].get("type", "").endswith("AcceptedAndStarted") and not r["reason"].startswith("flight outcome")]
    lines += ["", f"## refused valid inputs ({len(rv)}; not a class of the target, listed for review)", ""]
    for r in rv[:40]:
        o = r["outcome"]
        lines.append(f"- case {r['idx']} [{r['surface']}] {r['description']}: {o.get('type')}: {(o.get('message') or '')[:200]}")
    text = "\n".join(lines) + "\n"
    path.write_text(text)
    return text


def main(argv=None) -> int:
    global FIX
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=20.0)
    ap.add_argument("--memory-gb", type=float, default=8.0)
    ap.add_argument("--workdir", default=DEFAULT_WORKDIR)
    ap.add_argument("--results", default="/tmp/hostile_probe_results.jsonl")
    ap.add_argument("--report", default="/tmp/hostile_probe_report_raw.md")
    ap.add_argument("--surfaces", default="", help="comma-separated subset")
    ap.add_argument("--print", dest="print_only", action="store_true", help="print the generated snippets, run nothing")
    ap.add_argument("--replay", metavar="FILE.py", help="run one snippet file through the harness and print its outcome")
    args = ap.parse_args(argv)
    work = Path(args.workdir)
    FIX = str(work / "fixtures")
    mem = int(args.memory_gb * 2**30)
    if args.replay:
        src = Path(args.replay).read_text()
        rec = run_one(0, "replay", args.replay, src, work, args.timeout, mem)
        print(json.dumps({k: rec[k] for k in ("class", "reason", "returncode", "timeout", "seconds", "outcome")}, indent=1))
        print(rec["stderr"][-2000:], file=sys.stderr)
        return 0
    cases = generate(args.cases, args.seed)
    if args.surfaces:
        keep = set(args.surfaces.split(","))
        cases = [c for c in cases if c[1] in keep]
    if args.print_only:
        for i, s, d, src in cases:
            print(f"# --- case {i} [{s}] {d}\n{src}")
        return 0
    make_fixtures(Path(FIX))
    t0 = time.perf_counter()
    results = []
    with open(args.results, "w") as f, cf.ThreadPoolExecutor(args.jobs) as pool:
        futs = [pool.submit(run_one, i, s, d, src, work, args.timeout, mem) for i, s, d, src in cases]
        for k, fut in enumerate(cf.as_completed(futs), 1):
            rec = fut.result()
            results.append(rec)
            f.write(json.dumps(rec) + "\n")
            f.flush()
            if k % 250 == 0 or k == len(futs):
                c = Counter(r["class"] for r in results)
                print(f"[{k}/{len(futs)}] {time.perf_counter() - t0:.0f} s " + " ".join(f"{x}={c.get(x, 0)}" for x in CLASSES), flush=True)
    results.sort(key=lambda r: r["idx"])
    elapsed = time.perf_counter() - t0
    write_report(results, Path(args.report), elapsed, args)
    c = Counter(r["class"] for r in results)
    print(json.dumps({"cases": len(results), "seconds": round(elapsed), **{k: c.get(k, 0) for k in CLASSES}}))
    if Path("/dev/null").is_char_device() is False:  # pragma: no cover - a safety check of the probe itself
        print("WARNING: /dev/null is no longer a character device", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
