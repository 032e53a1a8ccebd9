"""Throughput of the closed-form theory on large arrays, against a memory-bound NumPy triad.

Run:  python benchmarks/theory_bench.py [--n 10000000] [--repeat 5] [--smoke]

Both kernels and the triad ``a*b+c`` (two reads, one write, one fresh output array: the same
allocation pattern as the kernels) run on arrays of the same size in the same process; the
ratio time(kernel)/time(triad) is the number to read (target: <= 3). The best of ``--repeat``
runs is kept for each, interleaved so that machine noise hits all of them alike.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from seisliq import seismic, theory


def best_time(func, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - t0)
    return best


def kernels(n: int) -> dict[str, Callable[[], np.ndarray]]:
    """The timed calls by name, on ``n`` random points (seed 0), the triad first."""
    rng = np.random.default_rng(0)
    a, b, c = (rng.random(n) for _ in range(3))
    distance = rng.uniform(0.0, 999.0, n)  # epicentral km, all inside eq 7's domain
    depth = rng.uniform(0.0, 30.0, n)  # H [m]
    dry = rng.uniform(0.0, 10.0, n)  # L [m]

    return {
        "triad a*b+c (baseline)": lambda: a * b + c,
        "magnitude_limit (eq 8), 15 km source": lambda: seismic.magnitude_limit(
            distance, 0.2, 2650.0, depth_km=15.0, errors="nan"
        ),
        "magnitude_limit (eq 8), surface source": lambda: seismic.magnitude_limit(
            distance, 0.2, 2650.0, errors="nan"
        ),
        "gamma_l_dry_layer (eq 3a)": lambda: theory.gamma_l_dry_layer(
            0.2, 2650.0, dry, depth, errors="nan"
        ),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--smoke", action="store_true", help="10^4 points, one repeat (tests)")
    args = parser.parse_args(argv)
    if args.smoke:
        args.n, args.repeat = 10_000, 1
    n = args.n
    cases = kernels(n)
    for func in cases.values():  # warm up (page faults of the first allocation, imports)
        func()
    times = dict.fromkeys(cases, np.inf)
    for _ in range(args.repeat):
        for name, func in cases.items():
            times[name] = min(times[name], best_time(func, 1))
    base = times["triad a*b+c (baseline)"]
    print(f"n = {n:.0e} float64 points, best of {args.repeat}")
    print(f"{'kernel':42s} {'time s':>8s} {'Mpoints/s':>10s} {'ratio to triad':>15s}")
    for name, dt in times.items():
        print(f"{name:42s} {dt:8.4f} {n / dt / 1e6:10.1f} {dt / base:15.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
