"""Source mutants (issue 23 item 7): each mutant edits the source that runs, the compiled loop included.

The in-process mutants of test_mutants.py patch Python attributes, so they cannot reach the numba
loop (its kernels are compiled from the source files) and they force the NumPy backend. Here each
mutant is a small text edit of a copy of the package (``auvcli/`` and ``configs/`` copied to a
temporary folder); a child process imports that copy (``PYTHONPATH``) with its own, empty numba
cache (``NUMBA_CACHE_DIR`` per mutant: a warm cache can never fly the unmutated code; the package
also stamps its cached functions with the digest of their sources, :mod:`auvcli.jitcache`) and
runs :mod:`tests.mutation._probe`:

1. the studies the mutant must reach (``reaches``: paper, simulate, sweep, montecarlo, study,
   autopilot, follow, through the public API at a small size) are fingerprinted; each must differ
   from the unmutated copy's fingerprint (so the edit really is in the code the study runs);
2. the killers (pytest node ids of the suite) run in the same process; the mutant is killed when one
   fails. A common-mode mutant (``each_path``) names one killer per execution path (the NumPy-loop and
   the compiled-loop case of the same analytic test) and must fail *every* one: each path's own check
   sees the error, not just the first one run.

An edit is ``(file, old, new)``: ``old`` must occur exactly once in the file (so a moved or renamed
line makes the mutant fail loudly instead of silently mutating nothing). Mutants that edit both a
block and its kernel, or a source both paths share (the kinematics), are *common-mode*: the equality
tests between the two paths cannot see them, only a test of the block against its own equations can.
:data:`COMPILED_EDITS` lists the edits of the compiled forms (the blocks' kernels, the fused loop's generator).

Slow (a fresh numba compile per mutant, ~1 min each): not in the default run. Run with
``AUVCLI_SOURCE_MUTANTS=1 pytest -n 0 tests/mutation/test_source_mutants.py -s``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROBE = Path(__file__).with_name("_probe.py")
STUDIES = ("paper", "simulate", "sweep", "montecarlo", "study", "autopilot", "follow")
PLANES = ("yaw", "depth", "coupled")

RUN = os.environ.get("AUVCLI_SOURCE_MUTANTS", "") not in ("", "0")


@dataclasses.dataclass(frozen=True)
class SourceMutant:
    """A text edit of the package source, the planes it affects, the studies it must reach, its killers."""

    name: str
    plane: str
    edits: tuple[tuple[str, str, str], ...]
    killers: tuple[str, ...]
    reaches: tuple[str, ...] = ()
    each_path: bool = False


U = "tests/unit/"
ACT_T = U + "test_actuator_analytic.py::test_actuator_follows_the_closed_form_in_the_loop_that_runs"
SETTLE_T = U + "test_settling_analytic.py::test_settling_times_are_those_of_the_linearised_closed_loop"
INTEG_T = U + "test_channel_integrator_analytic.py::test_command_is_trim_minus_feedback_minus_the_integrated_error"


def _paths(nodeid: str, suffix: str = "") -> tuple[str, str]:
    """The NumPy-loop and the compiled-loop case of a test parametrized on ``compiled``."""
    return (f"{nodeid}[numpy-loop{suffix}]", f"{nodeid}[compiled-loop{suffix}]")

LOOP = "auvcli/simulate/loop.py"
KIN = "auvcli/vehicle/kinematics.py"  # one source: the NumPy derivative, the channels and (inlined) the kernels
#: The compiled forms: the blocks' kernels and the generator of the fused loop.
K_CTRL, K_ACT = "auvcli/simulate/blocks/kernels/control.py", "auvcli/simulate/blocks/kernels/actuator.py"
K_PLANT, K_LOS = "auvcli/simulate/blocks/kernels/plant.py", "auvcli/guidance/los_kernel.py"
FUSED = "auvcli/simulate/fused.py"
K_SENS, K_NAV = "auvcli/simulate/blocks/kernels/sensors.py", "auvcli/simulate/blocks/kernels/nav_filter.py"
K_REF, K_LAWS = "auvcli/simulate/blocks/kernels/ref_filter.py", "auvcli/simulate/blocks/kernels/laws.py"
KIN_T = U + "test_dynamics.py::test_kinematic_rows_match_rotation_and_euler_rate_map_at_random_states"
#: The 6-DOF derivative's terms: one source for Model.derivative (NumPy) and, inlined, the compiled loop.
TERMS = "auvcli/vehicle/dynamics_terms.py"
HSTAT_T = U + "test_dynamics_terms.py::test_hydrostatics_is_minus_g_eta_of_weight_and_buoyancy"

MUTANTS: tuple[SourceMutant, ...] = (
    # --- the kinematics (one source for the NumPy derivative and the kernels: common-mode)
    SourceMutant("kinematics: psi_dot row halved", "yaw",
                 ((KIN, "cf * q - sf * r, (sf * q + cf * r) / cts", "cf * q - sf * r, 0.5 * (sf * q + cf * r) / cts"),),
                 (KIN_T,),
                 ("simulate", "sweep", "montecarlo", "study")),
    SourceMutant("kinematics: z_dot row, sign of the surge term", "depth",
                 ((KIN, "-st * u + ct * sf * v + ct * cf * w)", "st * u + ct * sf * v + ct * cf * w)"),),
                 (KIN_T,),
                 ("autopilot", "follow")),
    # --- the 6-DOF derivative's terms (one source, two executors: common-mode)
    SourceMutant("dynamics: pitch restoring moment sign (both executors)", "depth",
                 ((TERMS, "gz * st + gx * ct * cf", "-gz * st + gx * ct * cf"),),
                 _paths(HSTAT_T),
                 ("autopilot", "follow"), each_path=True),
    # --- the yaw / depth channel (block and compiled copy: common-mode)
    SourceMutant("channel: water-relative sway sign (both paths)", "yaw",
                 ((KIN, "(-sp * cf + cp * st * sf) * n + (cp * cf + sf * st * sp) * e + ct * sf * d,",
                   "-((-sp * cf + cp * st * sf) * n + (cp * cf + sf * st * sp) * e + ct * sf * d),"),),
                 (U + "test_water_relative.py",),
                 ("montecarlo", "follow")),
    SourceMutant("channel: boundary layer phi halved (both paths)", "coupled",
                 ((K_CTRL, "arg = sigma * run[i, 0]", "arg = 2.0 * sigma * run[i, 0]"),),
                 _paths(SETTLE_T),
                 ("paper", "simulate", "sweep", "montecarlo", "study", "autopilot"), each_path=True),
    SourceMutant("channel: integrator sign (both paths)", "coupled",
                 ((K_CTRL, "u -= run[i, 1] * run[i, 9]", "u += run[i, 1] * run[i, 9]"),),
                 _paths(INTEG_T),
                 ("montecarlo", "follow"), each_path=True),
    # --- the actuator (block and compiled copy: common-mode)
    SourceMutant("actuator: half-step stage at the full step (both paths)", "coupled",
                 ((K_ACT, "position(aq, cq, 0.5 * h,", "position(aq, cq, h,"),
                  (K_ACT, "U3[uhr, q] = cq + (aq - cq) * aex[i, 0, q]", "U3[uhr, q] = cq + (aq - cq) * aex[i, 1, q]")),
                 (*_paths(ACT_T, "-mixed"), ACT_T + "[numpy-loop-lag-only]"),
                 each_path=True),  # no shipped study has a lag or a rate limit: it reaches none
    SourceMutant("actuator: lag restarts at the rate-limit switch (both paths)", "coupled",
                 ((K_ACT, "np.exp(-(s - s1) / tau)", "np.exp(-s / tau)"),),
                 _paths(ACT_T, "-mixed"), each_path=True),
    SourceMutant("actuator: no saturation (both paths)", "coupled",
                 ((K_ACT, "cq = npclip(cmd, alim[i, 0, q], alim[i, 1, q])", "cq = cmd"),),
                 _paths(ACT_T, "-mixed"),
                 ("montecarlo",), each_path=True),
    # --- RK4 (the engine's loop and the compiled loop; these replace the re-export mutants of test_mutants.py)
    SourceMutant("RK4 of the NumPy loop: weights h/6.05", "coupled",
                 ((LOOP, "k2 *= h / 6.0", "k2 *= h / 6.05"),),
                 ("tests/mutation/test_killers.py::test_rk4_step_is_the_fourth_order_taylor_map",
                  U + "test_actuator_analytic.py")),
    SourceMutant("RK4 of the NumPy loop: k3 from a full step", "coupled",
                 ((LOOP, "np.multiply(k2, h2, out=xs)", "np.multiply(k2, h, out=xs)"),),
                 ("tests/mutation/test_killers.py::test_rk4_step_is_the_fourth_order_taylor_map",
                  U + "test_actuator_analytic.py")),
    SourceMutant("RK4 of the compiled loop: weights h/6.05", "coupled",
                 ((FUSED, "hs = h / 6.0", "hs = h / 6.05"),),
                 (ACT_T + "[compiled-loop-mixed]",),
                 ("simulate", "autopilot")),
    SourceMutant("RK4 of the compiled loop: k3 from a full step", "coupled",
                 ((FUSED, "hh = h if sg == 2 else h2", "hh = h if sg >= 1 else h2"),),
                 (ACT_T + "[compiled-loop-mixed]",),
                 ("simulate", "autopilot")),
    # --- metrics (shared finish(): the same code on both paths)
    SourceMutant("heading metrics: settling time without the last step", "yaw",
                 (("auvcli/simulate/metrics.py", 'a["last_out"] + self.dt - self.t_c', 'a["last_out"] - self.t_c'),),
                 _paths(SETTLE_T),
                 ("simulate", "sweep", "study", "autopilot"), each_path=True),
    SourceMutant("depth metrics: settling time without the last step", "depth",
                 (("auvcli/simulate/blocks/depth.py", 'a["last_out"] + st.dt - st.t_c', 'a["last_out"] - st.t_c'),),
                 _paths(SETTLE_T),
                 ("autopilot",), each_path=True),
    # --- guidance (block and compiled copy: common-mode)
    SourceMutant("LOS: cross-track correction sign (both paths)", "yaw",
                 ((K_LOS, "a = lpack[i, lg, 15] - bh - np.arctan(ye / dh)",
                   "a = lpack[i, lg, 15] - bh + np.arctan(ye / dh)"),),
                 (U + "test_guidance_los.py",),
                 ("follow",)),
    SourceMutant("LOS: vertical-track correction sign (both paths)", "depth",
                 ((K_LOS, "theta_d = lpack[i, lg, 16] + ah + np.arctan(ze / dv)",
                   "theta_d = lpack[i, lg, 16] + ah - np.arctan(ze / dv)"),),
                 (U + "test_guidance_los.py",),
                 ("follow",)),
    # --- the time-varying current (block and compiled copy: common-mode)
    SourceMutant("current: interpolation weight halved (both paths)", "coupled",
                 (("auvcli/mission/current.py", "return lo + w * (self.ned[j + 1] - lo)",
                   "return lo + 0.5 * w * (self.ned[j + 1] - lo)"),
                  (K_PLANT, "out[row, q] = lo_ + w * (ser[j + 1, i, q] - lo_)",
                   "out[row, q] = lo_ + 0.5 * w * (ser[j + 1, i, q] - lo_)")),
                 (U + "test_mission_current.py",),
                 ("follow",)),
    # --- issue 24's blocks: sensors, navigation filter, reference filter, laws, the true track (one kernel each)
    SourceMutant("sensors: the per-run bias dropped", "coupled",
                 ((K_SENS, "S[ln, cols[j]] + run[i, 1 + j] + fp[2 + j] * normal(seeds[i], ch0 + j, n)",
                   "S[ln, cols[j]] + fp[2 + j] * normal(seeds[i], ch0 + j, n)"),),
                 (U + "test_sensors.py::test_state_sensor_noise_bias_and_hold_follow_the_spec",),
                 ("follow",)),
    SourceMutant("navigation filter: velocity low-pass gain doubled", "coupled",
                 ((K_NAV, "st[i, ST_X + j] += fp[A_VEL] * (M[ln, j] - st[i, ST_X + j])",
                   "st[i, ST_X + j] += 2.0 * fp[A_VEL] * (M[ln, j] - st[i, ST_X + j])"),),
                 (U + "test_nav_filter.py::test_the_lowpass_variance_and_ramp_lag_follow_the_equations",),
                 ("follow",)),
    SourceMutant("reference filter: no rate limit", "coupled",
                 ((K_REF, "vn = npclip(v + h * npclip(a0, -amax, amax), -vmax, vmax)",
                   "vn = v + h * npclip(a0, -amax, amax)"),),
                 (U + "test_ref_filter_analytic.py",),
                 ("follow",)),
    SourceMutant("super-twisting: integral term sign", "coupled",
                 ((K_LAWS, "dv = -k2 * sg * h", "dv = k2 * sg * h"),),
                 (U + "test_laws.py::test_sta_reaches_sigma_and_sigma_dot_zero_within_the_lyapunov_bound",
                  U + "test_laws.py::test_sta_kernel_is_the_implicit_law_on_hand_samples")),
    SourceMutant("integral sliding mode: the integral left out of sigma", "coupled",
                 ((K_LAWS, "sigma = sigma + lw[i, SZ] * run[i, 9]", "sigma = sigma + 0.0 * run[i, 9]"),),
                 (U + "test_laws.py::test_ismc_has_no_offset_where_the_boundary_layer_law_keeps_one",
                  U + "test_laws.py::test_ismc_kernel_is_its_equations_on_hand_samples")),
    SourceMutant("true track: the vertical offset as cross-track", "yaw",
                 ((K_LOS, "    V[slots[1]] = ye\n    V[slots[2]] = ze", "    V[slots[1]] = ze\n    V[slots[2]] = ze"),),
                 (U + "test_sensors.py::test_the_mission_metrics_are_on_the_true_track_and_the_guidance_on_the_measured"
                  "_one",),
                 ("follow",)),
    # --- the design (shared by every study)
    SourceMutant("design: switching gain halved", "coupled",
                 (("auvcli/control/smc.py", "g = -eta_a / Sb", "g = -0.5 * eta_a / Sb"),),
                 (U + "test_smc.py",),
                 ("paper", "simulate", "sweep", "montecarlo", "study", "autopilot")),
)

#: The mutant edits of the compiled forms (the kernels and the fused loop's generator).
COMPILED_EDITS = [(m.name, old) for m in MUTANTS for f, old, _ in m.edits
                  if f in (K_CTRL, K_ACT, K_PLANT, K_LOS, FUSED, K_SENS, K_NAV, K_REF, K_LAWS)]


def _copy_package(dest: Path) -> Path:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")
    shutil.copytree(ROOT / "auvcli", dest / "auvcli", ignore=ignore)
    shutil.copytree(ROOT / "configs", dest / "configs", ignore=ignore)
    return dest


def _apply(pkg: Path, edits) -> None:
    for rel, old, new in edits:
        p = pkg / rel
        text = p.read_text(encoding="utf-8")
        n = text.count(old)
        assert n == 1, f"{rel}: {old!r} occurs {n} times (retarget the mutant)"
        text = text.replace(old, new)
        compile(text, str(p), "exec")  # a mutant is an edit of the arithmetic, never a syntax error (a false kill)
        p.write_text(text, encoding="utf-8")


def _probe(pkg: Path, studies, killers, tmp: Path, mode: str = "any") -> dict:
    out = tmp / "probe.json"
    cache = tmp / "numba_cache"
    cache.mkdir()
    env = dict(os.environ, PYTHONPATH=str(pkg), NUMBA_CACHE_DIR=str(cache), MPLBACKEND="Agg")
    env.pop("AUVCLI_SOURCE_MUTANTS", None)
    proc = subprocess.run([sys.executable, str(PROBE), str(out), ",".join(studies) or "-", mode, *killers],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=1800)
    assert out.is_file(), f"probe failed (exit {proc.returncode}): {proc.stderr[-2000:]}"
    rec = json.loads(out.read_text(encoding="utf-8"))
    assert Path(rec["package"]) == (pkg / "auvcli").resolve(), f"the probe imported {rec['package']}, not the copy"
    return rec


def test_the_mutants_cover_every_plane_and_study():
    """Structure (fast, in the default run): every plane and every study is reached by a mutant; the
    edits are unique in today's source; each mutant has a killer."""
    assert {m.plane for m in MUTANTS} == set(PLANES)
    assert {s for m in MUTANTS for s in m.reaches} == set(STUDIES)
    assert len({m.name for m in MUTANTS}) == len(MUTANTS)
    for m in MUTANTS:
        assert m.killers, m.name
        texts = {}
        for rel, old, new in m.edits:
            assert old != new
            text = texts.setdefault(rel, (ROOT / rel).read_text(encoding="utf-8"))
            n = text.count(old)
            assert n == 1, f"{m.name}: {rel}: {old!r} occurs {n} times (retarget the mutant)"
            texts[rel] = text.replace(old, new)
        for rel, text in texts.items():
            compile(text, rel, "exec")  # the mutated file is valid Python: a syntax error would be a false kill
        for k in m.killers:
            assert (ROOT / k.split("::")[0]).is_file(), k
        if m.each_path:
            assert any("numpy-loop" in k for k in m.killers) and any("compiled-loop" in k for k in m.killers), m.name


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """Fingerprints of every study on the unmutated copy (its own fresh cache, like the mutants)."""
    tmp = tmp_path_factory.mktemp("baseline")
    pkg = _copy_package(tmp / "pkg")
    t0 = time.perf_counter()
    rec = _probe(pkg, STUDIES, (), tmp)
    print(f"\nBASELINE ({time.perf_counter() - t0:.0f} s): {rec['seconds']}")
    for s in STUDIES:
        assert isinstance(rec["studies"][s], list), f"{s} fails unmutated: {rec['studies'][s]}"
    return rec["studies"]


@pytest.mark.parametrize("mutant", MUTANTS, ids=[m.name for m in MUTANTS])
@pytest.mark.slow
@pytest.mark.skipif(not RUN, reason="slow: set AUVCLI_SOURCE_MUTANTS=1 to run")
def test_source_mutant_reaches_its_studies_and_is_killed(mutant, baseline, tmp_path):
    """The mutated copy changes the result of every study in ``reaches`` and makes a killer fail."""
    pkg = _copy_package(tmp_path / "pkg")
    _apply(pkg, mutant.edits)
    t0 = time.perf_counter()
    rec = _probe(pkg, mutant.reaches, mutant.killers, tmp_path, "all" if mutant.each_path else "any")
    assert not rec.get("errors"), f"{mutant.name}: killers that did not run: {rec['errors']}"
    unchanged = [s for s in mutant.reaches if rec["studies"][s] == baseline[s]]
    killed_by = [k for k, failed in rec["killers"].items() if failed]
    print(f"\nSOURCE MUTANT {mutant.name!r} [{mutant.plane}] ({time.perf_counter() - t0:.0f} s): "
          f"{'killed by ' + ', '.join(killed_by) if killed_by else 'SURVIVED'}; reaches "
          f"{[s for s in mutant.reaches if s not in unchanged]}; {rec['seconds']}")
    assert not unchanged, f"{mutant.name}: does not reach {unchanged} (the edit is not in the code they run)"
    assert killed_by, f"{mutant.name}: survived {list(mutant.killers)}"
    if mutant.each_path:
        missed = [k for k in mutant.killers if k not in killed_by]
        assert not missed, f"{mutant.name}: the check of a path did not see it: {missed}"
