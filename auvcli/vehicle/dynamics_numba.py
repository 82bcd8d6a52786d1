"""Compiled (numba) kernel of the 6-DOF state derivative.

The equations are those of :mod:`auvcli.vehicle.dynamics_terms`, the one source that
:meth:`auvcli.vehicle.dynamics.Model.derivative` runs as plain NumPy: here they are registered with
numba (inlined) and evaluated one vehicle per loop iteration on scalars (:func:`derivative_rows`).
With more than one numba thread in force (``numba.set_num_threads``), large batches are split into
one contiguous chunk per thread (``_kernel_parallel``); the result does not depend on the thread
count. It is used for large batches (Monte Carlo, benchmarks) and inlined into the compiled loop.

Supported shapes: states ``(N, 12)``, inputs ``(N, 3|5)`` or ``(3|5,)``, current
``(N, 3)``, ``(3,)`` or ``None``, parameters single or batched with batch ``(N,)``.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from typing import Any

import numpy as np

from auvcli.vehicle import kinematics, sincos
from auvcli.vehicle.dynamics import Model
from auvcli.vehicle.dynamics_terms import COEFS  # noqa: F401 - the columns of pack()'s C (re-export)

try:  # pragma: no cover - exercised when numba is installed
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    numba = None
    HAVE_NUMBA = False

_NOTICE_SHOWN: list[bool] = []


def cached_njit(**options: Any) -> Callable[[Callable], Any]:
    """``numba.njit(cache=True, **options)``, compiled in memory when numba has nowhere to cache.

    numba caches next to the source (``__pycache__``), in ``NUMBA_CACHE_DIR`` or in the user's
    cache folder (``~/.cache/numba``), stamped with the sources ``fn`` depends on
    (:mod:`auvcli.jitcache`), so an edit to any of them recompiles it; on a shared read-only
    install with a read-only HOME none is writable and numba refuses to decorate a cached
    function. Then the kernel is compiled without a cache (again in every process), and one notice line goes to stderr.

    Parameters
    ----------
    **options
        Further :func:`numba.njit` options (e.g. ``fastmath=False``).

    Returns
    -------
    callable
        A decorator.
    """
    def deco(fn: Callable) -> Any:
        from auvcli import jitcache

        jitcache.track(fn)  # the cache follows every source fn imports, not only its own file
        try:
            return numba.njit(cache=True, **options)(fn)
        except RuntimeError as exc:
            if "cannot cache" not in str(exc) and "no locator" not in str(exc):
                raise
            if not _NOTICE_SHOWN:
                _NOTICE_SHOWN.append(True)
                from auvcli.errors import note

                note("no writable numba cache folder (package folder, NUMBA_CACHE_DIR, ~/.cache); compiling the "
                     "kernel in memory (set NUMBA_CACHE_DIR to a writable folder to cache it)")
            return numba.njit(cache=False, **options)(fn)
    return deco


def has_disk_cache(dispatcher: Any) -> bool | None:
    """Whether numba holds a compiled form of ``dispatcher`` (in this process or on disk).

    Parameters
    ----------
    dispatcher : numba Dispatcher

    Returns
    -------
    bool or None
        None when it cannot be told (numba internals differ from the ones known here).
    """
    try:
        if dispatcher.signatures:
            return True
        cache = dispatcher._cache
        if not getattr(cache, "_enabled", True):
            return False
        return bool(cache._cache_file._load_index())  # empty when missing, stale or from another numba
    except Exception:  # noqa: BLE001 - private numba API: better no answer than a failure
        return None


def pack(model: Model) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The model's packed arrays with one batch axis: coefficients ``(Pb, n_coef)`` (columns
    :data:`~auvcli.vehicle.dynamics_terms.COEFS`), stations ``(Pb, n_st)``, M^-1 and M_A ``(Pb, 6, 6)``.

    Views of :attr:`Model.C <auvcli.vehicle.dynamics.Model>`, ``XS``, ``M_inv`` and ``M_A`` (the
    arrays the NumPy derivative reads), ``Pb`` = 1 for one vehicle.
    """
    P = model.batch_shape
    if len(P) > 1:
        raise ValueError("the compiled kernel supports at most one parameter batch axis")
    Pb = P[0] if P else 1
    return (np.ascontiguousarray(model.C.reshape(Pb, -1)), np.ascontiguousarray(model.XS.reshape(Pb, -1)),
            np.ascontiguousarray(model.M_inv.reshape(Pb, 6, 6)), np.ascontiguousarray(model.M_A.reshape(Pb, 6, 6)))


if HAVE_NUMBA:  # pragma: no branch
    #: The kinematics of :mod:`auvcli.vehicle.kinematics` (one source), inlined in numba IR on scalars.
    ned_from_body = numba.njit(inline="always")(kinematics.ned_from_body)
    body_from_ned = numba.njit(inline="always")(kinematics.body_from_ned)
    euler_rates = numba.njit(inline="always")(kinematics.euler_rates)
    from auvcli.vehicle import dynamics_terms

    def numpy_with_sincos(inline: str = "always", **options: Any) -> types.ModuleType:
        """numpy's namespace with ``sin`` / ``cos`` those of :mod:`auvcli.vehicle.sincos` (branch-free, <= 1 ulp
        of NumPy's), compiled with ``options``: the compiled kernels, scalar and SoA, evaluate the same trig, so
        they give the same bits (the NumPy derivative keeps NumPy's sin / cos)."""
        ns = dict(vars(sincos))
        for name in ("_reduce", "_ksin", "_kcos", "sincos", "sin", "cos"):
            fn = getattr(sincos, name)
            ns[name] = numba.njit(inline=inline, **options)(types.FunctionType(fn.__code__, ns, name))
        mod = types.ModuleType("auvcli_numpy_sincos")
        mod.__dict__.update({k: getattr(np, k) for k in dir(np) if not k.startswith("__")})
        mod.sin = ns["sin"]
        mod.cos = ns["cos"]
        return mod

    def _jitted_terms() -> dict:
        """The functions of dynamics_terms compiled by numba (inlined into their callers), calling each other.

        Each is the module's own code object run in a copy of its namespace in which the names of the
        other functions (and of the kinematics) are their numba forms: one source, and NumPy keeps calling
        the plain functions (``numba.extending.register_jitable`` would do the same but compiles the
        derivative in ~19 s of CPU instead of ~1.4 s).
        """
        ns = {**vars(dynamics_terms), "np": numpy_with_sincos("never")}  # called, not inlined: compiles in 1/4
        for name in dynamics_terms.KINEMATICS:
            ns[name] = numba.njit(inline="always")(getattr(kinematics, name))
        for name in dynamics_terms.TERMS:
            fn = getattr(dynamics_terms, name)
            ns[name] = numba.njit(inline="always")(types.FunctionType(fn.__code__, ns, name, fn.__defaults__))
        return ns

    _derivative = _jitted_terms()["derivative"]

    @cached_njit(fastmath=False)
    def derivative_rows(X, xs_, U, us_, Cur, cs_, model, flags, out, io, nrows):
        # dx/dt of nrows vehicles: vehicle r (0 <= r < nrows) has state X[ix + r sx] (12,), inputs
        # U[iu + r su] (nu_in,), current Cur[ic + r sc] (3,) (read only when has_cur), coefficients
        # C[j + r sj], stations XS[j + r sj] (nst,), M^-1 and M_A Minv, MA[j + r sj] (6, 6), and
        # writes out[io + r] (12,); xs_ = (ix, sx), us_ = (iu, su, nu_in), cs_ = (ic, sc),
        # model = (C, j, sj, XS, nst, Minv, MA), flags = (has_cur, hydro, hstat, ctrl). Rows are
        # addressed by index, never sliced: a slice or a call per vehicle costs as much as a third of
        # the derivative. The batch kernel calls it once for all rows; the plant kernel of the
        # compiled closed loop once per RK4 stage for a group of runs. Each row is
        # dynamics_terms.derivative, the function Model.derivative runs once on arrays.
        ix, sx = xs_
        iu, su, nu_in = us_
        ic, sc = cs_
        C, j, sj, XS, nst, Minv, MA = model
        par = (C, XS, nst, Minv, MA)
        for r0 in range(nrows):
            rr_ = np.int64(r0)
            _derivative(X, ix + rr_ * sx, U, (iu + rr_ * su, nu_in), Cur, ic + rr_ * sc, par, j + rr_ * sj,
                        flags, out, io + rr_)

    @cached_njit(fastmath=False)
    def _kernel(X, U, Cur, C, XS, Minv, MA, hydro, hstat, ctrl, out):
        N = X.shape[0]
        nst = XS.shape[1]
        nu_in = U.shape[1]
        sj = 1 if C.shape[0] > 1 else 0
        su = 1 if U.shape[0] > 1 else 0
        sc = 1 if Cur.shape[0] > 1 else 0
        has_cur = Cur.shape[0] > 0
        # with no current Cur is (0, 3) and never read (has_cur False)
        derivative_rows(X, (0, 1), U, (0, su, nu_in), Cur, (0, sc), (C, 0, sj, XS, nst, Minv, MA),
                        (has_cur, hydro, hstat, ctrl), out, 0, N)


if HAVE_NUMBA:  # pragma: no branch

    # Not cached: numba cannot cache a parallel function that calls another dispatcher; it
    # compiles in ~1 s, and only when more than one thread is asked for.
    @numba.njit(parallel=True, cache=False, fastmath=False)
    def _kernel_parallel(X, U, Cur, C, XS, Minv, MA, hydro, hstat, ctrl, out):
        # One contiguous chunk of vehicles per thread, each done by the serial kernel.
        N = X.shape[0]
        nth = numba.get_num_threads()
        chunk = (N + nth - 1) // nth
        for t in numba.prange(nth):
            lo = t * chunk
            hi = min(N, lo + chunk)
            if lo < hi:
                Ut = U[lo:hi] if U.shape[0] > 1 else U
                Ct = C[lo:hi] if C.shape[0] > 1 else C
                XSt = XS[lo:hi] if XS.shape[0] > 1 else XS
                Mt = Minv[lo:hi] if Minv.shape[0] > 1 else Minv
                At = MA[lo:hi] if MA.shape[0] > 1 else MA
                Kt = Cur[lo:hi] if Cur.shape[0] > 1 else Cur
                _kernel(X[lo:hi], Ut, Kt, Ct, XSt, Mt, At, hydro, hstat, ctrl, out[lo:hi])


#: Smallest batch for which the parallel kernel is used when more than one thread is set.
PARALLEL_MIN_BATCH = 256


class CompiledDerivative:
    """A compiled state derivative bound to one model (pack once, call many times).

    Parameters
    ----------
    model : Model
        Compiled NumPy model; its coefficients are packed once here.

    Raises
    ------
    RuntimeError
        If numba is not installed.
    """

    def __init__(self, model: Model) -> None:
        if not HAVE_NUMBA:
            raise RuntimeError("numba is not installed (pip install numba)")
        self.model = model
        self.C, self.XS, self.Minv, self.MA = pack(model)
        self._nocur = np.zeros((0, 3))

    def __call__(self, x: np.ndarray, u: np.ndarray, current_ned: np.ndarray | None = None,
                 out: np.ndarray | None = None) -> np.ndarray:
        """dx/dt for states ``x`` (N, 12); see :meth:`auvcli.vehicle.dynamics.Model.derivative`."""
        X = np.ascontiguousarray(x, dtype=float)
        if X.ndim != 2:
            raise ValueError("compiled kernel: states must have shape (N, 12)")
        Uin = np.ascontiguousarray(np.atleast_2d(np.asarray(u, dtype=float)))
        if self.C.shape[0] > 1 and self.C.shape[0] != X.shape[0]:
            raise ValueError("compiled kernel: parameter batch must equal the state batch")
        cur = self._nocur if current_ned is None else np.ascontiguousarray(
            np.atleast_2d(np.asarray(current_ned, dtype=float)))
        if out is None:
            out = np.empty_like(X)
        # The serial kernel compiles in ~1.3 s (the parallel one in ~2.8 s), so the parallel
        # wrapper is only compiled and used when more than one numba thread is in force.
        kern = _kernel_parallel if (X.shape[0] >= PARALLEL_MIN_BATCH and numba.get_num_threads() > 1) else _kernel
        kern(X, Uin, cur, self.C, self.XS, self.Minv, self.MA, self.model.hydrodynamics,
             self.model.hydrostatics, self.model.controls, out)
        return out
