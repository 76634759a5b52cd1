"""Reliability (issue 22): Ctrl-C at a random moment of a ten-million-run dry run, many
times. ``tests/test_interrupt.py`` sends one SIGINT once the plan is being drawn; this
sends it after a further random delay of up to ``--max-delay`` s, ``--trials`` times, and
counts the runs that did not stop within ``--timeout`` s with exit status 130. A run that
hangs has its Python stacks dumped (faulthandler, SIGUSR1) before it is killed.

    python benches/interrupt_stress.py [--trials 100] [--max-delay 0.5] [--timeout 15]
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from uamgpr import campaign as C

#: The CLI, with faulthandler ready to dump every thread's stack on SIGUSR1.
CHILD = ("import faulthandler, signal, sys; faulthandler.register(signal.SIGUSR1, all_threads=True); "
         "from uamgpr.cli import main; sys.exit(main())")  # fmt: skip


def trial(directory: Path, delay: float, timeout: float) -> str | None:
    """One interrupted dry run in ``directory``; None if it stopped as it should, else
    what happened."""
    spec = directory / "s.toml"
    spec.write_text(C.EXAMPLE_SPEC)
    out = directory / "plan"
    argv = ["campaign", "run", str(spec), "--dry-run", "--runs", "10000000", "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-c", CHILD, *argv], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)  # fmt: skip
    while not (out.exists() and any(p.stat().st_size > 0 for p in out.glob(".plan.csv.*.tmp"))):
        if proc.poll() is not None:
            return f"finished before it could be interrupted (exit {proc.returncode})"
        time.sleep(0.01)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGUSR1)
        time.sleep(1.0)
        proc.kill()
        _, err = proc.communicate()
        return f"still running {timeout:g} s after SIGINT; its stacks:\n{err[-4000:]}"
    if proc.returncode != 130:
        return f"exit {proc.returncode}: {err[-1000:]}"
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--max-delay", type=float, default=0.5, help="largest extra delay before SIGINT (s)")
    ap.add_argument("--timeout", type=float, default=15.0, help="how long a run may take to stop (s)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the delays")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    print(f"load average {os.getloadavg()[0]:.2f}; {args.trials} trials")
    failures = 0
    for k in range(args.trials):
        with tempfile.TemporaryDirectory() as d:
            problem = trial(Path(d), rng.uniform(0.0, args.max_delay), args.timeout)
        if problem is not None:
            failures += 1
            print(f"trial {k}: {problem}", flush=True)
    print(f"{failures} of {args.trials} dry runs did not stop cleanly")


if __name__ == "__main__":
    main()
