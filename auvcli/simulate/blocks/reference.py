"""Reference blocks: named references of B runs from (t, x), evaluated once per step.

See :mod:`auvcli.simulate.blocks` for the protocol. These three depend on t only; a guidance
law (LOS) is a reference block that reads the position from ``x`` and keeps its waypoint
index in its state. Their equations are their kernels (:mod:`.kernels.reference`), which both
loops run (the NumPy loop through :mod:`auvcli.simulate.adapter`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auvcli.simulate.kernel import Kernel, rows
from auvcli.simulate.scenario import CourseBatch


@dataclasses.dataclass(frozen=True)
class CourseReference:
    """Piecewise-constant course command (default reference name ``psi_d``), rad.

    Attributes
    ----------
    course : CourseBatch
        Padded change times and headings of the B runs.
    name : str
        Reference written.
    """

    course: CourseBatch
    name: str = "psi_d"

    @property
    def provides(self) -> tuple[str, ...]:
        """Names of the references written."""
        return (self.name,)

    def kernel(self, kctx) -> Kernel:
        """Compiled form (see :mod:`auvcli.simulate.kernel`): change times (B, K), headings (B, K + 1).

        Parameters
        ----------
        kctx : KernelContext
        """
        from auvcli.simulate.blocks.kernels.reference import course_step

        B = kctx.B
        K = self.course.times.shape[1]
        data = (rows(self.course.times, B, (K,)), rows(self.course.headings, B, (K + 1,)), kctx.write_ref(self.name))
        return Kernel(data, course_step)


@dataclasses.dataclass(frozen=True)
class RampReference:
    """A linear ramp from ``start_value`` to ``end_value`` over [t0, t0 + duration] (a step when
    ``duration`` is 0), held before and after; e.g. the propeller speed of a speed change.

    Attributes
    ----------
    name : str
        Reference written (e.g. ``propeller``, rad/s).
    start_value, end_value : ndarray, (B,)
    t0, duration : float
        Start and length of the ramp, s.
    """

    name: str
    start_value: np.ndarray
    end_value: np.ndarray
    t0: float
    duration: float

    @property
    def provides(self) -> tuple[str, ...]:
        """Names of the references written."""
        return (self.name,)

    def kernel(self, kctx) -> Kernel:
        """Compiled form (see :mod:`auvcli.simulate.kernel`): start and end values (B, 2), (t0, duration).

        Parameters
        ----------
        kctx : KernelContext
        """
        from auvcli.simulate.blocks.kernels.reference import ramp_step

        vals = np.stack([rows(self.start_value, kctx.B), rows(self.end_value, kctx.B)], -1)
        return Kernel((vals, np.array([float(self.t0), float(self.duration)]), kctx.write_ref(self.name)), ramp_step)


@dataclasses.dataclass(frozen=True)
class ConstantReference:
    """A constant reference per run (e.g. a depth z_d or a pitch theta_d).

    Attributes
    ----------
    name : str
    value : ndarray, (B,)
    """

    name: str
    value: np.ndarray

    @property
    def provides(self) -> tuple[str, ...]:
        """Names of the references written."""
        return (self.name,)

    def kernel(self, kctx) -> Kernel:
        """Compiled form (see :mod:`auvcli.simulate.kernel`): the values (B,).

        Parameters
        ----------
        kctx : KernelContext
        """
        from auvcli.simulate.blocks.kernels.reference import constant_step

        return Kernel((rows(self.value, kctx.B), kctx.write_ref(self.name)), constant_step)
