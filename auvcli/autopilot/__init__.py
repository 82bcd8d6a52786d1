"""Coupled autopilot (beyond the paper): yaw sliding-mode channel on the rudder and depth
sliding-mode channel on the stern plane, flying together on the 6-DOF model.

- :mod:`auvcli.autopilot.build`: the builder API (:class:`AutopilotSpec`, :func:`coupled_channels`,
  :func:`step_reference`, :func:`coupled_loop`) -- blocks for
  :class:`auvcli.simulate.loop.ClosedLoop` / :func:`auvcli.simulate.loop.run`;
- :mod:`auvcli.autopilot.spec`: the frozen specs (:class:`DepthLimits`, :class:`LoopSetup`, the manoeuvre).
"""

from auvcli.autopilot.build import (
    AutopilotSpec,
    coupled_channels,
    coupled_loop,
    depth_metrics,
    heading_metrics,
    step_reference,
)
from auvcli.autopilot.spec import PROPELLER_MODES, DepthLimits, LoopSetup

__all__ = ["PROPELLER_MODES", "AutopilotSpec", "DepthLimits", "LoopSetup", "coupled_channels", "coupled_loop",
           "depth_metrics", "heading_metrics", "step_reference"]
