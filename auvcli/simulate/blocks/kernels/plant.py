"""Kernels of :mod:`auvcli.simulate.blocks.plant`: the RK4-stage derivative of a lockstep group, the current
and the disturbance.

Two RK4-stage kernels per registered vehicle model (:attr:`auvcli.vehicle.models.VehicleModel.loop_kernels`),
both on the model's compiled rows (:meth:`auvcli.vehicle.models.VehicleModel.rows`): :func:`sixdof_deriv` calls
the SoA rows (``rows_soa``, vectorised across the group), :func:`rows_deriv` the scalar rows one vehicle at a
time (``derivative_rows``, called; small batches). Written for the NPS AUV II (the default model); every other
model's two are their code objects bound to its rows, under the names the registry gives.
"""

from __future__ import annotations

import numpy as np

from auvcli.simulate.blocks.kernels._jit import kernel, loop_inline
from auvcli.vehicle import dynamics_numba as _dn
from auvcli.vehicle import models as _models

_NPS = _models.MODELS[_models.DEFAULT].rows()
# called once per RK4 stage for the group, not inlined: its arguments are noalias (the loop's are not)
_rows_soa = _NPS.rows_soa


@kernel
def dforce(t, dpar, i, has_sin, F, row):
    """(Y_d, N_d) at t of run i (DisturbanceBatch.force) into F[row]."""
    on = 1.0 if t >= dpar[i, 6] else 0.0
    f0 = dpar[i, 0] + dpar[i, 2] * on
    f1 = dpar[i, 1] + dpar[i, 3] * on
    if has_sin:
        sn = np.sin(dpar[i, 7] * t + dpar[i, 8])
        f0 = f0 + dpar[i, 4] * sn
        f1 = f1 + dpar[i, 5] * sn
    F[row, 0] = f0
    F[row, 1] = f1


@kernel
def cur_at(ser, sdt, t, i, out, row):
    """CurrentSeries.__call__(t) of run i (linear on the grid j sdt, clamped) into out[row]."""
    K = ser.shape[0]
    s = min(max(t / sdt, 0.0), K - 1.0)
    j = min(int(s), K - 2) if K > 1 else 0
    w = s - j
    for q in range(3):
        lo_ = ser[j, i, q]
        if K == 1 or w == 0.0:
            out[row, q] = lo_
        else:
            out[row, q] = lo_ + w * (ser[j + 1, i, q] - lo_)


@loop_inline
def sixdof_at(flags, pcur, ser, ser_dt, dpar, i, t, CW, F, row):
    """The current and the disturbance force at t into CW[row], F[row] (flags: hydrodynamics,
    hydrostatics, controls, current, current series, disturbance, sinusoidal disturbance)."""
    if flags[4]:
        cur_at(ser, ser_dt, t, i, CW, row)
    elif flags[3]:
        for q in range(3):
            CW[row, q] = pcur[i, q]
    if flags[5]:
        dforce(t, dpar, i, flags[6], F, row)


@kernel
def stage_blocks(S, sg, C, g0):
    """RK4 stage ``sg``'s blocks of the work arrays: (lanes L, state block, input block, output row, parameter
    stride, first parameter row of run g0)."""
    L = S.shape[0] // 6
    bx = 0 if sg == 0 else 1
    bu = 0 if sg == 0 else (2 if sg == 3 else 1)
    sj = 1 if C.shape[0] > 1 else 0
    return L, bx, bu, (sg + 2) * L, sj, g0 * sj


@kernel
def add_force(S, io, F, fo, Minv, j0, sj, nl):
    """The disturbance force (Y_d, N_d) of rows F[fo ..] through M^-1 into the derivative rows S[io ..]."""
    for ln in range(nl):
        j = j0 + ln * sj
        f0 = F[fo + ln, 0]
        f1 = F[fo + ln, 1]
        for kq in range(6):
            S[io + ln, kq] += f0 * Minv[j, kq, 1] + f1 * Minv[j, kq, 5]


@kernel
def sixdof_deriv(model, flags, cfg, g0, nl, S, sg, U3, CW, F):
    """RK4 stage ``sg`` (0 .. 3) of runs g0 .. g0 + nl - 1: the derivative at the stage state (S block 0
    for stage 0, else 1), inputs, current and force at the stage time (U3, CW, F block 0, 1, 1, 2)
    into S block sg + 2 by the SoA kernel (S, U3, CW Fortran-ordered: the lanes of a block contiguous;
    model = (C, XS, Minv, MA) of dynamics_soa.pack_soa, cfg = dynamics_soa.static of the plant); the
    disturbance force enters through M^-1."""
    C = model[0]
    Minv = model[2]
    L, bx, bu, io, sj, j0 = stage_blocks(S, sg, C, g0)
    _rows_soa(S, np.uint64(bx * L), U3, np.uint64(bu * L), CW, np.uint64(bu * L), model, np.uint64(j0),
              cfg, S, np.uint64(io), nl)
    if flags[5]:
        add_force(S, io, F, bu * L, Minv, j0, sj, nl)


# called, not inlined in numba IR (LLVM inlines it): 1.25-1.56x the vehicle-steps/s of the inlined form at B = 1 .. 4
# (benchmarks/bench_simd_loop.py, loaded machine), the same bits
_rows = _NPS.derivative_rows


@kernel
def rows_deriv(model, flags, cfg, g0, nl, S, sg, U3, CW, F):
    """:func:`sixdof_deriv` by a model's scalar rows (``_rows``, one vehicle at a time; model = (C, XS, Minv,
    MA) of the model's ``pack``, cfg unused)."""
    C, XS, Minv, MA = model
    L, bx, bu, io, sj, j0 = stage_blocks(S, sg, C, g0)
    _rows(S, (bx * L, 1), U3, (bu * L, 1, 3), CW, (bu * L, 1), (C, j0, sj, XS, XS.shape[1], Minv, MA),
          (flags[3], flags[0], flags[1], flags[2]), S, io, nl)
    if flags[5]:
        add_force(S, io, F, bu * L, Minv, j0, sj, nl)


def _bound(fn, name: str, **names):
    """``fn`` (a kernel) compiled again with its globals ``names`` bound to another model's rows: the same
    code object, named ``name`` in this module (its own disk-cache entry)."""
    return _dn.rebind(fn.py_func, name, {**fn.py_func.__globals__, **names}, kernel)


for _m in _models.MODELS.values():  # every other model: the two kernels on its own rows
    if _m.name != _models.DEFAULT:
        _r = _m.rows()
        globals()[_m.loop_kernels[0]] = _bound(sixdof_deriv, _m.loop_kernels[0], _rows_soa=_r.rows_soa)
        globals()[_m.loop_kernels[1]] = _bound(rows_deriv, _m.loop_kernels[1],
                                               _rows=_r.derivative_rows)
