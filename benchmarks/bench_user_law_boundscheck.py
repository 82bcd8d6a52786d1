"""Benchmark (not a test): the cost of compiling a user's law with ``boundscheck=True`` (trial item 4).

Flies examples/heading_pd.py:HeadingPD on the paper's [simulation] manoeuvre (200 s at dt = 0.05 s), compiled,
for B = 1 and B = 16 runs, with the law's kernel written as shipped (``boundscheck=True``: an index out of
range raises, one line) and with ``boundscheck=False``, in pairs timed in turn (after one warm-up run each,
so compiling is not timed). Prints the median times and the median of the pairs' ratios on / off. Nothing
is asserted; the machine may be shared, so the load average is printed too.

    python benchmarks/bench_user_law_boundscheck.py [--repeat 9]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "heading_pd.py"


def loops(B: int) -> dict:
    """``{"on": (loop, x0), "off": (loop, x0)}``: the law compiled with and without bounds checking."""
    import auvcli
    from auvcli.config.sections.design import design_spec
    from auvcli.control.design_stage import design_at_speeds
    from auvcli.control.user_laws import load
    from auvcli.simulate.blocks import user_law as UL
    from auvcli.simulate.pipeline import manoeuvre_loop

    cfg = auvcli.load_config()
    params, sim = cfg.vehicle.load(), cfg.section("simulation")
    des = design_at_speeds(params, [1.5], design_spec(cfg, command="simulate"))
    law, shipped = load(f"{EXAMPLE}:HeadingPD"), UL._STEP
    out = {}
    try:
        for mode, tmpl in (("on", shipped), ("off", shipped.replace("boundscheck=True", "boundscheck=False"))):
            UL._STEP = tmpl
            UL._FORMS.clear()
            loop, x0, _ = manoeuvre_loop(params, des.trim, des.law, sim, switching=["tanh"] * B, index=[0] * B)
            flown, backend = UL.with_user_law(loop, law)
            assert backend == UL.COMPILED
            out[mode] = flown, x0
    finally:
        UL._STEP = shipped
        UL._FORMS.clear()
    return out, sim


def main() -> None:
    from auvcli.simulate.loop import run

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=9, help="pairs (each: one on, one off run, alternating first)")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}")
    for B in (1, 16):
        pair, sim = loops(B)
        n = int(round(sim.duration / sim.dt))
        for loop, x0 in pair.values():
            run(loop, x0, dt=sim.dt, n_steps=n)  # compile / warm
        ts: dict = {"on": [], "off": []}
        for rep in range(args.repeat):
            for mode in (("on", "off") if rep % 2 else ("off", "on")):
                loop, x0 = pair[mode]
                t0 = time.perf_counter()
                run(loop, x0, dt=sim.dt, n_steps=n)
                ts[mode].append(time.perf_counter() - t0)
        ratios = [a / b for a, b in zip(ts["on"], ts["off"], strict=True)]
        print(f"B={B}: boundscheck on {statistics.median(ts['on']) * 1e3:.1f} ms, off "
              f"{statistics.median(ts['off']) * 1e3:.1f} ms; on/off median {statistics.median(ratios):.3f} "
              f"(min {min(ratios):.3f}, max {max(ratios):.3f})")


if __name__ == "__main__":
    main()
