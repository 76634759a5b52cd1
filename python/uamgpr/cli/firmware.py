"""``uamgpr export``, ``uamgpr fmu`` and ``uamgpr upgrade-model``: models into firmware and
other tools."""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import ParameterError
from ..sim import scenarios
from ._args import check_output_file, finite_float_arg

__all__ = ["add"]


def _export(args: argparse.Namespace) -> int:
    from ..firmware.export import export_compensator

    dtype = {"f64": "float64", "f32": "float32"}[args.dtype]
    header, rust = export_compensator(args.models, args.out, dtype=dtype)
    print(f"wrote {header} and {rust}")
    return 0


def _period_arg(text: str) -> float:
    value = finite_float_arg(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0 (s), got {text!r}")
    return value


def _fmu(args: argparse.Namespace) -> int:
    from ..firmware.fmu import build_fmu

    models = args.models
    controller = args.controller
    if len(models) not in (0, 3):
        raise ParameterError("MODEL", f"files: give three (p, q, r) for gpr, or none for --controller observer or "
                             f"indi; got {len(models)}")  # fmt: skip
    if controller is None:
        if not models:
            raise ParameterError("MODEL", "files: give three (p, q, r) for the gpr controller, or "
                                 "--controller observer or indi, which fly no models")  # fmt: skip
        controller = "gpr"
    if controller == "gpr" and not models:
        raise ParameterError("--controller", "gpr needs three model files (p, q, r)")
    if controller != "gpr" and models:
        raise ParameterError("--controller", f"{controller} flies no models: give no MODEL")
    out = check_output_file(args.out, "--out")
    if out.suffix != ".fmu":
        raise ParameterError("--out", f"{args.out!r}: an FMU's file name ends in .fmu")
    path = build_fmu(out, models or None, controller=controller, dt=args.dt)
    print(f"wrote {path} (FMI 2.0 co-simulation FMU, {controller} controller, step {args.dt:g} s)")
    return 0


def _upgrade_model(args: argparse.Namespace) -> int:
    from ..learn.gp import GaussianProcess
    from ..learn.model_file import TrainingContext
    from ..sim.scenario import Scenario

    if args.scenario is None:
        scenario = Scenario()
    elif args.scenario.lower().endswith(".toml"):
        scenario = Scenario.from_toml(args.scenario)
    else:
        scenario = scenarios.get(args.scenario)
    context = TrainingContext(tuple(args.features), scenario.vehicle, scenario.gains, args.axis)
    out = check_output_file(args.out, "--out")
    GaussianProcess.upgrade_file(args.model, out, context=context)
    print(f"wrote {out} (model file version 3: features {' '.join(args.features)})")
    return 0


def add(sub: Any) -> None:
    """The ``export`` and ``upgrade-model`` commands."""
    p = sub.add_parser(
        "export", help="write three trained GP model files as a C header and a Rust const module",
        description="Write the compensator of three GP model files (p, q, r axes; GaussianProcess.save, format "
        "version 3) as uamgpr_model.h (static const arrays and a UamgprConfig, or UamgprConfigF32 with "
        "--dtype f32, for the C ABI, crates/uam-ffi) and uamgpr_model.rs (const ModelParts for a no_std crate), "
        "with the data's SHA-256. The features, vehicle and gains come from the files, which must agree.",
    )  # fmt: skip
    p.add_argument("models", nargs=3, metavar="MODEL", help="the p, q and r model files, in that order")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    p.add_argument("--dtype", choices=("f64", "f32"), default="f64",
                   help="scalar type of the exported data: double (f64, UamgprConfig) or float (f32, UamgprConfigF32)")  # fmt: skip
    p.set_defaults(func=_export)
    p = sub.add_parser(
        "fmu", help="write the autopilot as an FMI 2.0 co-simulation FMU (Simulink, OpenModelica, Dymola)",
        description="Write the autopilot as an FMI 2.0 co-simulation FMU (docs/fmu.md): with three GP model files "
        "(p, q, r; format version 3) the paper's GPR compensator through the C ABI, the features, vehicle and "
        "gains from the files; with --controller observer or indi and no models, that estimator for the paper's "
        "vehicle and gains. One control step per communication step of --dt. The binary is crates/uam-fmu's "
        "(cargo build --release -p uam-fmu, or $UAMGPR_FMU_BINARY). Written atomically.",
    )  # fmt: skip
    p.add_argument("models", nargs="*", metavar="MODEL", help="the p, q and r model files, in that order (gpr)")
    p.add_argument("--out", required=True, metavar="FILE.fmu", help="the FMU to write")
    p.add_argument("--controller", choices=("gpr", "observer", "indi"),
                   help="the compensation (default gpr with models; observer or indi take none)")  # fmt: skip
    p.add_argument("--dt", type=_period_arg, default=1e-3, metavar="S",
                   help="the control period and the FMU's step (s, default 0.001: the paper's 1 kHz)")  # fmt: skip
    p.set_defaults(func=_fmu)
    p = sub.add_parser(
        "upgrade-model", help="re-save a model file of format version 1 or 2 as version 3",
        description="Re-save a GP model file of an earlier release (format version 1 or 2, which record no "
        "feature names, vehicle or gains) as format version 3, recording them: the features, one per model "
        "input, and the vehicle and gains of --scenario (default: the paper's vehicle and gains, which "
        "uamgpr reproduce and simulate --controller gpr train with). Written atomically.",
    )  # fmt: skip
    p.add_argument("model", metavar="OLD", help="the model file to upgrade")
    p.add_argument("--out", required=True, metavar="NEW", help="the version-3 file to write (may be OLD itself)")
    p.add_argument("--features", nargs="+", required=True, metavar="NAME",
                   help="the model's input features, in order (the paper's: u v w phi theta psi command)")  # fmt: skip
    p.add_argument("--scenario", metavar="NAME_OR_TOML",
                   help="the scenario whose vehicle and gains the training data were flown with")  # fmt: skip
    p.add_argument("--axis", choices=("roll", "pitch", "yaw"),
                   help="the rate axis (p, q, r) whose disturbance the model estimates; export then checks the order")  # fmt: skip
    p.set_defaults(func=_upgrade_model)
    # ---- end of export.
