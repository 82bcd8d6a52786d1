"""Mutation suite (issue 12): each mutant of the model, the design, the engine or the config must make
``auvcli check`` exit 1 or a named test fail.

Every mutant is applied in-process with ``monkeypatch`` (code) or as a mutated copy of the shipped
``configs/paper.toml`` in ``tmp_path`` (config values). The table :data:`MUTANTS` names each target
by its current module path, ``(module, attribute)``, so it can be retargeted when code moves. The
killers are tried in order: ``check`` (``auvcli check --quick --config ...`` in-process: everything
but the closed-loop eq. 22 run), ``check-full`` (``auvcli check``, with the eq. 22 manoeuvre), or a
named test of the suite called directly with fixtures computed *under the mutant*.

NumPy backend: code mutants of the model (the 12 rows of x_dot, the derivative groups, the mass
matrix) patch the NumPy reference (``Model.derivative`` or the ``Model`` constructed by
``compile_model``; the latter feeds the numba kernel too). So that the engine cannot bypass a
mutated NumPy derivative through the compiled kernel, every code mutant also patches
``auvcli.vehicle.plant.numba_available`` to return ``False``: ``backend="auto"`` then resolves to
``numpy``.

These patches cannot reach the compiled loop (numba compiles it from the source files):
tests/mutation/test_source_mutants.py mutates the source itself, the compiled loop and every study
included (slow, opt-in). The RK4 mutants live there: patching a re-export of ``rk4_step`` that
the loop never calls only mutated what its own killers imported.

Survivors are listed in :data:`EXPECTED_SURVIVORS` with the reason each is harmless; the test
fails if a mutant outside that list survives, or if a listed one is killed (the list is then stale).
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import math
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from auvcli.resources import configs_dir

TESTS = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------------------
# the mutants


@dataclasses.dataclass(frozen=True)
class Mutant:
    """One mutation: a code patch ``(module, attribute) -> wrap(original)`` or a config text edit."""

    name: str
    group: str
    module: str | None = None
    attribute: str | None = None
    wrap: Callable | None = None
    config: Callable[[str], str] | None = None
    killers: tuple[str, ...] = ("check",)
    extra: tuple[tuple[str, str, Callable], ...] = ()  # further (module, attribute, wrap) of the same mutant

    @property
    def force_numpy(self) -> bool:
        """Mutants of the model patch the NumPy reference: keep the engine off the compiled kernel."""
        return self.module == "auvcli.vehicle.dynamics"


def _flip_row(i: int):
    def wrap(orig):
        def derivative(self, x, u, current_ned=None):
            d = np.array(orig(self, x, u, current_ned), copy=True)
            d[..., i] *= -1.0
            return d
        return derivative
    return wrap


def _model_factory(edit):
    """Wrap the ``Model`` class that ``compile_model`` instantiates: ``edit(kw)`` changes its fields."""
    def wrap(cls):
        def factory(**kw):
            edit(kw)
            return cls(**kw)
        return factory
    return wrap


def _euler_rate_sign(orig):
    def euler_rate_matrix(phi, theta):
        T = np.array(orig(phi, theta), copy=True)
        T[..., 1, 2] *= -1.0  # the -sin(phi) of the theta_dot row
        return T
    return euler_rate_matrix


def _flip_group(group: str):
    from auvcli.vehicle.params import DERIVATIVE_GROUPS

    names = [n for n in DERIVATIVE_GROUPS[group] if not n.endswith("dot")]

    def edit(kw):  # the packed coefficients C are what the equations read (k mirrors them)
        from auvcli.vehicle.dynamics import COEFS

        k, C = dict(kw["k"]), np.array(kw["C"], copy=True)
        for n in names:
            if n in k:
                k[n] = -k[n]
            if n in COEFS:
                C[..., COEFS.index(n)] *= -1.0
        kw["k"], kw["C"] = k, C
    return _model_factory(edit)


def _mass(change):
    def edit(kw):
        M = np.array(kw["M"], copy=True)
        change(M, kw)
        kw["M"], kw["M_inv"] = M, np.linalg.inv(M)
    return _model_factory(edit)


def _scale_entries(entries, f):
    def change(M, kw):
        for i, j in entries:
            M[..., i, j] *= f
    return change


def _minus_added_mass(M, kw):
    M[...] = kw["M_RB"] - kw["M_A"]


def _acker(scale=1.0, pole_scale=1.0):
    def wrap(orig):
        def acker(A, B, poles):
            return np.asarray(orig(A, B, np.asarray(poles, float) * pole_scale)) * scale
        return acker
    return wrap


def _law_edit(edit):
    """Wrap a design function: ``edit(law)`` returns the mutated SlidingModeLaw."""
    def wrap(orig):
        def design(*a, **kw):
            return edit(orig(*a, **kw))
        return design
    return wrap


def _s_sign(law):
    S = -law.S
    Sb = np.einsum("ni,ni->n", S, law.b)
    return dataclasses.replace(law, S=S, S_dot_b=Sb, switching_gain=-law.eta / Sb)


def _s_norm(law):
    S = 2.0 * law.S
    Sb = np.einsum("ni,ni->n", S, law.b)
    return dataclasses.replace(law, S=S, S_dot_b=Sb, switching_gain=-law.eta / Sb)


def _null_space_sign(orig):
    def null_space(A, *a, **kw):
        return -2.0 * orig(A, *a, **kw)
    return null_space


def _eta_constant(orig):
    def call(self, speed):  # the proportional rule evaluated as a constant (eta_ref at every speed)
        return np.full(np.asarray(speed, float).shape, float(self.ref))
    return call


def _eta_half(orig):
    def call(self, speed):
        return 0.5 * np.asarray(orig(self, speed))
    return call


def _rudder_switch_sign(orig):
    def rudder(self, x_err, switching="tanh"):
        s = self.sigma(x_err)
        sw = np.tanh(s / self.phi) if switching == "tanh" else np.sign(s)
        return -np.einsum("...i,...i->...", x_err, self.K) - self.switching_gain * sw
    return rudder


def _rudder_tanh_is_sign(orig):
    def rudder(self, x_err, switching="tanh"):
        return orig(self, x_err, "sign")
    return rudder


def _controller_gain_sign(orig):
    def law_gains(*a, **kw):
        g = orig(*a, **kw)
        return dataclasses.replace(g, gain=-g.gain)
    return law_gains


def _controller_sign_mode(orig):
    def mode_index(*a, **kw):
        return np.ones_like(orig(*a, **kw))
    return mode_index


def _sub(pattern: str, repl: str):
    def edit(text: str) -> str:
        new, n = re.subn(pattern, repl, text, count=1, flags=re.M)
        assert n == 1, f"config mutation {pattern!r} did not apply"
        return new
    return edit


ROWS = ("u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta", "psi")
DYN = "tests/unit/test_dynamics.py::"
K_ROWS = DYN + "test_kinematic_rows_match_rotation_and_euler_rate_map_at_random_states"
DAMP = DYN + "test_velocity_damping_diagonal_is_negative_at_trim"
PIN = DYN + "test_velocity_rows_regression_at_a_manoeuvring_state"
REACH = "tests/unit/test_smc.py::test_sliding_variable_obeys_the_reaching_law"
ENGINE_LAW = "tests/mutation/test_killers.py::test_engine_controller_equals_the_law[switching=tanh]"

MUTANTS: list[Mutant] = (
    # the sign of each of the 12 rows of x_dot (NumPy reference; numba bypassed, see the module docstring)
    [Mutant(f"x_dot row {n} sign", "x_dot rows", "auvcli.vehicle.dynamics", "Model.derivative", _flip_row(i),
            killers=("check", DAMP, K_ROWS)) for i, n in enumerate(ROWS)]
    # the Euler-rate map of the kinematics module (eq. 5 is checked against it)
    + [Mutant("kinematics.euler_rate_matrix sign", "x_dot rows", "auvcli.vehicle.kinematics", "euler_rate_matrix",
              _euler_rate_sign)]
    # each group of hydrodynamic force derivatives (sign of every non-added-mass derivative of the group)
    + [Mutant(f"{g} derivatives sign", "hydrodynamic derivatives", "auvcli.vehicle.dynamics", "Model",
              _flip_group(g), killers=("check", PIN))
       for g in ("surge", "sway", "heave", "roll", "pitch", "yaw")]
    # the mass matrix
    + [Mutant("M[v,v] x 1.05", "mass matrix", "auvcli.vehicle.dynamics", "Model",
              _mass(_scale_entries([(1, 1)], 1.05))),
       Mutant("M[r,r] x 1.05", "mass matrix", "auvcli.vehicle.dynamics", "Model",
              _mass(_scale_entries([(5, 5)], 1.05))),
       Mutant("M[v,r], M[r,v] x 0.5", "mass matrix", "auvcli.vehicle.dynamics", "Model",
              _mass(_scale_entries([(1, 5), (5, 1)], 0.5))),
       Mutant("M[u,u] x 1.1", "mass matrix", "auvcli.vehicle.dynamics", "Model",
              _mass(_scale_entries([(0, 0)], 1.1)), killers=("check", PIN)),
       Mutant("M = M_RB - M_A", "mass matrix", "auvcli.vehicle.dynamics", "Model", _mass(_minus_added_mass))]
    # Ackermann gains (auvcli.control.placement.acker, python-control's arithmetic, called by the design)
    + [Mutant("Ackermann K x 1.005", "Ackermann", "auvcli.control.placement", "acker", _acker(scale=1.005)),
       Mutant("Ackermann poles x 1.01", "Ackermann", "auvcli.control.placement", "acker", _acker(pole_scale=1.01)),
       Mutant("Ackermann K x -1", "Ackermann", "auvcli.control.placement", "acker", _acker(scale=-1.0))]
    # the null vector: sign and normalisation of S (design output), and of the raw null space
    + [Mutant("S sign flipped", "null vector", "auvcli.control.smc", "design", _law_edit(_s_sign),
              extra=(("auvcli.paper.checks.reproduction", "design", _law_edit(_s_sign)),)),
       Mutant("S not normalised (2 S)", "null vector", "auvcli.control.smc", "design", _law_edit(_s_norm),
              extra=(("auvcli.paper.checks.reproduction", "design", _law_edit(_s_norm)),)),
       Mutant("null_space returns -2 x", "null vector", "auvcli.control.smc", "_null_space", _null_space_sign)]
    # the eta rule
    + [Mutant("eta rule constant", "eta rule", "auvcli.control.spec", "EtaRule.__call__", _eta_constant),
       Mutant("eta rule x 0.5", "eta rule", "auvcli.control.spec", "EtaRule.__call__", _eta_half)]
    # the switching function
    + [Mutant("law: switching term sign", "switching", "auvcli.control.smc", "SlidingModeLaw.rudder",
              _rudder_switch_sign, killers=("check", REACH)),
       Mutant("law: tanh replaced by sign", "switching", "auvcli.control.smc", "SlidingModeLaw.rudder",
              _rudder_tanh_is_sign, killers=("check", REACH)),
       Mutant("builder: switching gain sign", "switching", "auvcli.simulate.build", "law_gains",
              _controller_gain_sign, killers=("check", ENGINE_LAW)),
       Mutant("builder: tanh flown as sign", "switching", "auvcli.simulate.build", "mode_index",
              _controller_sign_mode, killers=("check", ENGINE_LAW))]
    # RK4 coefficients: source mutants of the loop that runs (NumPy and compiled), tests/mutation/test_source_mutants.py
    # (patching a re-export of rk4_step that the loop never calls was killed by construction)
    # config values (a mutated copy of configs/paper.toml)
    + [Mutant("[design] pole -0.41 -> -0.45", "config", config=_sub(r"-0\.41,", "-0.45,")),
       Mutant("[design] pole -0.42 -> -0.50", "config", config=_sub(r"-0\.42\]", "-0.50]")),
       Mutant("[design] eta_ref 0.002 -> 0.0025", "config", config=_sub(r"^eta_ref = 0\.002", "eta_ref = 0.0025")),
       Mutant("[design] eta_rule constant", "config",
              config=_sub(r'^eta_rule = "proportional"', 'eta_rule = "constant"')),
       Mutant("[design] phi 0.01 -> 0.02", "config", config=_sub(r"^phi = 0\.01", "phi = 0.02")),
       Mutant("[design] delta_f_bound 0.002 -> 0.001", "config",
              config=_sub(r"^delta_f_bound = 0\.002", "delta_f_bound = 0.001")),
       Mutant("[vehicle] rho 1000 -> 1025", "config",
              config=_sub(r"^water_density_kg_m3 = 1000\.0", "water_density_kg_m3 = 1025.0")),
       Mutant("[design] model analytic", "config", config=_sub(r'^model = "numeric"', 'model = "analytic"')),
       Mutant("[simulation] yaw moment 10 -> 40 N m", "config",
              config=_sub(r"^yaw_moment_Nm = 10\.0", "yaw_moment_Nm = 40.0"), killers=("check", "check-full"))]
)

#: Mutants that survive, with the reason each is harmless.
EXPECTED_SURVIVORS = {
    "null_space returns -2 x": "harmless: the design rescales the null-space vector to unit length and fixes the "
                               "sign S_1 > 0 right after its null-space basis (auvcli.control.smc._null_space), so S "
                               "is unchanged",
}


# --------------------------------------------------------------------------------------
# applying a mutant and running its killers


def _resolve(module: str, attribute: str):
    owner = importlib.import_module(module)
    parts = attribute.split(".")
    for p in parts[:-1]:
        owner = getattr(owner, p)
    return owner, parts[-1]


def _apply(mp: pytest.MonkeyPatch, mutant: Mutant) -> None:
    targets = [(mutant.module, mutant.attribute, mutant.wrap), *mutant.extra] if mutant.module else []
    for module, attribute, wrap in targets:
        owner, name = _resolve(module, attribute)
        orig = owner.__dict__[name] if isinstance(owner, type) and name in owner.__dict__ else getattr(owner, name)
        mp.setattr(owner, name, wrap(orig))
    if mutant.force_numpy:
        mp.setattr("auvcli.vehicle.plant.numba_available", lambda: False)


def _load_test_module(path: str):
    name = "mut_" + Path(path).stem
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, TESTS.parent / path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


class _Fixtures:
    """The fixtures the named killers take, computed lazily under the active mutant."""

    def __init__(self, params):
        self.params = params
        self._cache = {}

    def __getitem__(self, name):
        if name not in self._cache:
            self._cache[name] = getattr(self, "_" + name)()
        return self._cache[name]

    def _model(self):
        from auvcli.vehicle.dynamics import compile_model

        return compile_model(self.params)

    def _paper_speeds(self):
        from auvcli.paper.published import PAPER_SPEEDS

        return np.array(PAPER_SPEEDS)

    def _trim_paper(self):
        from auvcli.trim import trim

        return trim(self.params, self["paper_speeds"], model=self["model"])

    def _yaw_numeric(self):
        from auvcli.linearize import numeric

        return numeric(self.params, self["trim_paper"], model=self["model"]).yaw()

    def _law(self):
        from auvcli.control import smc
        from auvcli.paper.published import paper_design_spec

        return smc.design(self["yaw_numeric"], paper_design_spec())

    def _laws(self):
        from auvcli.control.design_stage import design_at_speeds
        from auvcli.paper.published import paper_design_spec

        return design_at_speeds(self.params, self["paper_speeds"], paper_design_spec())

    def _params(self):
        return self.params

    def _lag(self):
        return False


def _run_named(nodeid: str, params) -> bool:
    """Call the named test function with fixtures computed now; True when it fails (the mutant is killed).

    ``path::func[name=value]`` passes a parametrized argument.
    """
    import inspect

    path, func = nodeid.split("::")
    given = {}
    if "[" in func:
        func, arg = func[:-1].split("[")
        k, v = arg.split("=")
        given[k] = v
    fn = getattr(_load_test_module(path), func)
    fx = _Fixtures(params)
    try:
        fn(**{k: given[k] if k in given else fx[k] for k in inspect.signature(fn).parameters})
    except Exception:  # noqa: BLE001 - an assertion or any error of the test under the mutant kills it
        return True
    return False


def _run_check(cli_runner, cfg: Path, full: bool) -> tuple[bool, str]:
    args = ["check", "--config", str(cfg)] + ([] if full else ["--quick"])
    try:
        res = cli_runner(*args)
    except Exception as exc:  # noqa: BLE001 - a traceback is not an exit 1: the mutant is not killed by check
        return False, f"raised {type(exc).__name__}"
    # exit 1: a check failed; exit 2 naming the physics: the vehicle file's mass matrix refused (a mutant
    # that makes M indefinite is stopped before any check runs, which is a kill, not a pass)
    refused = res.code == 2 and "not positive definite" in res.stderr and res.stderr.count("\n") == 1
    return res.code == 1 or refused, res.stderr.strip()[:160]


@pytest.fixture(scope="module")
def shipped_text():
    p = configs_dir() / "paper.toml"
    text = p.read_text(encoding="utf-8")
    # absolute vehicle path, so that the copy in tmp_path finds the data file
    return text.replace('file = "vehicles/', f'file = "{p.parent.as_posix()}/vehicles/')


@pytest.fixture(scope="module")
def outcomes():
    return {}


def test_shipped_config_passes_the_check(cli_runner, shipped_text, tmp_path_factory):
    """The unmutated config (absolute vehicle path) passes ``check --quick``: a kill below is the mutant's doing."""
    cfg = tmp_path_factory.mktemp("base") / "paper.toml"
    cfg.write_text(shipped_text, encoding="utf-8")
    res = cli_runner("check", "--quick", "--config", str(cfg))
    assert res.code == 0, res.stderr


@pytest.mark.parametrize("mutant", MUTANTS, ids=[m.name for m in MUTANTS])
def test_mutant_is_killed(mutant, cli_runner, shipped_text, params, tmp_path, monkeypatch, outcomes):
    """Each mutant makes ``auvcli check`` exit 1 or a named test fail (or is a listed, harmless survivor)."""
    cfg = tmp_path / "paper.toml"
    cfg.write_text(mutant.config(shipped_text) if mutant.config else shipped_text, encoding="utf-8")
    t0 = time.perf_counter()
    killed_by, note = None, ""
    with monkeypatch.context() as mp:
        _apply(mp, mutant)
        for killer in mutant.killers:
            if killer in ("check", "check-full"):
                ok, note = _run_check(cli_runner, cfg, killer == "check-full")
            else:
                ok = _run_named(killer, params)
            if ok:
                killed_by = killer
                break
    outcomes[mutant.name] = (killed_by, time.perf_counter() - t0, note)
    print(f"\nMUTANT {mutant.name!r} [{mutant.group}]: {'killed by ' + killed_by if killed_by else 'SURVIVED'} "
          f"({time.perf_counter() - t0:.1f} s) {note}")
    if mutant.name in EXPECTED_SURVIVORS:
        assert killed_by is None, f"{mutant.name} is now killed by {killed_by}: update EXPECTED_SURVIVORS"
    else:
        assert killed_by is not None, f"mutant {mutant.name!r} survived {list(mutant.killers)}"


def test_at_least_40_mutants_and_the_summary(outcomes):
    """Issue 12: at least 40 mutants; the kill count (printed with -s)."""
    assert len(MUTANTS) >= 40, len(MUTANTS)
    if len(outcomes) == len(MUTANTS):
        killed = sum(1 for k, _, _ in outcomes.values() if k)
        print(f"\nMUTATION SUMMARY: {killed} of {len(MUTANTS)} killed; survivors: "
              + ", ".join(f"{n} ({EXPECTED_SURVIVORS.get(n, '?')})" for n, (k, _, _) in outcomes.items() if not k))
        by = {}
        for k, _, _ in outcomes.values():
            by[k or "SURVIVED"] = by.get(k or "SURVIVED", 0) + 1
        print("killed by: " + ", ".join(f"{k}: {v}" for k, v in by.items()))
        assert math.isfinite(sum(t for _, t, _ in outcomes.values()))
