"""Compiled (numba) derivative of the REMUS 100 model over rows of vehicles.

The equations are those of :mod:`auvcli.vehicle.remus100_terms`, compiled from the same source by
``build(numba.njit(inline="always"), ...)`` and inlined here on scalars, one vehicle per row.
:func:`derivative_rows` has the signature and row addressing of
:func:`auvcli.vehicle.dynamics_numba.derivative_rows` and :func:`pack` returns the same four arrays
as :func:`auvcli.vehicle.dynamics_numba.pack` (coefficients, stations, M^-1, M_A), so a compiled
loop written for the NPS AUV II can call either; the REMUS model ignores the stations, the bow
planes and the force-group flags other than ``has_cur`` (its groups are folded into the
coefficients by :func:`auvcli.vehicle.remus100.compile_model`).

Supported shapes of :class:`CompiledRemus100`: states ``(N, 12)``, inputs ``(N, 3)`` or ``(3,)``,
current ``(N, 3)``, ``(3,)`` or ``None``, parameters single or batched with batch ``(N,)``.
"""

from __future__ import annotations

import numpy as np

from auvcli.vehicle import kinematics, remus100_terms
from auvcli.vehicle.dynamics_numba import HAVE_NUMBA, cached_njit
from auvcli.vehicle.remus100 import Remus100Model

if HAVE_NUMBA:  # pragma: no branch
    import numba

    #: The term functions inlined in numba IR (the same source as the NumPy model's).
    TERMS = remus100_terms.build(numba.njit(inline="always"), kinematics.safe_cos)
    _derivative_row = TERMS.derivative_row

    @cached_njit(fastmath=False)
    def derivative_rows(X, xs_, U, us_, Cur, cs_, model, flags, out, io, nrows):
        # dx/dt of nrows vehicles, addressed as in dynamics_numba.derivative_rows: vehicle r has state
        # X[ix + r sx], inputs U[iu + r su] (the first 3 read), current Cur[ic + r sc] (read only when
        # has_cur = flags[0]), coefficients C[j + r sj], and is written to out[io + r];
        # model = (C, j, sj, XS, nst, Minv, MA) of pack() (only C, j, sj read).
        ix, sx = xs_
        iu, su, nu_in = us_
        ic, sc = cs_
        C, j, sj, XS, nst, Minv, MA = model
        has_cur = flags[0]
        for r0 in range(nrows):
            rr = np.int64(r0)
            cr = ic + rr * sc
            cn = Cur[cr, 0] if has_cur else 0.0
            ce = Cur[cr, 1] if has_cur else 0.0
            cd = Cur[cr, 2] if has_cur else 0.0
            d = _derivative_row(C, j + rr * sj, X, ix + rr * sx, U, iu + rr * su, cn, ce, cd)
            for k in range(12):
                out[io + rr, k] = d[k]


def pack(model: Remus100Model) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients ``(Pb, n_coef)``, stations ``(Pb, 1)`` (unused), M^-1 and M_A ``(Pb, 6, 6)``."""
    P = model.batch_shape
    if len(P) > 1:
        raise ValueError("the compiled kernel supports at most one parameter batch axis")
    Pb = P[0] if P else 1
    C = np.ascontiguousarray(model.C.reshape(Pb, -1))
    return (C, np.zeros((Pb, 1)), np.ascontiguousarray(model.M_inv.reshape(Pb, 6, 6)),
            np.ascontiguousarray(model.M_A.reshape(Pb, 6, 6)))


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
        self.model = model
        self.packed = pack(model)
        self._nocur = np.zeros((0, 3))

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
        C, XS, Minv, MA = self.packed
        for name, a in (("inputs", U), ("current", cur), ("parameters", C)):
            if a.shape[0] not in (0, 1, N) or (name != "current" and a.shape[0] == 0):
                raise ValueError(f"compiled kernel: {name} batch {a.shape[0]} must be 1 or the state batch {N}")
        if out is None:
            out = np.empty_like(X)
        derivative_rows(X, (0, 1), U, (0, int(U.shape[0] > 1), U.shape[1]), cur, (0, int(cur.shape[0] > 1)),
                        (C, 0, int(C.shape[0] > 1), XS, XS.shape[1], Minv, MA), (cur.shape[0] > 0, True, True, True),
                        out, 0, N)
        return out
