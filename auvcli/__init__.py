"""auvcli — reproduce, check and extend sliding-mode control of the NPS AUV II (6-DOF).

The pipeline is trim -> linearize -> design -> simulate -> report; each stage is a plain
function from one immutable result object to the next. The stages are available here
(implemented in :mod:`auvcli.api` and :mod:`auvcli.api.studies`, the same functions the CLI calls)::

    import auvcli
    cfg = auvcli.load_config()                  # ./auvcli.toml, else the shipped paper config
    tp = auvcli.trim([0.75, 1.5], cfg)          # TrimPoint (.to_pandas())
    lin = auvcli.linearize(1.5, cfg)            # LinearModel (.to_ss(): python-control StateSpace)
    des = auvcli.design([0.75, 1.5], cfg)       # DesignResult (.law, .to_pandas())
    sim = auvcli.simulate(1.5, cfg, switching=["tanh", "sign"])   # SimResult (.trace_frame(i))
    sw = auvcli.sweep("0.5:2.0:0.25", cfg)      # SweepResult
    mc = auvcli.montecarlo(cfg, samples=50)     # MonteCarloResult
    fr = auvcli.follow("mission.toml", cfg)     # FollowResult (.to_pandas(): metrics per run)
    ap = auvcli.autopilot(cfg)                  # AutopilotResult (.study, .feasibility, .checks)
    st = auvcli.study("configs/study.toml")     # StudyResult (.to_pandas(), .front())
    rep = auvcli.reproduce_paper(cfg)           # PaperReport (.checks, .findings)

Importing :mod:`auvcli` itself is light: the names above are loaded on first use.

Seven stages share their name with a submodule (``trim``, ``linearize``, ``simulate``, ``sweep``,
``montecarlo``, ``autopilot``, ``study``): ``auvcli.trim`` is always the *function*. Reach the submodules with
``from auvcli.sweep import run`` or ``importlib.import_module("auvcli.trim")`` (not with
``import auvcli.sweep.run as run``, which resolves ``auvcli.sweep`` as an attribute).
"""

from __future__ import annotations

from auvcli import _early

_early.early_signals()  # first: a Ctrl-C while the program loads exits 130 with one line
_early.early_gc()  # the program's garbage-collector thresholds (before the imports)

import sys as _sys  # noqa: E402
import types as _types  # noqa: E402

#: Public name -> module that defines it (loaded on first attribute access).
_LAZY: dict[str, str] = {
    "load_config": "auvcli.api",
    "load_vehicle": "auvcli.api",
    "trim": "auvcli.api",
    "linearize": "auvcli.api",
    "design": "auvcli.api",
    "simulate": "auvcli.api",
    "sweep": "auvcli.api.studies",
    "montecarlo": "auvcli.api.studies",
    "follow": "auvcli.api.studies",
    "autopilot": "auvcli.api.studies",
    "study": "auvcli.api.studies",
    "reproduce_paper": "auvcli.api.studies",
    "Config": "auvcli.config.scenario",
    "TrimPoint": "auvcli.trim",
    "LinearModel": "auvcli.linearize",
    "DesignResult": "auvcli.control.design_stage",
    "SlidingModeLaw": "auvcli.control.smc",
    "SimResult": "auvcli.simulate.result",
    "SweepResult": "auvcli.sweep.result",
    "MonteCarloResult": "auvcli.montecarlo.run",
    "FollowResult": "auvcli.mission.result",
    "AutopilotResult": "auvcli.autopilot.study",
    "StudyResult": "auvcli.study.result",
    "PaperReport": "auvcli.paper.study",
    "AuvcliError": "auvcli.errors",
}

__all__ = ["__version__", *_LAZY]

#: API functions named like a submodule: the package attribute stays the function.
_SHADOWED = frozenset({"trim", "linearize", "simulate", "sweep", "montecarlo", "study", "autopilot"})


class _Package(_types.ModuleType):
    """The ``auvcli`` package object: importing a submodule never replaces an API function of the same name."""

    def __setattr__(self, name: str, value: object) -> None:
        if name in _SHADOWED and isinstance(value, _types.ModuleType):
            return  # the import system binds each loaded submodule on its parent; it stays in sys.modules
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package


def _version() -> str:
    """The installed distribution's version (package metadata; ``0+unknown`` when not installed)."""
    from importlib import metadata

    try:
        return metadata.version("auvcli")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def __getattr__(name: str) -> object:
    """Load a public name of the API on first use (keeps ``import auvcli`` and ``auvcli --help`` light)."""
    if name == "__version__":
        value: object = _version()
    else:
        mod = _LAZY.get(name)
        if mod is None:
            raise AttributeError(f"module 'auvcli' has no attribute {name!r}")
        import importlib

        value = getattr(importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The public API only (``__all__``): the stage functions, their result types and ``__version__``."""
    return sorted(__all__)


del annotations
