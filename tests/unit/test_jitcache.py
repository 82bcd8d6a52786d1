"""numba's disk cache follows every source a compiled function depends on (:mod:`auvcli.jitcache`).

Each test runs fresh interpreters against a private ``NUMBA_CACHE_DIR``: a first run compiles and
caches, a second unchanged run must load from the cache, and after an edit to a module the
function only *imports* (its own file unchanged) the result must change. numba alone keys the
cache on the function's own file, so the edited callee was flown from the stale cache.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

import auvcli  # noqa: E402
from auvcli import jitcache  # noqa: E402


def _run(code: str, cache: Path, *path: Path) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": os.pathsep.join(map(str, path))}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=path[0])
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


_USER = """
import json
from pkg import a
print(json.dumps({"y": a.f(1.0), "hits": sum(a.f.stats.cache_hits.values()),
                  "misses": sum(a.f.stats.cache_misses.values())}))
"""


def test_an_edit_to_an_imported_module_recompiles_the_caller(tmp_path):
    """analytic: f(x) = g(x) + 1 with g(x) = 2x gives 3 at x = 1; after g becomes 3x, 4."""
    src = Path(auvcli.__file__).resolve().parent.parent
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "b.py").write_text("from auvcli.vehicle.dynamics_numba import cached_njit\n\n\n"
                              "@cached_njit()\ndef g(x):\n    return 2.0 * x\n")
    (pkg / "a.py").write_text("from auvcli.vehicle.dynamics_numba import cached_njit\nfrom pkg import b\n\n\n"
                              "@cached_njit()\ndef f(x):\n    return b.g(x) + 1.0\n")
    cache = tmp_path / "cache"
    first = _run(_USER, cache, tmp_path, src)
    assert first == {"y": 3.0, "hits": 0, "misses": 1}
    again = _run(_USER, cache, tmp_path, src)
    assert again == {"y": 3.0, "hits": 1, "misses": 0}  # the cache still serves an unchanged source
    (pkg / "b.py").write_text((pkg / "b.py").read_text().replace("2.0 * x", "3.0 * x"))
    edited = _run(_USER, cache, tmp_path, src)
    assert edited["y"] == 4.0, edited  # numba alone: 3.0, the stale machine code of a.f
    assert edited["hits"] == 0


def test_source_files_follow_the_imports_of_the_compiled_loop():
    """regression: the plant kernel the fused loop calls depends on the 6-DOF kernel it inlines, and
    on the kinematics and parameters behind it; the kernel does not depend on the loop; the engine
    (compiled.py) imports no guidance or mission module (it knows no block)."""
    pkg = Path(auvcli.__file__).resolve().parent
    plant = pkg / "simulate" / "blocks" / "kernels" / "plant.py"
    loop = {p.relative_to(pkg).as_posix() for p in jitcache.source_files(str(plant))}
    assert {"simulate/blocks/kernels/plant.py", "vehicle/dynamics_numba.py", "vehicle/dynamics.py",
            "vehicle/dynamics_terms.py", "vehicle/kinematics.py", "vehicle/params.py", "jitcache.py"} <= loop
    engine = {p.relative_to(pkg).as_posix() for p in jitcache.source_files(str(pkg / "simulate" / "compiled.py"))}
    assert not any(p.startswith(("guidance/", "mission/")) for p in engine), sorted(engine)
    kernel = {p.relative_to(pkg).as_posix()
              for p in jitcache.source_files(str(pkg / "vehicle" / "dynamics_numba.py"))}
    assert "vehicle/dynamics_numba.py" in kernel and "simulate/compiled.py" not in kernel


def test_source_files_do_not_depend_on_the_order_they_are_asked_for(tmp_path):
    """regression: the per-file dependency lists shared between closures (``_dependencies``) give
    every file the closure it has when asked for first, for auvcli's modules and for a standalone
    module beside a sibling (other search roots, the same file names)."""
    (tmp_path / "solo.py").write_text("import helper\n")
    (tmp_path / "helper.py").write_text("x = 1\n")
    pkg = Path(auvcli.__file__).resolve().parent
    files = [str(f) for f in sorted(pkg.rglob("*.py"))[::7]] + [str(tmp_path / "solo.py")]

    def closures(order):
        jitcache.source_files.cache_clear()
        jitcache._dependencies.cache_clear()
        return {f: jitcache.source_files(f) for f in order}

    forward, backward = closures(files), closures(files[::-1])
    assert forward == backward
    assert forward[str(tmp_path / "solo.py")] == ((tmp_path / "helper.py").resolve(), (tmp_path / "solo.py").resolve())


_FLY = """
import json
import auvcli
sim = auvcli.simulate(0.75, trace=True)
print(json.dumps({"psi": float(sim.trace_frame(0)["psi"].iloc[-1])}))
"""


@pytest.mark.slow
def test_an_edit_to_the_kernel_changes_what_the_compiled_loop_flies(tmp_path):
    """On a copy of the package with a warm cache: halve the yaw-rate row of the kernel
    (dynamics_terms.py, the one source of the equations: imported by dynamics_numba.py, whose derivative_rows
    the plant kernel inlines, which the fused loop written from the blocks calls) and the final heading of
    the paper's course change must move (it stayed bit-identical with numba's own cache)."""
    src = Path(auvcli.__file__).resolve().parent
    root = tmp_path / "copy"
    shutil.copytree(src, root / "auvcli", ignore=shutil.ignore_patterns("__pycache__"))
    cfg_src = src.parent / "configs"
    if not (root / "auvcli" / "configs").is_dir() and cfg_src.is_dir():
        shutil.copytree(cfg_src, root / "configs")
    cache = tmp_path / "cache"
    before = _run(_FLY, cache, root)
    loops = sorted(p.name for p in cache.rglob("auvcli_fly_*.fly-*.nbi"))
    assert loops, sorted(p.name for p in cache.rglob("*.nbi"))  # the compiled loop flew it (and is cached)
    kernel = root / "auvcli" / "vehicle" / "dynamics_terms.py"
    text = kernel.read_text()
    row = "out[orow, 11] = psid"
    assert text.count(row) == 1
    kernel.write_text(text.replace(row, "out[orow, 11] = 0.5 * psid"))
    after = _run(_FLY, cache, root)
    fresh = _run(_FLY, tmp_path / "fresh_cache", root)
    # the row is the one source of the NumPy model too, so the design sees the edit and compensates most of
    # it (0.52289 -> 0.52334 rad; 0.499 when only the kernel's copy was edited): the warm cache must fly
    # exactly what a fresh compile of the edited source flies (a stale loop flies the old kernel with the
    # new design); numba's own cache returned the old value to the last bit
    assert after == fresh, (before, after, fresh)
    assert abs(after["psi"] - before["psi"]) > 1e-4, (before, after)
