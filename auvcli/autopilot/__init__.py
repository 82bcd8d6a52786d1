"""Coupled autopilot (beyond the paper): yaw sliding-mode channel on the rudder and depth
sliding-mode channel on the stern plane, flying together on the 6-DOF model.

- :mod:`auvcli.autopilot.build`: the builder API (:class:`DepthLimits`, :class:`AutopilotSpec`,
  :func:`coupled_channels`, :func:`step_reference`, :class:`LoopSetup`, :func:`coupled_loop`) -- blocks for
  :class:`auvcli.simulate.loop.ClosedLoop` / :func:`auvcli.simulate.loop.run`.
"""

from auvcli.autopilot.build import (
    PROPELLER_MODES,
    AutopilotSpec,
    DepthLimits,
    LoopSetup,
    coupled_channels,
    coupled_loop,
    depth_metrics,
    heading_metrics,
    step_reference,
)

__all__ = ["PROPELLER_MODES", "AutopilotSpec", "DepthLimits", "LoopSetup", "coupled_channels", "coupled_loop",
           "depth_metrics", "heading_metrics", "step_reference"]
