"""Coupled autopilot (beyond the paper): yaw sliding-mode channel on the rudder and depth
sliding-mode channel on the stern plane, flying together on the 6-DOF model.

- :mod:`auvcli.autopilot.build`: the builder API (:class:`AutopilotSpec`, :func:`coupled_channels`,
  :func:`step_reference`, :func:`coupled_loop`) -- blocks for
  :class:`auvcli.simulate.loop.ClosedLoop` / :func:`auvcli.simulate.loop.run`;
- :mod:`auvcli.autopilot.spec`: the frozen specs (:class:`DepthLimits`, :class:`LoopSetup`, the manoeuvre).
"""

from auvcli.autopilot.spec import PROPELLER_MODES, DepthLimits, LoopSetup

#: The builder API, loaded on first use (reading a config imports the specs only, not the loop blocks).
_BUILD = ("AutopilotSpec", "coupled_channels", "coupled_loop", "depth_metrics", "heading_metrics", "step_reference")

__all__ = ["PROPELLER_MODES", "AutopilotSpec", "DepthLimits", "LoopSetup", "coupled_channels", "coupled_loop",
           "depth_metrics", "heading_metrics", "step_reference"]


def __getattr__(name: str):
    if name in _BUILD:
        from auvcli.autopilot import build

        return getattr(build, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
