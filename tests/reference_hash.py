"""An independent reference of the compensator's SHA-256 byte layout (the module docs of
:mod:`uamgpr.learn.integrity`), with ``hashlib`` and ``struct``: the package computes it
through the core (``_core.data_sha256``), and tests compare the two."""

from __future__ import annotations

import hashlib
import struct
from collections.abc import Sequence
from typing import Any

FORMATS = {"float64": "d", "float32": "f"}


def reference_data_hash(parts: Sequence[dict[str, Any]], codes: Sequence[int], dtype: str = "float64") -> str:
    fmt = FORMATS[dtype]
    h = hashlib.sha256()

    def numbers(values: Sequence[float]) -> None:
        h.update(struct.pack(f"<{len(values)}{fmt}", *values))

    for p in parts:
        h.update(struct.pack("<3I", p["n"], p["dim"], 1 if p["kernel"] == "ard" else 0))
        numbers([v for row in p["inputs"] for v in row])
        numbers(p["cholesky_factor"])
        numbers(p["alpha"])
        numbers(p["length_scales"])
        numbers(p["input_offset"])
        numbers(p["input_scale"])
        numbers([p[k] for k in ("signal_variance", "noise_variance", "jitter", "output_offset", "output_scale")])
    h.update(struct.pack(f"<{len(codes)}I", *codes))
    return h.hexdigest()
