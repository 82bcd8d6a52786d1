"""Closed-loop simulation on the 6-DOF model (batch-first RK4, controller held over each step).

- :mod:`.loop` — the one time loop, :func:`auvcli.simulate.loop.run` over a ``ClosedLoop`` of blocks
- :mod:`.blocks` — references, controller channels, actuator, plants, observers (the block protocol)
- :mod:`.setup` — :class:`LoopSetup`, how a loop is closed and started (a frozen spec)
- :mod:`.build` — the one loop builder (:func:`~auvcli.simulate.build.coupled_loop`)
- :mod:`.yaw` — the yaw autopilot alone on it (:func:`~auvcli.simulate.yaw.yaw_loop`) and
  :func:`~auvcli.simulate.yaw.yaw_result` (fly it to a :class:`SimResult`)
- :mod:`.scenario` — course commands, disturbance profiles and their yaw-plane ||Delta f||
- :mod:`.metrics` — streaming per-run metrics
- :mod:`.result` — :class:`SimResult` (metrics, optional trace, ``to_pandas()``)
- :mod:`.pipeline` — specs (vehicle, design spec, [simulation]) -> the design study -> the loop -> result

The names below are loaded on first use (PEP 562), so that importing a light submodule such as
:mod:`.setup` does not load the blocks.
"""

from __future__ import annotations

import importlib

_WHERE = {"SWITCHING_MODES": "auvcli.simulate.blocks.control", "SimulationDiverged": "auvcli.simulate.loop",
          "SimResult": "auvcli.simulate.result",
          "Trace": "auvcli.simulate.result", "CourseProfile": "auvcli.simulate.scenario",
          "DisturbanceProfile": "auvcli.simulate.scenario", "LoopSetup": "auvcli.simulate.setup"}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'auvcli.simulate' has no attribute {name!r}")
