"""A user's law in flight (new-user trial 4, findings 13, 14, 15, 16, 17, 28): a law numba compiles only with
reference counting (scalar ``np.where``, a dict) takes the NumPy loop with one notice in every command, with the
numbers of the same law written for numba; a raise or a non-finite command mid-run is one line naming the law
and the time (exit 2), compiled and on the NumPy loop; montecarlo names the law's file; simulate's and
autopilot's headers name the user's law.
"""

from __future__ import annotations

import json

import pytest

from auvcli.vehicle.plant import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

LAWS = '''import fractions

import numpy as np


class Clipped:
    plane = "yaw"
    parameters = {"kp": 0.6, "kd": 6.0, "lim": 0.05}

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        u = p[0] * e[2] + p[1] * x[5]
        return u_trim + np.minimum(np.maximum(u, -p[2]), p[2])


class WhereOnly:
    plane = "yaw"
    parameters = {"kp": 0.6, "kd": 6.0, "lim": 0.05}

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        u = p[0] * e[2] + p[1] * x[5]
        return u_trim + np.where(np.abs(u) > p[2], p[2] * np.sign(u), u)


class DictGains:
    plane = "yaw"
    parameters = {"kp": 0.6, "kd": 6.0}

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        g = {"kp": p[0], "kd": p[1]}
        return u_trim + g["kp"] * e[2] + g["kd"] * x[5]


class ZeroDiv:
    plane = "yaw"
    parameters = {"kp": 0.6, "kd": 6.0}

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        return u_trim + p[0] * e[2] + p[1] * x[5] + 0.0 / (t - 10.0)


class LateNaN:
    plane = "yaw"
    parameters = {"kp": 0.6, "kd": 6.0}

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        return u_trim + p[0] * e[2] + p[1] * x[5] + np.sqrt(10.0 - t) * 0.0


class LateNaNNumpy:
    plane = "yaw"
    parameters = {"kp": 0.6, "kd": 6.0}

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        fractions.Fraction(1, 2)  # numba cannot type it: the NumPy loop
        return u_trim + p[0] * e[2] + p[1] * x[5] + np.sqrt(10.0 - t) * 0.0
'''


@pytest.fixture
def laws(tmp_path, monkeypatch):
    """``mylaws.py`` in the working folder ``tmp_path``; returns a function Name -> spec."""
    from auvcli.simulate.blocks import user_law

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(user_law, "_NOTICED", set())  # the notice is once per law and process: once per test
    (tmp_path / "mylaws.py").write_text(LAWS)
    return lambda name: f"mylaws.py:{name}"


def _json(res) -> dict:
    assert res.code == 0, res.stderr
    return json.loads(res.stdout)


@pytest.mark.slow
@pytest.mark.parametrize("name, why", [("WhereOnly", "where(bool, float64, float64)"),
                                       ("DictGains", "hash(unicode_type)")])
def test_a_law_numba_cannot_fly_in_the_loop_takes_the_numpy_loop_with_the_numbers_of_numbas(cli, laws, name, why):
    """simulate: the np.where / dict law flies the NumPy loop, one notice line naming it and numba's reason, and
    its metrics equal the compiled np.minimum / np.maximum law's (or the plain PD's) to 1e-9 relative (analytic:
    the same arithmetic; the limit is inactive when |u| < lim or equal by construction)."""
    res = cli("simulate", "--speed", "1.5", "--laws", laws(name), "--json")
    rec = _json(res)
    assert rec["backend"] == "numpy-loop"
    notes = [line for line in res.stderr.splitlines() if "numba cannot compile" in line]
    assert len(notes) == 1 and name in notes[0] and why in notes[0] and "NumPy loop" in notes[0], res.stderr
    assert "Traceback" not in res.stderr
    ref = _json(cli("simulate", "--speed", "1.5", "--laws", laws("Clipped"), "--json")) if name == "WhereOnly" \
        else None
    if ref is not None:
        assert ref["backend"] == "numba-compiled-loop"
        for key in ("settling_time_s", "overshoot_deg", "heading_error_final_deg"):
            assert rec[key] == pytest.approx(ref[key], rel=1e-9, abs=1e-12), key


@pytest.mark.slow
@pytest.mark.parametrize("command", ["follow", "autopilot", "montecarlo", "coupled"])
def test_the_np_where_law_flies_in_every_command(cli, laws, tmp_path, command):
    """follow, autopilot, montecarlo (yaw and coupled) fly the np.where law (exit 0, the one notice, no
    traceback) and name its file on stderr."""
    spec = laws("WhereOnly")
    args = {"follow": ("follow", "--laws", f"smc,{spec}"),
            "autopilot": ("autopilot", "--laws", f"tanh,{spec}"),
            "montecarlo": ("montecarlo", "--samples", "2", "--laws", spec),
            "coupled": ("montecarlo", "--autopilot", "coupled", "--samples", "2", "--laws", spec)}[command]
    res = cli(*args, "--out", str(tmp_path / "o"))
    assert res.code == 0, res.stderr
    assert "Traceback" not in res.stderr
    assert sum("numba cannot compile" in line for line in res.stderr.splitlines()) == 1, res.stderr
    assert "auvcli: law: mylaws.py (WhereOnly, your yaw law)" in res.stderr, res.stderr


@pytest.mark.parametrize("name, needles", [
    ("ZeroDiv", ("law ZeroDiv (mylaws.py)", "raised ZeroDivisionError", "at t = 10 s")),
    ("LateNaN", ("law LateNaN (mylaws.py)", "returned nan", "at t = 10.05 s")),
    ("LateNaNNumpy", ("law LateNaNNumpy (mylaws.py)", "returned nan", "at t = 10.05 s")),
])
@pytest.mark.slow
def test_a_law_failing_mid_run_is_one_line_naming_it_and_the_time(cli, one_line_error, laws, name, needles):
    """Compiled (ZeroDiv, LateNaN) and on the NumPy loop (LateNaNNumpy): one line, exit 2, the law, its file,
    what it did and the sample's time (analytic: t = 10 s is sample 200 of dt = 0.05 s; sqrt(10 - t) is nan
    from the next sample, 10.05 s)."""
    res = cli("simulate", "--speed", "1.5", "--laws", laws(name))
    err = "\n".join(line for line in res.stderr.splitlines() if "numba cannot compile" not in line) + "\n"
    one_line_error(type(res)(res.code, res.stdout, err), 2, *needles)


@pytest.mark.slow
def test_a_law_failing_mid_run_in_the_montecarlo_is_one_line(cli, one_line_error, laws, tmp_path):
    """The yaw Monte Carlo (flag mode for diverging runs): a law's nan is still the one line, exit 2."""
    one_line_error(cli("montecarlo", "--samples", "2", "--laws", laws("LateNaN"), "--out", str(tmp_path / "m")),
                   2, "law LateNaN (mylaws.py)", "returned nan")
    assert not (tmp_path / "m").exists()


@pytest.mark.slow
def test_the_headers_name_the_users_law(cli, laws, tmp_path):
    """simulate's header names the user's law, not the switching function; autopilot's names it beside the
    [design] yaw law."""
    res = cli("simulate", "--speed", "1.5", "--laws", laws("Clipped"))
    assert res.code == 0, res.stderr
    head = res.stdout.splitlines()[0]
    assert "your law Clipped on the rudder" in head and "switching" not in head, head
    res = cli("autopilot", "--laws", f"tanh,{laws('Clipped')}", "--out", str(tmp_path / "a"))
    assert res.code == 0, res.stderr
    assert "Clipped: your yaw law" in res.stdout.splitlines()[0], res.stdout


@pytest.mark.parametrize("vehicle, kff", [("nps_auv_ii", -2.99), ("remus100", -1.26)])
def test_the_examples_kff_is_the_steady_turn_rudder_of_the_linear_model(cli, vehicle, kff):
    """Analytic (examples/heading_pd.py): v_dot = r_dot = 0 in the linear sway-yaw model of ``linearize`` gives
    delta_r / r = -(a_rr - a_rv a_vr / a_vv) / (b_r - a_rv b_v / a_vv), the values its docstring states (to
    0.01); the example's kff is the NPS AUV II's, rounded."""
    from pathlib import Path

    rec = _json(cli("linearize", "--vehicle", vehicle, "--speed", "1.5", "--json"))
    (avv, avr, _), (arv, arr, _), _ = rec["A"]
    bv, br = rec["B"][0][0], rec["B"][1][0]
    assert (arr - arv * avr / avv) / -(br - arv * bv / avv) == pytest.approx(kff, abs=0.01)
    src = (Path(__file__).resolve().parents[2] / "examples" / "heading_pd.py").read_text()
    assert f"{kff:.2f}" in src
    if vehicle == "nps_auv_ii":
        assert '"kff": -3.0' in src


def test_the_np_where_law_flies_the_same_numbers_in_the_montecarlo_and_simulate(laws):
    """Analytic: no spread, no current, no initial heading error -> each Monte Carlo sample is the nominal
    vehicle, so the np.where law's runs (the NumPy loop, 3 runs at once) equal one ``simulate --laws`` run
    (1 run) to 1e-12 relative (the same arithmetic per element)."""
    import dataclasses

    import numpy as np

    import auvcli
    from auvcli.config.sections.design import design_spec
    from auvcli.control.user_laws import load
    from auvcli.montecarlo.chunks import run_montecarlo_chunked
    from auvcli.simulate.pipeline import run_design_and_simulate

    cfg = auvcli.load_config()
    params, design = cfg.vehicle.load(), design_spec(cfg, command="montecarlo")
    spec, sim = cfg.section("montecarlo"), cfg.section("simulation")
    spec = dataclasses.replace(spec, samples=3, current_speed_max=0.0, initial_heading_error=0.0,
                               spread=tuple((g, 0.0) for g, _ in spec.spread))
    law = load(laws("WhereOnly"))
    mc = run_montecarlo_chunked(params, design, spec, sim, users={"WhereOnly": law})
    one, _ = run_design_and_simulate(params, design, sim, [spec.speed], ["tanh"], user_law=law)
    assert one.law_backend == "numpy-loop"
    for k, v in one.metrics.items():
        np.testing.assert_allclose(mc.metrics["WhereOnly"][k], np.repeat(v[0], 3), rtol=1e-12, atol=0, err_msg=k)


def test_a_fused_loop_typing_error_in_the_law_is_one_line(laws):
    """Should the fused loop's compile ever disagree with the probe, numba's typing error that names the law's
    file is the one line (naming the law and numba's reason), not a page of traceback; another error is not
    the law's (None: raised as it is)."""
    import numpy as np
    from numba.core.errors import TypingError

    from auvcli.control.user_laws import load
    from auvcli.simulate.blocks.user_law import UserLawChannel

    law = load(laws("Clipped"))
    ch = UserLawChannel(None, None, law, np.ones(1, bool))
    exc = TypingError(f"Failed in nopython mode pipeline\nNo implementation of function where(bool)\n"
                      f'File "{law.file}", line 9:')
    err = ch.failed(exc)
    assert err is not None and "\n" not in str(err)
    assert "law Clipped (mylaws.py)" in str(err) and "No implementation of function where(bool)" in str(err)
    assert ch.failed(TypingError("No implementation of function f\nFile \"elsewhere.py\"")) is None
