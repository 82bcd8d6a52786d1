"""Compiled (numba) derivative of the REMUS 100 model over rows of vehicles.

The equations are those of :mod:`auvcli.vehicle.remus100_terms`, compiled from the same source by
``build(numba.njit(inline="always"), ...)`` and inlined here on scalars, one vehicle per row.

Supported shapes: states ``(N, 12)``, inputs ``(N, 3)`` or ``(3,)``, current ``(N, 3)``, ``(3,)`` or
``None``, parameters single or batched with batch ``(N,)``.
"""

from __future__ import annotations

import numpy as np

from auvcli.vehicle import kinematics, remus100_terms
from auvcli.vehicle.dynamics_numba import HAVE_NUMBA, cached_njit
from auvcli.vehicle.remus100 import Remus100Model

if HAVE_NUMBA:  # pragma: no branch
    import numba

    #: The term functions inlined in numba IR (the same source as the NumPy model's).
    TERMS = remus100_terms.build(numba.njit(inline="always"), kinematics.safe_cos_scalar)
    _derivative_row = TERMS.derivative_row

    @cached_njit(fastmath=False)
    def derivative_rows(X, U, su, Cur, sc, C, sj, out, nrows):
        # dx/dt of nrows vehicles: row i has state X[i], inputs U[i su], current Cur[i sc] and
        # coefficients C[i sj] (strides 0 or 1) and is written to out[i].
        for i in range(nrows):
            d = _derivative_row(C, i * sj, X, i, U, i * su, Cur, i * sc)
            for k in range(12):
                out[i, k] = d[k]


class CompiledRemus100:
    """The compiled derivative bound to one model (packed once, called many times).

    Parameters
    ----------
    model : Remus100Model

    Raises
    ------
    RuntimeError
        If numba is not installed.
    """

    def __init__(self, model: Remus100Model) -> None:
        if not HAVE_NUMBA:
            raise RuntimeError("numba is not installed (pip install numba)")
        P = model.batch_shape
        if len(P) > 1:
            raise ValueError("the compiled kernel supports at most one parameter batch axis")
        self.model = model
        self.C = np.ascontiguousarray(model.C.reshape(-1, model.C.shape[-1]))
        self._nocur = np.zeros((1, 3))

    def __call__(self, x: np.ndarray, u: np.ndarray, current_ned: np.ndarray | None = None,
                 out: np.ndarray | None = None) -> np.ndarray:
        """dx/dt for states ``x`` (N, 12); see :meth:`auvcli.vehicle.remus100.Remus100Model.derivative`."""
        X = np.ascontiguousarray(x, dtype=float)
        if X.ndim != 2 or X.shape[1] != 12:
            raise ValueError("compiled kernel: states must have shape (N, 12)")
        N = X.shape[0]
        U = np.ascontiguousarray(np.atleast_2d(np.asarray(u, dtype=float)))
        cur = self._nocur if current_ned is None else np.ascontiguousarray(
            np.atleast_2d(np.asarray(current_ned, dtype=float)))
        for name, a in (("inputs", U), ("current", cur), ("parameters", self.C)):
            if a.shape[0] not in (1, N):
                raise ValueError(f"compiled kernel: {name} batch {a.shape[0]} must be 1 or the state batch {N}")
        if out is None:
            out = np.empty_like(X)
        derivative_rows(X, U, int(U.shape[0] > 1), cur, int(cur.shape[0] > 1), self.C,
                        int(self.C.shape[0] > 1), out, N)
        return out
