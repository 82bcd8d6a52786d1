"""ns per vehicle-derivative of the scalar kernel vs the structure-of-arrays (SIMD) kernel, same run.

Usage::

    python benchmarks/bench_simd.py [--batch 4096] [--pairs 9] [--calls 50] [--config FILE]

The scalar kernel (:func:`auvcli.vehicle.dynamics_numba._kernel` bound to the model by ``rows_of``, one vehicle
per iteration on ``(N, 12)`` rows: today's kernel, kept as the baseline) and the SoA kernel
(:func:`auvcli.vehicle.dynamics_soa.kernel_soa`, Fortran-ordered arrays, vectorised across vehicles) on
the same random states, inputs and currents of the configured vehicle, one thread; timed in pairs in
turn, ``--calls`` calls each, the median over ``--pairs`` pairs. Also the SoA kernel through
:class:`~auvcli.vehicle.dynamics_numba.CompiledDerivative` (``soa=True``) on C-ordered arrays (the layout
copies included), and the largest difference of the rates (of each rate's scale). Not a test: nothing here
asserts a speed.
"""

from __future__ import annotations

import argparse
import os
import platform
import time


def _states(n: int, seed: int = 1):
    import numpy as np

    rng = np.random.default_rng(seed)
    x = np.zeros((n, 12))
    x[:, 0] = rng.uniform(0.2, 2.0, n)
    x[:, 1:6] = rng.uniform(-0.3, 0.3, (n, 5))
    x[:, 6:9] = rng.uniform(-10, 10, (n, 3))
    x[:, 9:11] = rng.uniform(-0.5, 0.5, (n, 2))
    x[:, 11] = rng.uniform(-np.pi, np.pi, n)
    u = np.stack([rng.uniform(-0.35, 0.35, n), rng.uniform(-0.35, 0.35, n), rng.uniform(-100, 160, n)], -1)
    return x, u, rng.uniform(-0.3, 0.3, (n, 3))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=4096)
    ap.add_argument("--pairs", type=int, default=9)
    ap.add_argument("--calls", type=int, default=50)
    ap.add_argument("--config", default=None)
    a = ap.parse_args(argv)

    import numba
    import numpy as np

    from auvcli.config.scenario import load_config
    from auvcli.vehicle import dynamics_numba as dn
    from auvcli.vehicle import dynamics_soa as ds
    from auvcli.vehicle import models
    from auvcli.vehicle.dynamics import compile_model

    numba.set_num_threads(1)
    m = compile_model(load_config(a.config).vehicle.load())
    B = a.batch
    x, u, cur = _states(B)
    C, XS, Minv, MA = dn.pack(m)
    fl = (m.hydrodynamics, m.hydrostatics, m.controls)
    out = np.empty_like(x)
    XF, UF, KF, outF = (np.asfortranarray(v) for v in (x, u, cur, out))
    par = ds.pack_soa(C, XS, Minv, MA)
    cfg = ds.static(XS.shape[1], (0, 1, 1), (True, *fl))
    wrapped = dn.CompiledDerivative(m, soa=True)
    rows = models.for_model(m).rows()
    outC = np.empty_like(x)
    cases = {
        "scalar": lambda: rows.kernel(x, u, cur, C, XS, Minv, MA, *fl, out),
        "soa": lambda: rows.kernel_soa(XF, UF, KF, par, cfg, outF),
        "soa_C_order_copies": lambda: wrapped(x, u, cur, out=outC),
    }
    for f in cases.values():  # compile (or load from the cache) outside the timing
        f()
    err = float(np.max(np.abs(outF - out) / np.abs(out).max(axis=0)))
    ns: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(a.pairs):
        for k, f in cases.items():
            t0 = time.perf_counter()
            for _ in range(a.calls):
                f()
            ns[k].append((time.perf_counter() - t0) / a.calls / B * 1e9)
    med = {k: float(np.median(v)) for k, v in ns.items()}
    ratio = {k: float(np.median(np.array(ns["scalar"]) / np.array(v))) for k, v in ns.items() if k != "scalar"}
    print(f"# Derivative kernel, B = {B}, 1 thread ({platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, numba {numba.__version__}); median of {a.pairs} pairs x {a.calls} calls")
    print("| kernel | ns / vehicle-derivative | scalar / this (median of pair ratios) |")
    print("|---|---|---|")
    for k in cases:
        print(f"| {k} | {med[k]:.1f} | {ratio.get(k, 1.0):.2f} |")
    print(f"\nlargest |soa - scalar| / rate scale: {err:.2g} (target: >= 3x at 1e-12)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
