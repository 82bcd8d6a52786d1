"""The one design path (issue 11, items 1-2): design(linear_model, spec) for any single-input
n-state plane, the model sources, and no paper numbers or config reads inside the library."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import auvcli
from auvcli.control import smc
from auvcli.control.design_stage import design_at_speeds, design_on
from auvcli.control.spec import DesignSpec, EtaRule, ModelSource
from auvcli.errors import InfeasibleError, UsageError
from auvcli.linearize import LinearModel
from auvcli.paper import published


def _chain(n: int, N: int = 3) -> LinearModel:
    """A reachable n-state single-input chain (an integrator at the end, like psi or z), N speeds."""
    rng = np.random.default_rng(n)
    A = np.zeros((N, n, n))
    for k in range(N):
        A[k, : n - 1, : n - 1] = rng.normal(scale=0.3, size=(n - 1, n - 1))
        A[k, n - 1, n - 2] = 1.0
    B = np.zeros((N, n, 1))
    B[:, : n - 1, 0] = rng.normal(scale=0.1, size=(N, n - 1))
    names = tuple(f"x{i}" for i in range(n))
    return LinearModel(A, B, names, ("stern_plane",), np.linspace(0.5, 1.5, N), "test")


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_design_works_for_any_single_input_plane(n):
    """analytic: eig(A - bK) = the n requested poles; S^T A_c = 0; |S| = 1, S[0] > 0; g = -eta / S'b;
    the state and input names come from the model (nothing assumes v, r, psi)."""
    lm = _chain(n)
    poles = (0.0, *(-0.2 - 0.15 * k for k in range(n - 1)))
    spec = DesignSpec(poles, EtaRule("proportional", 0.01, 1.0), 0.05, plane="yaw")
    law = smc.design(lm, spec)
    assert law.states == lm.states and law.input_name == "stern_plane"
    assert law.K.shape == (3, n) and law.S.shape == (3, n) and law.Ac.shape == (3, n, n)
    for i in range(3):
        ev = np.sort(np.linalg.eigvals(law.Ac[i]).real)
        assert np.abs(ev - np.sort(poles)).max() < 1e-6, (ev, poles)
        assert np.abs(law.S[i] @ law.Ac[i]).max() < 1e-9
        assert abs(np.linalg.norm(law.S[i]) - 1.0) < 1e-12 and law.S[i, 0] > 0
    np.testing.assert_allclose(law.eta, 0.01 * lm.speed, rtol=1e-15)  # analytic: the proportional rule
    np.testing.assert_allclose(law.switching_gain, -law.eta / law.S_dot_b, rtol=1e-15)
    assert law.law_text(0).startswith("u_stern_plane = -[")
    assert len(law.record(0)["K"]) == n


def test_design_refuses_multi_input_models_and_wrong_pole_counts(yaw_numeric):
    spec = DesignSpec((0.0, -0.41, -0.42), EtaRule("constant", 0.002), 0.01)
    two = LinearModel(np.repeat(yaw_numeric.A, 1, 0), np.concatenate([yaw_numeric.B, yaw_numeric.B], -1),
                      yaw_numeric.states, ("rudder", "other"), yaw_numeric.speed, "test")
    with pytest.raises(UsageError, match="single-input"):
        smc.design(two, spec)
    with pytest.raises(UsageError, match="poles: need 4"):
        smc.design(_chain(4), spec)


def test_zero_sliding_gain_is_infeasible():
    """S^T b = 0 (b orthogonal to the surface) -> InfeasibleError (CLI exit 3)."""
    A = np.array([[[0.0, 1.0], [0.0, 0.0]]])
    B = np.zeros((1, 2, 1))
    with pytest.raises(InfeasibleError):
        smc.design(LinearModel(A, B, ("a", "b"), ("u",), np.array([1.0]), "t"),
                   DesignSpec((0.0, -1.0), EtaRule("constant", 0.01), 0.1))


def test_printed_eq10_is_a_model_source():
    """published (eq. 10): the source serves the printed A and b unchanged, at 0.75 m/s only."""
    src = published.PrintedEq10Source()
    assert isinstance(src, ModelSource) and src.not_sweepable
    lm, tp = src.build(None, np.array([0.75]))
    assert tp is None and lm.states == ("v", "r", "psi") and lm.method == "printed-eq10"
    assert lm.A[0, 0, 1] == published.get("eq10.A.v.r").value
    with pytest.raises(UsageError, match="0.75 m/s only"):
        src.build(None, np.array([1.5]))


def test_printed_eq10_refuses_another_vehicle(params):
    """The printed eq. 10 is the NPS AUV II's: with the REMUS 100's parameters it refuses (exit 2), with the
    NPS AUV II's it serves the same matrices as with none."""
    from auvcli.config import vehicles
    from auvcli.config.scenario import configs_dir
    from auvcli.vehicle import models

    entry = models.get("remus100")
    remus = vehicles.load("remus100", configs_dir() / entry.file, entry.water_density)
    src = published.PrintedEq10Source()
    with pytest.raises(UsageError, match="NPS AUV II model, not the REMUS 100's"):
        src.build(remus, np.array([0.75]))
    np.testing.assert_array_equal(src.build(params, np.array([0.75]))[0].A, src.build(None, np.array([0.75]))[0].A)


def test_design_at_speeds_is_design_on_its_models(params):
    """regression (self-consistency): the study = the model source + the one design function, bit for bit."""
    spec = published.paper_design_spec()
    res = design_at_speeds(params, [0.75, 1.5], spec)
    again = design_on(res.linear, res.trim, spec)
    np.testing.assert_array_equal(res.law.K, again.law.K)
    np.testing.assert_array_equal(res.law.S, again.law.S)
    np.testing.assert_array_equal(res.law.switching_gain, smc.design(res.linear, spec).switching_gain)


LIBRARY = ("control", "simulate", "sweep", "montecarlo", "benchmark", "vehicle", "config")


def _library_files(parts):
    """The modules of the given subpackages and the top-level modules of auvcli."""
    root = Path(auvcli.__file__).resolve().parent
    for part in parts:
        yield from sorted((root / part).rglob("*.py"))
    yield from sorted(p for p in root.glob("*.py"))


def test_no_paper_numbers_in_the_library():
    """The paper's design inputs (PAPER_POLES, PAPER_ETA, ...) live in auvcli/paper only."""
    hits = [f"{p.name}:{i + 1}" for p in _library_files(LIBRARY)
            for i, line in enumerate(p.read_text().splitlines()) if "PAPER_" in line]
    assert not hits, hits


def test_library_reads_no_config_sections():
    """Specs at the edge: no cfg.section(...) inside the design, simulation, Monte Carlo or bench code."""
    pat = re.compile(r"\b(cfg|config)\.section\(")
    parts = ("control", "simulate", "montecarlo", "benchmark", "vehicle")
    # auvcli/api.py is an edge like cli/: the Python twin of the commands, it reads the config and passes specs on
    hits = [f"{p.name}:{i + 1}" for p in _library_files(parts) if p.name != "api.py"
            for i, line in enumerate(p.read_text().splitlines()) if pat.search(line)]
    assert not hits, hits
