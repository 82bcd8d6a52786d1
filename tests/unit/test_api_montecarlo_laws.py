"""``auvcli.montecarlo(laws=...)`` flies users' laws as ``montecarlo --laws`` does, and ``threads`` is honoured by
``autopilot="coupled"`` too (issue 25 item 3 leftovers: API gaps)."""

from __future__ import annotations

import contextlib
from pathlib import Path

import pandas as pd
import pytest

import auvcli
from auvcli.errors import UsageError
from auvcli.vehicle.plant import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

ROOT = Path(__file__).resolve().parents[2]
SPEC = f"{ROOT / 'examples' / 'heading_pd.py'}:HeadingPD"
DEPTH = '''class HoldPlane:
    """A depth law that holds the stern plane at its trim."""

    plane = "depth"
    parameters = {"k": 0.0}
    memory = 0

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        return u_trim + p[0] * x[8]
'''


@pytest.fixture(scope="module")
def depth_law(tmp_path_factory) -> str:
    p = tmp_path_factory.mktemp("laws") / "hold_plane.py"
    p.write_text(DEPTH)
    return f"{p}:HoldPlane"


def test_yaw_laws_as_the_cli(cli, tmp_path):
    res = auvcli.montecarlo(samples=2, laws=SPEC)
    summ = res.summary()
    assert list(summ["laws"]) == ["sign", "tanh", "linear", "HeadingPD"]  # analytic: after the shipped three
    same = auvcli.montecarlo(samples=2, laws=[SPEC])  # a sequence of entries is the comma list
    pd.testing.assert_frame_equal(res.to_pandas(), same.to_pandas())
    import json

    from auvcli.output.serialize import dumps_json, json_safe

    r = cli("montecarlo", "--samples", "2", "--laws", SPEC, "--json", "--out", str(tmp_path / "m"))
    assert r.code == 0, r.stderr
    # analytic: one Monte Carlo, so the API's numbers are the CLI's
    api = json.loads(dumps_json(json_safe(summ)))["laws"]["HeadingPD"]
    assert json.loads(r.stdout)["laws"]["HeadingPD"] == api


@pytest.mark.parametrize("laws, needle", [("tanh", "laws: value 'tanh' not allowed: your own laws only"),
                                          ("depth", "plane 'depth' not allowed in the yaw Monte Carlo")])
def test_laws_refused_before_any_work(laws, needle, depth_law):
    with pytest.raises(UsageError, match=needle):
        auvcli.montecarlo(samples=2, laws=depth_law if laws == "depth" else laws)


@pytest.mark.slow
def test_coupled_flies_a_users_law_and_honours_threads(monkeypatch, depth_law):
    import auvcli.vehicle.plant as P

    seen, real = [], P.numba_threads

    @contextlib.contextmanager
    def spy(n):
        seen.append(n)
        with real(n) as k:
            yield k

    monkeypatch.setattr(P, "numba_threads", spy)
    two = auvcli.montecarlo(autopilot="coupled", samples=2, threads=2, laws=depth_law)
    # analytic: checked once before any work, then set for the one chunk of 2 samples (main: None, ignored)
    assert seen == [2, 2]
    assert list(two.summary()["laws"]) == ["sign", "tanh", "HoldPlane"]  # analytic: after [autopilot] switching
    one = auvcli.montecarlo(autopilot="coupled", samples=2, threads=1)
    df = two.to_pandas()
    # analytic: the numbers do not depend on the thread count
    pd.testing.assert_frame_equal(df[df.law != "HoldPlane"].reset_index(drop=True), one.to_pandas())
