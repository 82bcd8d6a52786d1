"""The sweep stage (auvcli.sweep.run): rows, agreement with stand-alone designs, scaling laws
of the yaw model with speed, and feasibility flags at the propeller limit."""

from __future__ import annotations

import numpy as np
import pytest

from auvcli.config.scenario import load_config
from auvcli.control.design_stage import design_at_speeds
from auvcli.paper.published import PAPER_ETA, PAPER_SPEEDS
from auvcli.speedgrid import parse_speed_grid
from auvcli.sweep.run import run_sweep


def _sweep(cfg, grid, **kw):
    """run_sweep with the config's sections (what the CLI passes)."""
    return run_sweep(kw.pop("params", None) or cfg.vehicle.load(), grid, cfg.section("design").spec(),
                     cfg.section("simulation"), cfg.section("sweep"), **kw)



@pytest.fixture(scope="module")
def sweep():
    cfg = load_config()
    return _sweep(cfg, parse_speed_grid("0.5:2.0"))


@pytest.fixture(scope="module")
def frame(sweep):
    return sweep.to_pandas()


@pytest.fixture(scope="module")
def fine():
    """A grid through both paper speeds (0.75 is not on the 0.1 grid)."""
    return _sweep(load_config(), parse_speed_grid("0.5:2.0:0.05")).to_pandas()


def test_grid_gives_16_rows_with_required_columns(sweep, frame):
    """analytic: 0.5:2.0 with the default step 0.1 is 16 speeds, one row each."""
    assert len(frame) == 16, f"got {len(frame)} rows"
    need = ["speed_mps", "propeller_rpm", "feasible", "reason", "K_v", "K_r", "K_psi", "S_v", "S_r", "S_psi",
            "switching_gain", "eta", "heading_error_final_deg", "settling_time_s", "saturation_fraction"]
    entries = ("A_vv", "A_vr", "A_rv", "A_rr", "b_v", "b_r")
    need += [*entries, *(f"{c}_{m}" for m in ("numeric", "analytic") for c in entries)]
    missing = [c for c in need if c not in frame.columns]
    assert not missing, f"missing columns {missing}"
    design_model = sweep.inputs.model.name
    for c in entries:  # analytic: the unsuffixed entries are the design model's
        err = float(np.abs(frame[c] - frame[f"{c}_{design_model}"]).max())
        assert err == 0.0, f"{c} must equal {c}_{design_model} (the design model), max diff {err:.3g}"
    assert np.allclose(frame.speed_mps, np.round(np.arange(16) * 0.1 + 0.5, 12), atol=1e-12)


@pytest.mark.parametrize("u0", PAPER_SPEEDS)
def test_paper_rows_equal_standalone_design(fine, params, u0):
    """regression (self-consistency): the sweep row at a paper speed equals the stand-alone
    design stage (``design_at_speeds`` at that speed alone, the config's [design]) to 1e-9;
    and the eta rule reproduces the paper's eta there (published, eqs. 28-29, exact)."""
    cfg = load_config()
    law = design_at_speeds(params, [u0], cfg.section("design").spec()).law
    assert abs(law.eta[0] - PAPER_ETA[u0]) < 1e-15, f"eta at {u0}: {law.eta[0]}, paper {PAPER_ETA[u0]}"
    i = int(np.argmin(np.abs(fine.speed_mps - u0)))
    assert abs(fine.speed_mps[i] - u0) < 1e-12, f"{u0} m/s not on the grid"
    row = fine.iloc[i]
    for name, ref in [("K_v", law.K[0, 0]), ("K_r", law.K[0, 1]), ("K_psi", law.K[0, 2]),
                      ("S_v", law.S[0, 0]), ("S_r", law.S[0, 1]), ("S_psi", law.S[0, 2]),
                      ("switching_gain", law.switching_gain[0]), ("eta", law.eta[0])]:
        err = abs(row[name] - ref)
        assert err <= 1e-9, f"{name} at {u0} m/s: sweep {row[name]:.12g}, stand-alone {ref:.12g}, err {err:.2e}"


def _spread(values: np.ndarray) -> float:
    return float(np.ptp(values) / np.abs(values).mean())


@pytest.mark.parametrize("entry", ["A_vv", "A_vr", "A_rv", "A_rr"])
def test_A_scales_with_u0(frame, entry):
    """analytic (eqs. 7-9): A = M^-1 R u0, so A/u0 is the same at every speed — exactly for
    the analytic model (tol 1e-9 relative spread); for the numeric model of the full 6-DOF
    dynamics approximately (tol 1e-4: the trim attitude and propeller terms couple in weakly)."""
    u = frame.speed_mps.to_numpy()
    ana = _spread(frame[f"{entry}_analytic"].to_numpy() / u)
    num = _spread(frame[f"{entry}_numeric"].to_numpy() / u)
    assert ana < 1e-9, f"analytic {entry}/u0 relative spread {ana:.2e} over 0.5..2.0 m/s"
    assert num < 1e-4, f"numeric {entry}/u0 relative spread {num:.2e} over 0.5..2.0 m/s"


@pytest.mark.parametrize("entry", ["b_v", "b_r"])
def test_b_scales_with_u0_squared(frame, entry):
    """analytic (eq. 8: Y_dr, N_dr carry u0^2): b/u0^2 is constant — analytic tol 1e-9,
    numeric tol 1e-6 (relative spread over the grid)."""
    u = frame.speed_mps.to_numpy()
    ana = _spread(frame[f"{entry}_analytic"].to_numpy() / u**2)
    num = _spread(frame[f"{entry}_numeric"].to_numpy() / u**2)
    assert ana < 1e-9, f"analytic {entry}/u0^2 relative spread {ana:.2e}"
    assert num < 1e-6, f"numeric {entry}/u0^2 relative spread {num:.2e}"


def test_feasibility_at_the_propeller_limit(frame, params):
    """analytic: the 1500 rpm limit of the vehicle data is reached near 1.88 m/s, so 1.9 and
    2.0 m/s are flagged with the propeller reason and 1.8 m/s is feasible."""
    def row(u):
        return frame.iloc[int(np.argmin(np.abs(frame.speed_mps - u)))]

    for u in (1.9, 2.0):
        r = row(u)
        assert not r.feasible, f"{u} m/s should be infeasible (trim needs {r.propeller_rpm:.0f} rpm)"
        assert "propeller" in r.reason and "1500 rpm" in r.reason, f"{u} m/s reason: {r.reason!r}"
        assert r.propeller_rpm > 1500, f"{u} m/s: trim rpm {r.propeller_rpm:.1f} should exceed 1500"
    r = row(1.8)
    assert r.feasible, f"1.8 m/s should be feasible (rpm {r.propeller_rpm:.1f}), reason {r.reason!r}"
    assert r.reason == ""


def test_every_speed_has_closed_loop_metrics(frame):
    """regression: every designed speed was simulated (finite metrics), the feasible ones reach
    the course within the 0.5 deg tolerance."""
    assert np.isfinite(frame.heading_error_final_deg).all(), frame.heading_error_final_deg.tolist()
    ok = frame[frame.feasible]
    worst = float(np.abs(ok.heading_error_final_deg).max())
    assert worst <= 0.5, f"feasible speeds: worst final heading error {worst:.3g} deg > 0.5"
