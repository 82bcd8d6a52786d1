"""Your own controller in a file (issue 25 item 4): examples/heading_pd.py flies compiled, a NumPy-only
copy flies the NumPy loop with one notice and the same numbers, the law's command is its own equations,
a user law in some runs of a batch leaves the others' law alone, and bad input is one line (exit 2).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from auvcli.control.user_laws import load
from auvcli.resources import display_path
from auvcli.vehicle.plant import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "heading_pd.py"
SPEC = f"{EXAMPLE}:HeadingPD"


def numpy_only_copy(folder: Path, name: str = "HeadingPDNumpy") -> str:
    """The example's law with one statement numba cannot type (a module attribute it does not know):
    the same arithmetic, but only the NumPy loop can fly it."""
    src = EXAMPLE.read_text().replace("class HeadingPD:", f"class {name}:").replace(
        "import numpy as np\n", "import fractions\n\nimport numpy as np\n").replace(
        "        m[1] = 1.0\n", "        m[1] = 1.0\n        fractions.Fraction(1, 2)\n")
    path = folder / "numpy_only.py"
    path.write_text(src)
    return f"{path}:{name}"


@pytest.fixture(scope="module")
def manoeuvre():
    """The paper's course change at 1.5 m/s (configs/paper.toml [simulation]) with a trace of every sample."""
    import auvcli
    from auvcli.config.sections.design import design_spec
    from auvcli.control.design_stage import design_at_speeds
    from auvcli.simulate.pipeline import manoeuvre_loop

    cfg = auvcli.load_config()
    params, sim = cfg.vehicle.load(), cfg.section("simulation")
    des = design_at_speeds(params, [1.5], design_spec(cfg, command="simulate"))

    def build(switching=("tanh",), n: int = 1):
        loop, x0, trim = manoeuvre_loop(params, des.trim, des.law, sim, switching=list(switching),
                                        index=[0] * n, trace_every=1)
        return loop, x0, trim, sim

    return build


def fly(loop, x0, sim, n_steps=None):
    from auvcli.simulate.loop import run

    return run(loop, x0, dt=sim.dt, n_steps=n_steps or int(round(sim.duration / sim.dt)))


def test_the_example_flies_compiled(manoeuvre, capsys):
    """The example law (no Python if on values) compiles: the fused loop flies it, no notice."""
    from auvcli.simulate.blocks.user_law import COMPILED, UserLawChannel, with_user_law

    loop, x0, _trim, sim = manoeuvre()
    capsys.readouterr()
    flown, backend = with_user_law(loop, load(SPEC))
    res = fly(flown, x0, sim, 400)
    assert backend == COMPILED and res.backend == "numba-compiled-loop"
    assert isinstance(flown.channels[0], UserLawChannel)
    assert "NumPy" not in capsys.readouterr().err


def test_the_law_commands_its_own_equations(manoeuvre):
    """Analytic (examples/heading_pd.py): delta_r = u_trim + kp wrap(psi - psi_f) + kd (r - r_d) + kff r_d with
    the shaped heading psi_f following psi_d at r_d = clip(wrap(psi_d - psi_f) / dt, +-r_max) (psi_f = psi_d at
    the first sample), computed here from the trace's psi_d; at samples before, at and after the 30 deg course
    step at 5 s, in the shaped turn (r_d = +r_max for 0.5236 / 0.0025 = 209 samples: the feed-forward acts for
    the whole turn, not one sample) and after it; tolerance 1e-12 rad (the same operations in another order)."""
    from auvcli.simulate.blocks.user_law import with_user_law

    loop, x0, trim, sim = manoeuvre()
    flown, _ = with_user_law(loop, load(SPEC))
    tr = fly(flown, x0, sim, 400).outputs["trace"]
    kp, kd, kff, r_max = 0.6, 6.0, -3.0, 0.05
    u_trim = float(trim.inputs[0, 0])
    psi, r, psi_d = tr["x"][:, 0, 11], tr["x"][:, 0, 5], tr["psi_d"][:, 0]
    k5 = int(round(5.0 / sim.dt))
    wrap = math.remainder  # IEEE remainder: wrap to [-pi, pi]
    psi_f, rates = float(psi_d[0]), []
    for k in range(400):
        r_d = float(np.clip(wrap(psi_d[k] - psi_f, 2 * math.pi) / sim.dt, -r_max, r_max))
        psi_f += r_d * sim.dt
        rates.append(r_d)
        if k in (0, 1, 50, k5 - 1, k5, k5 + 1, k5 + 37, k5 + 150, k5 + 208, k5 + 209, k5 + 210, 399):
            want = u_trim + kp * wrap(psi[k] - psi_f, 2 * math.pi) + kd * (r[k] - r_d) + kff * r_d
            assert abs(tr["cmd"][k, 0, 0] - want) < 1e-12, (k, tr["cmd"][k, 0, 0], want)
    rates = np.array(rates)
    assert np.all(rates[:k5] == 0.0) and np.all(rates[k5:k5 + 209] == r_max)  # the 30 deg turn at r_max
    assert 0.0 < rates[k5 + 209] < r_max and np.all(rates[k5 + 210:] == 0.0)  # the last part-step, then none


@pytest.mark.slow
def test_a_numpy_only_law_flies_the_numpy_loop_with_one_notice_and_the_same_numbers(manoeuvre, tmp_path, capsys):
    """The same law numba cannot compile flies on the NumPy loop (the law on every run at once), one notice
    line naming it; states within 1e-9 and metrics within 1e-9 relative of the compiled example's (analytic:
    the same operations; NumPy's remainder vs libm may differ by an ulp)."""
    from auvcli.simulate.blocks.user_law import NUMPY, with_user_law

    loop, x0, _trim, sim = manoeuvre(("tanh", "tanh"), 2)
    fast, _ = with_user_law(loop, load(SPEC))
    spec = numpy_only_copy(tmp_path)
    capsys.readouterr()
    slow, backend = with_user_law(loop, load(spec))
    a, b = fly(fast, x0, sim, 600), fly(slow, x0, sim, 600)
    err = capsys.readouterr().err
    assert backend == NUMPY and b.backend != "numba-compiled-loop"
    assert err.count("\n") == 1 and "numpy_only.py:HeadingPDNumpy" in err and "NumPy loop" in err, err
    np.testing.assert_allclose(b.x, a.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.outputs["trace"]["cmd"], a.outputs["trace"]["cmd"], rtol=0, atol=1e-9)
    for key, val in a.outputs["metrics"].items():
        np.testing.assert_allclose(b.outputs["metrics"][key], val, rtol=1e-9, atol=1e-12, err_msg=key)


@pytest.mark.parametrize("numpy_form", [False, True])
def test_runs_off_the_law_keep_the_channels_own_law(manoeuvre, tmp_path, numpy_form):
    """A user law on run 0 only: run 1 flies the sliding-mode channel exactly as without the user law
    (regression: bit for bit), compiled and on the NumPy loop."""
    from auvcli.simulate.blocks.user_law import with_user_law

    loop, x0, _trim, sim = manoeuvre(("tanh", "sign"), 2)
    law = load(numpy_only_copy(tmp_path) if numpy_form else SPEC)
    mixed, _ = with_user_law(loop, law, np.array([True, False]))
    plain = fly(loop, x0, sim, 300)
    both = fly(mixed, x0, sim, 300)
    assert np.array_equal(both.x[1], plain.x[1])
    assert not np.allclose(both.x[0], plain.x[0])


def test_the_cli_names_the_law_and_its_backend_and_the_smc_run_is_unchanged(cli, tmp_path):
    """simulate --laws FILE:Name --json names the law and the loop that flew it; without --laws the JSON
    has neither key (the shipped output is unchanged: regression)."""
    res = cli("simulate", "--speed", "1.5", "--laws", SPEC, "--json")
    assert res.code == 0, res.stderr
    rec = json.loads(res.stdout)
    assert rec["law"] == "HeadingPD" and rec["backend"] == "numba-compiled-loop"
    assert rec["user_law"]["parameters"] == {"kp": 0.6, "kd": 6.0, "kff": -3.0, "r_max": 0.05}
    assert abs(rec["heading_error_final_deg"]) < 0.5  # published course change reached (2 deg band)
    base = json.loads(cli("simulate", "--speed", "1.5", "--json").stdout)
    assert "law" not in base and "backend" not in base


BAD = {
    "no_file": ("nosuch.py:X", ("nosuch.py", "not found", "FILE.py:Name")),
    "no_module": ("nosuch_module_xyz:X", ("nosuch_module_xyz", "not found", "module:Name")),
    "no_name": (f"{EXAMPLE}:Nope", ("Nope", "HeadingPD", "law(t, dt, x, e, ref, u_trim, p, m)")),
    "no_colon": ("examples/heading_pd.py:", ("FILE.py:Name",)),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_law_names_are_one_line(cli, one_line_error, case):
    spec, needles = BAD[case]
    one_line_error(cli("simulate", "--speed", "1.5", "--laws", spec), 2, *needles)


LAWS_OF = {
    "signature": ("def law(t, x):\n    return 0.0\n", ("law", "(t, x)", "law(t, dt, x, e, ref, u_trim, p, m)")),
    "raises": ("def law(t, dt, x, e, ref, u_trim, p, m):\n    return 1.0 / 0.0\n",
               ("law", "ZeroDivisionError", "fin command")),
    "not_finite": ("def law(t, dt, x, e, ref, u_trim, p, m):\n    return float('nan')\n", ("law", "finite")),
    "plane": ("def law(t, dt, x, e, ref, u_trim, p, m):\n    return 0.0\n\nlaw.plane = 'roll'\n",
              ("roll", "yaw, depth")),
    "parameters": ("def law(t, dt, x, e, ref, u_trim, p, m):\n    return 0.0\n\nlaw.parameters = {'k': 'big'}\n",
                   ("parameters", "finite number")),
    "file_fails": ("import no_such_package_xyz\n", ("failed to load", "ModuleNotFoundError")),
}


@pytest.mark.parametrize("case", sorted(LAWS_OF))
def test_bad_law_files_are_one_line(cli, one_line_error, tmp_path, case):
    src, needles = LAWS_OF[case]
    path = tmp_path / f"bad_{case}.py"
    path.write_text(src)
    one_line_error(cli("simulate", "--speed", "1.5", "--laws", f"{path}:law"), 2, f"bad_{case}.py:law", *needles)


def test_a_depth_law_is_refused_by_simulate(cli, one_line_error, tmp_path):
    path = tmp_path / "deep.py"
    path.write_text("def law(t, dt, x, e, ref, u_trim, p, m):\n    return u_trim\n\n\nlaw.plane = 'depth'\n")
    one_line_error(cli("simulate", "--speed", "1.5", "--laws", f"{path}:law"), 2, "depth", "yaw plane")


def test_a_user_law_pickles_as_its_file_and_name():
    """A Dask worker gets the law by its file and Name (loaded again there): the same law."""
    import pickle

    law = load(SPEC)
    again = pickle.loads(pickle.dumps(law))
    assert again == law  # the spec as written too: its messages show the path as given


@pytest.mark.slow
def test_follow_flies_the_user_law_beside_smc(cli, tmp_path):
    """follow --laws smc,FILE:Name: the user law flies the yaw plane (the smc law the depth plane), both
    missions finish, and metrics.json names the law, its file and the loop that flew it."""
    res = cli("follow", "--laws", f"smc,{SPEC}", "--seeds", "0:1", "--json", "--out", str(tmp_path / "f"),
              "--format", "svg")
    assert res.code == 0, res.stderr
    rec = json.loads(res.stdout)
    assert [r["law"] for r in rec["runs"]] == ["smc", "HeadingPD"] and all(r["finished"] for r in rec["runs"])
    user = rec["designs"]["HeadingPD"]
    assert user["yaw"]["backend"] == "numba-compiled-loop" and user["yaw"]["file"] == display_path(EXAMPLE)
    assert user["depth"] == rec["designs"]["smc"]["depth"]
    assert (tmp_path / "f" / "HeadingPD.mcap").is_file()


@pytest.mark.slow
def test_the_config_key_names_a_user_law_for_autopilot_and_montecarlo(cli, tmp_path):
    """[autopilot] switching = ["tanh", "laws.py:HeadingPD"] (the file relative to the config) flies the
    law in autopilot and in montecarlo --autopilot coupled; their JSON names it and its backend."""
    (tmp_path / "laws.py").write_bytes(EXAMPLE.read_bytes())
    cfg = tmp_path / "cfg.toml"
    cfg.write_text('[autopilot]\nspeeds_mps = [1.5]\nduration_s = 60.0\nswitching = ["tanh", "laws.py:HeadingPD"]\n'
                   'study_currents_ned_mps = []\nfeasibility_speeds_mps = [1.5]\n[montecarlo]\nsamples = 2\n'
                   'speed_mps = 1.5\n')
    ap = cli("autopilot", "--config", str(cfg), "--json", "--out", str(tmp_path / "ap"), "--format", "svg")
    assert ap.code in (0, 1), ap.stderr  # 1: a check of the short manoeuvre failed; the report is written
    loop = json.loads(ap.stdout)["loop"]
    assert loop["user_laws"]["HeadingPD"]["backend"] == "numba-compiled-loop"
    mc = cli("montecarlo", "--autopilot", "coupled", "--config", str(cfg), "--json", "--out", str(tmp_path / "mc"))
    assert mc.code == 0, mc.stderr
    summ = json.loads(mc.stdout)
    assert list(summ["laws"]) == ["sign", "tanh", "HeadingPD"]
    assert summ["loop"]["user_laws"]["HeadingPD"]["file"] == str(tmp_path / "laws.py")


def test_a_missing_file_in_the_config_is_one_line_naming_the_key(cli, one_line_error, tmp_path):
    cfg = tmp_path / "cfg.toml"
    cfg.write_text('[autopilot]\nswitching = ["tanh", "nolaws.py:HeadingPD"]\n')
    one_line_error(cli("autopilot", "--config", str(cfg), "--out", str(tmp_path / "ap")), 2, "cfg.toml",
                   "autopilot.switching", "nolaws.py", "not found")
    assert not (tmp_path / "ap").exists()


def test_a_law_that_raises_in_flight_is_one_line(cli, one_line_error, tmp_path):
    """A compiled law that raises after 10 s (past the check at trim): one line naming it, its file and the
    sample's time (analytic: the first sample after 10 s, 10.05 s at dt = 0.05 s), exit 2."""
    path = tmp_path / "late.py"
    path.write_text("def law(t, dt, x, e, ref, u_trim, p, m):\n    if t > 10.0:\n        raise ValueError('too late')\n"
                    "    return u_trim + 0.6 * e[2] + 6.0 * x[5]\n")
    one_line_error(cli("simulate", "--speed", "1.5", "--laws", f"{path}:law"), 2, "law law (", "late.py)", "ValueError",
                   "too late", "at t = 10.05 s")


def test_a_module_in_the_working_folder_names_a_law(cli, tmp_path, monkeypatch):
    """--laws module:Name finds the module in the current folder (as python -m does)."""
    (tmp_path / "my_laws_mod.py").write_bytes(EXAMPLE.read_bytes())
    monkeypatch.chdir(tmp_path)
    res = cli("simulate", "--speed", "1.5", "--laws", "my_laws_mod:HeadingPD", "--json")
    assert res.code == 0, res.stderr
    assert json.loads(res.stdout)["user_law"]["file"] == "my_laws_mod.py"  # shown relative, as every path
