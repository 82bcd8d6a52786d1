"""Run inside a mutant's copy of the package (see test_source_mutants.py): fly small studies, then the killers.

Usage: ``python _probe.py OUT.json STUDIES MODE KILLER...`` with ``STUDIES`` a comma list of
:data:`STUDIES` keys (or ``-``) and ``MODE`` ``any`` (stop at the first killer that fails) or ``all``
(run every killer). Writes ``{"package": path, "studies": {key: [numbers] | "error: ..."},
"killers": {nodeid: failed?}, "errors": {nodeid: pytest exit code}, "seconds": {...}}``. The
studies are fingerprinted by a few numbers of their result (the same ones every run), so the caller
can tell whether the mutant reached them.
The killers are pytest node ids run in this same process (``pytest.main``), so the numba functions
compiled for the studies are reused, from this mutant's own cache (``NUMBA_CACHE_DIR``).
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np


def _numbers(df, cols) -> list[float]:
    out = []
    for c in cols:
        for v in np.asarray(df[c], float).ravel():
            out.append(float(v) if math.isfinite(v) else str(v))
    return out


def _paper():
    import auvcli

    df = auvcli.reproduce_paper(simulate=True).to_pandas()
    cols = [c for c in df.columns if df[c].dtype.kind in "fib"]
    return _numbers(df, sorted(cols)) + [str(v) for v in df.get("verdict", [])]


def _simulate():
    import auvcli

    res = auvcli.simulate([0.75, 1.5])
    df = res.to_pandas()
    return _numbers(df, ["heading_error_final_deg", "settling_time_s", "overshoot_deg", "rudder_total_variation_rad"])


def _sweep():
    import auvcli

    df = auvcli.sweep("0.75,1.5").to_pandas()
    cols = [c for c in df.columns if any(k in c for k in ("settling", "overshoot", "total_variation", "K_"))]
    return _numbers(df, sorted(cols))


def _montecarlo():
    import auvcli

    res = auvcli.montecarlo(samples=8, seed=3)
    df = res.to_pandas()
    cols = [c for c in df.columns if df[c].dtype.kind in "fib"]
    return _numbers(df, sorted(cols))


def _study():
    import auvcli

    cfg = auvcli.load_config(Path(auvcli.__file__).resolve().parent.parent / "configs" / "study.toml")
    df = auvcli.study(cfg).to_pandas()
    cols = [c for c in df.columns if df[c].dtype.kind in "fib"]
    return _numbers(df, sorted(cols))


def _autopilot():
    import auvcli

    cfg = auvcli.load_config(Path(auvcli.__file__).resolve().parent.parent / "configs" / "autopilot.toml")
    df = auvcli.autopilot(cfg).to_pandas()
    cols = [c for c in df.columns if df[c].dtype.kind in "fib"]
    return _numbers(df, sorted(cols))


def _follow():
    import auvcli

    df = auvcli.follow(seeds=1).to_pandas()
    cols = [c for c in df.columns if df[c].dtype.kind in "fib"]
    return _numbers(df, sorted(cols))


STUDIES = {"paper": _paper, "simulate": _simulate, "sweep": _sweep, "montecarlo": _montecarlo, "study": _study,
           "autopilot": _autopilot, "follow": _follow}


def main(argv: list[str]) -> int:
    out_path, studies, mode, killers = argv[0], argv[1], argv[2], argv[3:]
    import auvcli

    rec: dict = {"package": str(Path(auvcli.__file__).resolve().parent), "studies": {}, "killers": {},
                 "seconds": {}}
    for key in [s for s in studies.split(",") if s and s != "-"]:
        t0 = time.perf_counter()
        try:
            rec["studies"][key] = STUDIES[key]()
        except Exception as exc:  # noqa: BLE001 - a mutant that breaks a study has reached it
            rec["studies"][key] = f"error: {type(exc).__name__}: {exc}"[:300]
        rec["seconds"][key] = round(time.perf_counter() - t0, 1)
    if killers:
        import pytest

        for nodeid in killers:
            t0 = time.perf_counter()
            code = pytest.main(["-q", "-x", "-n", "0", "-p", "no:cacheprovider", "-p", "no:randomly", "-m", "", nodeid])
            # only "tests failed" (1) is a kill: a node id not found (4), nothing collected (5) or an internal
            # error (3) is the suite's fault, reported, never counted as a kill
            rec["killers"][nodeid] = int(code) == 1
            if int(code) not in (0, 1):
                rec.setdefault("errors", {})[nodeid] = int(code)
            rec["seconds"][nodeid] = round(time.perf_counter() - t0, 1)
            if rec["killers"][nodeid] and mode == "any":
                break  # killed: the further killers need not run
    Path(out_path).write_text(json.dumps(rec), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
