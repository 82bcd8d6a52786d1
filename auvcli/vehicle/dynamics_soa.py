"""The state derivative across vehicles in structure-of-arrays form, vectorised by the compiler.

The row kernels here are templates that :func:`auvcli.vehicle.dynamics_numba.rows_of` binds to each registered
model's term functions (for the NPS AUV II :mod:`auvcli.vehicle.dynamics_terms`, the one source that
:meth:`auvcli.vehicle.dynamics.Model.derivative` runs as NumPy and the scalar rows inline), inlined into one
loop over vehicles that LLVM vectorises (AVX2 / AVX-512 lanes across vehicles) where the terms allow (a call
of the C library, e.g. the REMUS 100's ``arctan2`` / ``exp``, stays one per vehicle). What differs from the
scalar rows is only how they are compiled:

- **layout**: every per-vehicle array is Fortran-ordered, ``X[i, k]`` contiguous along the vehicle ``i``
  (states ``(N, 12)``, inputs ``(N, 3|5)``, current ``(N, 3)``, batched parameters ``(N, n_coef)``,
  ``(N, n_st)``, ``(N, 6, 6)``), so the term functions' ``X[xr, k]`` reads lane-contiguous memory;
- **rows** are unsigned (no negative-index wrap-around, so the addresses are affine in ``i``); the
  station count and the broadcast strides (0 or 1) are compile-time constants (lengths of tuples in the
  signature), so the strip-theory loop is unrolled and a single parameter set is a broadcast;
- **sin / cos** are :func:`auvcli.vehicle.sincos.sincos` inlined (branch-free polynomial, <= 1 ulp): the C
  library's ``sin`` / ``cos`` calls would stop the vectoriser (numba here has no SVML). The scalar rows call
  the same functions; this is the one numerical difference from the NumPy reference;
- **no fastmath** (no 'contract': no FMA, no 'reassoc', 'nnan', 'ninf'): each lane performs the scalar
  kernel's IEEE operations in its order, so the results are the scalar kernel's bit for bit;
  ``error_model="numpy"`` (division by zero gives inf / NaN as in NumPy, not an exception: the divisors are
  floored, ``U_MIN`` / ``UCF_MIN`` / ``COS_THETA_MIN``, and never zero), and no reference counting
  (``_nrt=False``: a call per vehicle would stop the vectoriser).
"""

from __future__ import annotations

import numpy as np

from auvcli.vehicle.dynamics_numba import HAVE_NUMBA, cached_njit, numba

#: The options of the SoA kernels (see the module docstring).
OPTIONS = {"fastmath": False, "_nrt": False, "error_model": "numpy"}


def static(nst: int, strides: tuple[int, int, int], flags: tuple[bool, bool, bool, bool]) -> tuple:
    """The compile-time constants of :func:`derivative_rows_soa` as lengths of tuples (part of the type).

    Constants, not values: the strip-theory loop is unrolled, a shared parameter set is a broadcast and
    the force groups switched off are not compiled (a run-time flag would make every load in its
    branch a masked gather, which the cost model of AVX2 refuses to vectorise).

    Parameters
    ----------
    nst : int
        Number of strip-theory stations.
    strides : tuple of 3 int
        ``(sj, su, sc)``: 0 (one set shared by all vehicles) or 1 (one per vehicle) for the parameters,
        the inputs and the current.
    flags : tuple of 4 bool
        ``(has_current, hydrodynamics, hydrostatics, controls)``.

    Returns
    -------
    tuple
        ``(0,) * n`` for each of ``nst``, ``sj``, ``su``, ``sc`` and the four flags.
    """
    return tuple((0,) * int(n) for n in (nst, *strides, *flags))


def derivative_rows_soa(X, ix, U, iu, Cur, ic, model, j0, cfg, out, io, nrows) -> None:
    """dx/dt of nrows vehicles, structure of arrays: vehicle r (0 <= r < nrows) has state X[ix + r, :], inputs U[iu
    + r su, :], current Cur[ic + r sc, :] (read only when has_cur), parameters C, XS, Minv, MA[j0 + r sj], and
    writes out[io + r, :]; the offsets are np.uint64, model = (C, XS, Minv, MA), cfg = static(nst, (sj, su, sc),
    (has_cur, hydro, hstat, ctrl)). Each row is the model's terms.derivative. The batch kernel calls it once for all
    rows."""
    C, XS, Minv, MA = model
    nst = len(cfg[0])
    sj = np.uint64(len(cfg[1]))
    su = np.uint64(len(cfg[2]))
    sc = np.uint64(len(cfg[3]))
    flags = (len(cfg[4]) > 0, len(cfg[5]) > 0, len(cfg[6]) > 0, len(cfg[7]) > 0)
    par = (C, XS, nst, Minv, MA)
    nu_in = U.shape[1]
    for r0 in range(nrows):
        i = np.uint64(r0)
        # _derivative: the model's terms.derivative, a global of each binding (dynamics_numba.rows_of)
        _derivative(X, ix + i, U, (iu + i * su, nu_in), Cur, ic + i * sc, par, j0 + i * sj, flags, out,  # noqa: F821
                    io + i)


def rows_soa(X, ix, U, iu, Cur, ic, model, j0, cfg, out, io, nrows) -> None:
    """derivative_rows_soa as a function of its own (not inlined): its arguments are noalias, so a caller that
    cannot promise that of its own arrays (the compiled loop: the stage state and the stage rates are blocks of one
    work array) calls this one. X and out may be the same array only when the rows read (ix ..) and written (io ..)
    do not overlap. nrows must be a run-time value (a constant would be unrolled instead of vectorised)."""
    derivative_rows_soa(X, ix, U, iu, Cur, ic, model, j0, cfg, out, io, nrows)


def kernel_soa(X, U, Cur, model, cfg, out) -> None:
    """The kernel_soa row kernel (see the module docstring)."""
    z = np.uint64(0)
    derivative_rows_soa(X, z, U, z, Cur, z, model, z, cfg, out, z, X.shape[0])


if HAVE_NUMBA:  # pragma: no branch

    class _NoAliasCompiler(numba.core.compiler.Compiler):
        """numba's compiler with the array arguments marked ``noalias`` (they never overlap here):
        without it LLVM needs a run-time overlap check per pair of arrays and gives up vectorising."""

        def define_pipelines(self):
            self.state.flags.noalias = True
            return super().define_pipelines()

    #: The SoA row kernels (templates bound to each model's terms by :func:`auvcli.vehicle.dynamics_numba.rows_of`).
    ROW_KERNELS = ((derivative_rows_soa, cached_njit(inline="always", **OPTIONS)),
                   (rows_soa, cached_njit(pipeline_class=_NoAliasCompiler, **OPTIONS)),
                   (kernel_soa, cached_njit(pipeline_class=_NoAliasCompiler, **OPTIONS)))


def pack_soa(C: np.ndarray, XS: np.ndarray, Minv: np.ndarray, MA: np.ndarray) -> tuple:
    """The packed parameter arrays of :func:`auvcli.vehicle.dynamics_numba.pack` in vehicle-contiguous order.

    Parameters
    ----------
    C, XS, Minv, MA : ndarray
        ``(Pb, n_coef)``, ``(Pb, n_st)``, ``(Pb, 6, 6)``, ``(Pb, 6, 6)``.

    Returns
    -------
    tuple
        The same arrays Fortran-ordered (``Pb`` the fastest axis).
    """
    return tuple(np.asfortranarray(a) for a in (C, XS, Minv, MA))
