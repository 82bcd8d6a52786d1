"""`auvcli design`: JSON keys, the eq. 28 text, and the bad-input contract (exit 2 / 3)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvcli.paper import published
from auvcli.resources import configs_dir

KEYS = ("speed_mps", "poles", "K", "Ac", "S", "S_dot_b", "switching_gain", "eta", "phi",
        "eq22_holds", "delta_f_bound", "model")


def _json(res):
    assert res.code == 0, res.stderr
    return json.loads(res.stdout)


def test_design_json_keys_and_invariants(cli):
    d = _json(cli("design", "--speed", "0.75", "--json"))
    for k in KEYS:
        assert k in d, f"design JSON lacks {k!r}: {sorted(d)}"
    assert d["speed_mps"] == 0.75 and d["model"] == "numeric"
    assert d["poles"] == list(published.PAPER_POLES)
    assert d["eta"] == published.PAPER_ETA[0.75] and d["phi"] == published.PAPER_PHI
    Ac, S = np.array(d["Ac"]), np.array(d["S"])
    assert np.abs(S @ Ac).max() < 1e-10 and abs(np.linalg.norm(S) - 1) < 1e-12
    assert d["switching_gain"] > 0
    assert d["eq22_holds"] is False and d["eq22_status"] == "equality", "paper's eta = bound is an equality"


def test_design_overrides_and_printed_eq10(cli):
    d = _json(cli("design", "--speed", "0.75", "--model", "printed-eq10", "--eta", "0.003", "--phi", "0.02",
                  "--poles", "0,-0.41,-0.42", "--json"))
    assert d["model"] == "printed-eq10" and d["eta"] == 0.003 and d["phi"] == 0.02
    for j, n in enumerate(("v", "r", "psi")):
        assert published.get(f"eq23.K.{n}").within(d["K"][j]), (n, d["K"][j])
    d = _json(cli("design", "--speed", "1.5", "--poles", "-0.3, 0, -0.5", "--json"))
    ev = sorted(np.linalg.eigvals(np.array(d["Ac"])).real)
    np.testing.assert_allclose(ev, [-0.5, -0.3, 0.0], atol=1e-8)
    assert d["eta"] == pytest.approx(published.PAPER_ETA[1.5], rel=1e-15)
    assert d["eq22_holds"] is True


def test_design_text_output(cli):
    res = cli("design", "--speed", "1.5")
    assert res.code == 0, res.stderr
    out = res.stdout
    for needle in ("u_rudder = -[", "tanh(", "K =", "A_c", "S =", "S'b", "switching gain", "eig(A_c)", "eq. 22"):
        assert needle in out, f"text output lacks {needle!r}:\n{out}"
    res = cli("design", "--speed", "0.75", "--switching", "sign")
    assert res.code == 0 and "sign([" in res.stdout


def test_design_dive_law_text_has_one_sign(cli):
    # analytic: the dive law's switching gain is negative (S'b > 0, gain = -eta / S'b): printed "- 0.1995 * tanh",
    # not "+ -0.1995" (issue 22 row 11)
    res = cli("design", "--plane", "dive", "--speed", "0.75")
    assert res.code == 0, res.stderr
    law = next(ln for ln in res.stdout.splitlines() if "u_stern_plane = " in ln)
    assert "+ -" not in law and "x - 0.1995 * tanh(" in law, law
    assert "-0.0000" not in res.stdout, res.stdout
    # issue 22 (new-user trial): "declared |Delta f| <= 0"; the paper config's [design.dive] declares no bound
    eq22 = next(ln for ln in res.stdout.splitlines() if ln.startswith("eq. 22"))
    assert "<= 0:" not in eq22 and "no |Delta f| bound declared: [design.dive] delta_f_bound = 0" in eq22, eq22
    yaw = next(ln for ln in cli("design", "--speed", "0.75").stdout.splitlines() if ln.startswith("eq. 22"))
    assert "with declared |Delta f| <= 0.002:" in yaw, yaw  # published: the paper's declared bound


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--poles", "0,-0.41"], "--poles"),              # wrong count
        (["--poles", "0,-0.41,-0.42,-1"], "--poles"),
        (["--poles", "0,abc,-0.42"], "--poles"),          # not numbers
        (["--poles", "-0.1,-0.41,-0.42"], "--poles"),     # no zero pole
        (["--poles", "0,0.41,-0.42"], "--poles"),         # unstable pole
        (["--eta", "-0.002"], "--eta"),
        (["--eta", "0"], "--eta"),
        (["--eta", "nan"], "--eta"),
        (["--phi", "-0.01"], "--phi"),
        (["--phi", "abc"], "--phi"),
        (["--model", "linmod"], "--model"),
        (["--switching", "sat"], "--switching"),
        (["--model", "printed-eq10", "--speed", "1.5"], "printed"),
        (["--speed", "0"], "--speed"),
        (["--speed", "fast"], "--speed"),
    ],
)
def test_design_bad_arguments_exit_2(cli, one_line_error, args, needle):
    argv = ["design"] + (args if "--speed" in args else ["--speed", "0.75", *args])
    one_line_error(cli(*argv), 2, needle)


@pytest.mark.parametrize(
    ("section", "needle"),
    [
        ("[design]\npoles = [0.0, -0.4]\n", "design.poles"),
        ("[design]\npoles = [0.1, -0.4, -0.5]\n", "design.poles"),
        ("[design]\neta_rule = \"square\"\n", "design.eta_rule"),
        ("[design]\netaref = 0.002\n", "design.etaref"),
        ("[operating_points]\nspeeds_mps = [0.75, -1.5]\n", "operating_points.speeds_mps"),
    ],
)
def test_design_bad_config_exit_2(cli, one_line_error, tmp_path, section, needle):
    p = tmp_path / "bad.toml"
    p.write_text(section)
    one_line_error(cli("design", "--speed", "0.75", "--config", str(p)), 2, needle, str(p))


def test_design_infeasible_exit_3(cli, one_line_error, tmp_path):
    one_line_error(cli("design", "--speed", "2.5"), 3, "rpm")
    # a vehicle without rudder authority: (A, b) unreachable
    src = (configs_dir() / "vehicles" / "nps_auv_ii.toml").read_text()
    for k in ("Ydr = 2.7e-2", "Ndr = -1.3e-2", "Xdrdr = -1.0e-2", "Xrdr = -1.0e-3", "Xvdr = 1.7e-3"):
        assert k in src, k
        src = src.replace(k, k.split(" = ")[0] + " = 0.0")
    veh = tmp_path / "no_rudder.toml"
    veh.write_text(src)
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(f'[vehicle]\nfile = "{veh.as_posix()}"\n')
    one_line_error(cli("design", "--speed", "0.75", "--config", str(cfg)), 3, "0.75")


@pytest.mark.parametrize("law", ["sta", "ismc"])
def test_design_names_the_law_flown(cli, tmp_path, law):
    """With [design] law = sta / ismc, the JSON's "law" and the text headline name that law (not the paper's
    tanh formula, which stays in "smc_law" and in a line labelled as the paper's law, for comparison)."""
    vehicle = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
    p = tmp_path / "c.toml"
    p.write_text(f'[vehicle]\nfile = "{vehicle}"\n[design]\nlaw = "{law}"\n')
    d = _json(cli("design", "--speed", "1.5", "--config", str(p), "--json"))
    assert d["law"] == law and d["law_design"]["law"] == law
    assert d["smc_law"].startswith("u_") and "tanh" in d["smc_law"]
    text = cli("design", "--speed", "1.5", "--config", str(p))
    assert text.code == 0, text.stderr
    head, second = text.stdout.splitlines()[:2]
    assert head.startswith(f"NPS AUV II: {law} yaw law at u0 = 1.5 m/s"), head
    assert "the paper's law (eq. 28)" in second and d["smc_law"] in second, second
    plain = _json(cli("design", "--speed", "1.5", "--json"))  # the paper's law: "law" stays its formula
    assert plain["law"].startswith("u_rudder = ") and "smc_law" not in plain


@pytest.mark.parametrize("law", ["sta", "ismc"])
def test_design_flies_the_law_in_the_depth_plane_too(cli, tmp_path, law):
    """analytic: [design] law is per config, for either plane: --plane dive-reduced designs that law on the
    stern-plane model (its gains in law_design, the depth state z tracked by ismc's integral)."""
    vehicle = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
    p = tmp_path / "c.toml"
    p.write_text(f'[vehicle]\nfile = "{vehicle}"\n[design]\nlaw = "{law}"\n')
    d = _json(cli("design", "--speed", "1.5", "--plane", "dive-reduced", "--config", str(p), "--json"))
    assert d["law"] == law and d["law_design"]["law"] == law
    assert d["smc_law"].startswith("u_stern_plane")
