"""Where two threads' time goes in the DEM step, and what the two cores allow.

    python benchmarks/_dem_threads.py [--copies 11] [--steps 1000] [--reps 200]

1. Each pass of a step alone (the force pass, the kick-drift), serial against two threads, on
   a dense resting bed of N = 1 878 k grains (as ``_dem_gains.py``), each called ``--reps``
   times from Python (µs per call, best of 5).
2. The ceiling: the single-thread engine in one process pinned to core 0, then in two
   processes at once pinned to cores 0 and 1 (``os.sched_setaffinity``); ns per
   particle-step of each. Two processes as fast as one mean the cores give ~2x to
   independent work, whatever the threaded pass gets.

Linux only (CPU affinity). A leading underscore: not one of the smoke-tested benchmarks.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _best(f, args, reps: int) -> float:
    f(*args)
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(reps):
            f(*args)
        best = min(best, (time.perf_counter() - t0) / reps * 1e6)
    return best


def passes(copies: int, reps: int) -> None:
    sys.path.insert(0, str(HERE))
    import _dem_gains

    import seisliq.dem.engine as engine_module
    from seisliq.dem.kernels import forces, integrate

    eng = _dem_gains.bed(engine_module, copies, 2)
    eng.step(200)
    b, nb, st, dg, buf = eng.bodies, eng.neighbours, eng.settings, eng.diagnostics, eng.buffers
    lim = (0.5 * st.skin) ** 2
    pab = nb.position_at_build
    rows = [
        ("force pass", (forces.compute_forces, (b, nb, st, dg, 0.01)),
         (forces.compute_forces_parallel, (b, nb, st, dg, buf, 0.01))),
        ("kick-drift", (integrate.kick_drift, (b, pab, 0.0, lim, 0.0)),
         (integrate.kick_drift_parallel, (b, pab, 0.0, lim, 0.0, 2))),
    ]  # fmt: skip
    print(f"passes, N = {eng.n_bodies}, {reps} calls, best of 5; load {os.getloadavg()[0]:.2f}")
    for name, (f1, a1), (f2, a2) in rows:
        one, two = _best(f1, a1, reps), _best(f2, a2, reps)
        print(f"  {name:10s} 1 thread {one:8.1f} µs, 2 threads {two:8.1f} µs: x{one / two:.2f}")


def _child(copies: int, steps: int, cpu: int) -> subprocess.Popen:
    code = (
        f"import sys, time; sys.path.insert(0, {str(HERE)!r}); import _dem_gains;"
        f"import seisliq.dem.engine as E; e = _dem_gains.bed(E, {copies}, 1); e.step(200);"
        f"t0 = time.perf_counter(); e.step({steps});"
        f"print((time.perf_counter() - t0) / (e.n_bodies * {steps}) * 1e9)"
    )
    return subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: os.sched_setaffinity(0, {cpu}),
    )


def ceiling(copies: int, steps: int, rounds: int = 2) -> None:
    print(f"ceiling, N = {1878 * copies}, {steps} steps, single-thread engine, ns/particle-step")
    for _ in range(rounds):
        alone = float(_child(copies, steps, 0).communicate()[0])
        pair = [_child(copies, steps, c) for c in (0, 1)]
        both = [float(p.communicate()[0]) for p in pair]
        ratio = 2 * alone / max(both)
        print(f"  alone {alone:.2f}; two at once {both[0]:.2f}, {both[1]:.2f}: x{ratio:.2f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--copies", type=int, default=11, help="N = 1878 x this (> 0)")
    ap.add_argument("--steps", type=int, default=1000, help="steps per timing (> 0)")
    ap.add_argument("--reps", type=int, default=200, help="calls per pass timing (> 0)")
    a = ap.parse_args(argv)
    for name in ("copies", "steps", "reps"):
        if getattr(a, name) <= 0:
            ap.error(f"--{name} must be > 0, got {getattr(a, name)}")
    if not hasattr(os, "sched_setaffinity") or (os.cpu_count() or 1) < 2:
        print("skipped: needs Linux CPU affinity and two cores")
        return 0
    passes(a.copies, a.reps)
    ceiling(a.copies, a.steps)
    return 0


if __name__ == "__main__":
    sys.exit(main())
