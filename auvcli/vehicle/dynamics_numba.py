"""Compiled (numba) rows of every registered vehicle model's state derivative, from its term functions.

One mechanism for every model of :mod:`auvcli.vehicle.models`: a model's equations are one terms module
(:mod:`auvcli.vehicle.dynamics_terms`, :mod:`auvcli.vehicle.remus100_terms`), plain Python on NumPy-compatible
values that its NumPy ``derivative`` runs on arrays, listing its functions in ``TERMS`` and the kinematics
they call in ``KINEMATICS``, with ``derivative(X, xr, U, us_, Cur, cr, par, jr, flags, out, orow)`` the row of
one vehicle. :func:`jit_terms` compiles those functions (inlined, calling each other), :func:`rows_of` binds
the row kernels written here (scalar: one vehicle per loop iteration) and in :mod:`auvcli.vehicle.dynamics_soa`
(structure of arrays, vectorised across vehicles) to them, and :class:`CompiledDerivative` is the one
batch-checking wrapper of either, the kernel the registry hands out (:meth:`VehicleModel.compiled
<auvcli.vehicle.models.VehicleModel.compiled>`). With more than one numba thread in force
(``numba.set_num_threads``), large scalar batches are split into one contiguous chunk per thread
(``_kernel_parallel``); the result does not depend on the thread count.

Supported shapes: states ``(N, 12)``, inputs ``(N, 3|5)`` or ``(3|5,)``, current
``(N, 3)``, ``(3,)`` or ``None``, parameters single or batched with batch ``(N,)``.
"""

from __future__ import annotations

import importlib
import types
from collections.abc import Callable
from typing import Any

import numpy as np

# the registered models' terms: imported here so that an edit to any of them recompiles the rows
# (auvcli.jitcache stamps a cached function with the sources its file imports; tested)
from auvcli.vehicle import dynamics_terms, kinematics, remus100_terms, sincos  # noqa: F401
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


def pack(model: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A compiled model's arrays with one batch axis: coefficients ``(Pb, n_coef)`` (columns of its terms'
    ``COEFS``), stations ``(Pb, n_st)``, M^-1 and M_A ``(Pb, 6, 6)``.

    Views of the model's ``C``, ``XS``, ``M_inv`` and ``M_A`` (the arrays its NumPy derivative reads),
    ``Pb`` = 1 for one vehicle.
    """
    P = model.batch_shape
    if len(P) > 1:
        raise ValueError("the compiled kernel supports at most one parameter batch axis")
    Pb = P[0] if P else 1
    return (np.ascontiguousarray(model.C.reshape(Pb, -1)), np.ascontiguousarray(model.XS.reshape(Pb, -1)),
            np.ascontiguousarray(model.M_inv.reshape(Pb, 6, 6)), np.ascontiguousarray(model.M_A.reshape(Pb, 6, 6)))


def rebind(fn: Callable, name: str, ns: dict, deco: Callable) -> Any:
    """``fn``'s code object as a function called ``name`` whose globals are ``ns``, decorated by ``deco``.

    The name keeps numba's disk-cache entries of one template apart (numba keys them on the qualified
    name, and the bytecode is the same for every binding).
    """
    code = fn.__code__.replace(co_name=name, co_qualname=name)
    f = types.FunctionType(code, ns, name, fn.__defaults__)
    f.__qualname__, f.__module__, f.__doc__ = name, fn.__module__, fn.__doc__
    return deco(f)


def bind_rows(templates: tuple, base: dict, suffix: str, **names: Any) -> dict:
    """Row-kernel templates bound to one model: each ``(fn, decorator)`` compiled as ``<name>_<suffix>`` with
    the globals ``base`` plus ``names`` (its terms), the templates calling each other by their own names."""
    ns = {**base, **names}
    for fn, deco in templates:
        ns[fn.__name__] = rebind(fn, f"{fn.__name__}_{suffix}", ns, deco)
    return ns


def derivative_rows(X, xs_, U, us_, Cur, cs_, model, flags, out, io, nrows) -> None:
    """dx/dt of nrows vehicles: vehicle r (0 <= r < nrows) has state X[ix + r sx] (12,), inputs U[iu + r su]
    (nu_in,), current Cur[ic + r sc] (3,) (read only when has_cur), coefficients C[j + r sj], stations XS[j + r sj]
    (nst,), M^-1 and M_A Minv, MA[j + r sj] (6, 6), and writes out[io + r] (12,); xs_ = (ix, sx), us_ = (iu, su,
    nu_in), cs_ = (ic, sc), model = (C, j, sj, XS, nst, Minv, MA), flags = (has_cur, hydro, hstat, ctrl). Rows are
    addressed by index, never sliced: a slice or a call per vehicle costs as much as a third of the derivative. The
    batch kernel calls it once for all rows; the plant kernel of the compiled closed loop once per RK4 stage for a
    group of runs. Each row is the model's terms.derivative, the function its NumPy derivative runs once on arrays."""
    ix, sx = xs_
    iu, su, nu_in = us_
    ic, sc = cs_
    C, j, sj, XS, nst, Minv, MA = model
    par = (C, XS, nst, Minv, MA)
    for r0 in range(nrows):
        rr_ = np.int64(r0)
        # _derivative: the model's terms.derivative, a global of each binding (rows_of)
        _derivative(X, ix + rr_ * sx, U, (iu + rr_ * su, nu_in), Cur, ic + rr_ * sc, par, j + rr_ * sj,  # noqa: F821
                    flags, out, io + rr_)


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


def _kernel_parallel(X, U, Cur, C, XS, Minv, MA, hydro, hstat, ctrl, out):
    # One contiguous chunk of vehicles per thread, each done by the serial kernel. Not cached: numba
    # cannot cache a parallel function that calls another dispatcher; it compiles in ~1 s, and only
    # when more than one thread is asked for.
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


_ROWS: dict[str, types.SimpleNamespace] = {}

if HAVE_NUMBA:  # pragma: no branch
    #: The kinematics of :mod:`auvcli.vehicle.kinematics` (one source), inlined in numba IR on scalars.
    ned_from_body = numba.njit(inline="always")(kinematics.ned_from_body)
    body_from_ned = numba.njit(inline="always")(kinematics.body_from_ned)
    euler_rates = numba.njit(inline="always")(kinematics.euler_rates)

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

    def jit_terms(terms: types.ModuleType, trig: str = "always", **options: Any) -> dict:
        """The functions ``terms.TERMS`` of a model's terms module compiled by numba (inlined into their
        callers), calling each other and the kinematics ``terms.KINEMATICS``, with the sin / cos of
        :func:`numpy_with_sincos` (inlined when ``trig`` is ``"always"``) and the njit ``options``.

        Each is the module's own code object run in a copy of its namespace in which the names of the
        other functions are their numba forms: one source, and NumPy keeps calling the plain functions
        (``numba.extending.register_jitable`` would do the same but compiles the NPS AUV II's derivative in
        ~19 s of CPU instead of ~1.4 s).
        """
        npx = numpy_with_sincos(trig, **options)

        def jit(mod: types.ModuleType, names: tuple, ns: dict) -> dict:
            for name in names:
                fn = getattr(mod, name)
                ns[name] = numba.njit(inline="always", **options)(types.FunctionType(fn.__code__, ns, name,
                                                                                      fn.__defaults__))
            return ns

        kns = jit(kinematics, terms.KINEMATICS, {**vars(kinematics), "np": npx})
        return jit(terms, terms.TERMS, {**vars(terms), "np": npx, **{k: kns[k] for k in terms.KINEMATICS}})

    #: The scalar row kernels (templates bound to each model's terms by :func:`rows_of`).
    ROW_KERNELS = ((derivative_rows, cached_njit(fastmath=False)), (_kernel, cached_njit(fastmath=False)),
                   (_kernel_parallel, numba.njit(parallel=True, cache=False, fastmath=False)))


def rows_of(entry: Any) -> types.SimpleNamespace:
    """The compiled rows of a registered model (a :class:`~auvcli.vehicle.models.VehicleModel`), built once.

    Returns
    -------
    types.SimpleNamespace
        ``derivative_rows`` (scalar rows, the signature above), ``kernel`` / ``kernel_parallel`` (whole
        batches), and the SoA forms of :mod:`auvcli.vehicle.dynamics_soa`: ``derivative_rows_soa``,
        ``rows_soa`` and ``kernel_soa`` (signatures there). The scalar rows call the terms with the trig
        called (compiles in 1/4 of the time), the SoA rows inline everything (vectorised across vehicles);
        both evaluate the same operations, so they give the same bits.
    """
    if not HAVE_NUMBA:
        raise RuntimeError("numba is not installed (pip install numba)")
    got = _ROWS.get(entry.name)
    if got is None:
        from auvcli.vehicle import dynamics_soa as ds

        terms = importlib.import_module(entry.terms)
        scalar = bind_rows(ROW_KERNELS, globals(), entry.name, _derivative=jit_terms(terms, "never")["derivative"])
        soa = bind_rows(ds.ROW_KERNELS, vars(ds), entry.name, _derivative=jit_terms(terms, **ds.OPTIONS)["derivative"])
        got = _ROWS[entry.name] = types.SimpleNamespace(
            derivative_rows=scalar["derivative_rows"], kernel=scalar["_kernel"],
            kernel_parallel=scalar["_kernel_parallel"], derivative_rows_soa=soa["derivative_rows_soa"],
            rows_soa=soa["rows_soa"], kernel_soa=soa["kernel_soa"])
    return got


#: Smallest batch for which the parallel kernel is used when more than one thread is set.
PARALLEL_MIN_BATCH = 256


class CompiledDerivative:
    """A registered model's compiled state derivative, bound to one compiled model (packed once, called many
    times): the scalar rows, or with ``soa`` the SoA rows (:mod:`auvcli.vehicle.dynamics_soa`; the same bits).

    States, inputs and currents are read in place when already in the kernel's order (C for the scalar rows,
    Fortran for the SoA ones), else copied once per call; the result is in that order unless ``out`` is given.

    Parameters
    ----------
    model : Model or Remus100Model (any registered compiled model)
        Compiled NumPy model, at most one batch axis; its arrays are packed once here.
    soa : bool
        Use the structure-of-arrays rows (vectorised across vehicles: large batches).

    Raises
    ------
    RuntimeError
        If numba is not installed.
    """

    def __init__(self, model: Any, soa: bool = False) -> None:
        if not HAVE_NUMBA:
            raise RuntimeError("numba is not installed (pip install numba)")
        from auvcli.vehicle.models import for_model

        self.model = model
        self.soa = soa
        self.rows = rows_of(for_model(model))
        self.C, self.XS, self.Minv, self.MA = pack(model)
        self._flags = (model.hydrodynamics, model.hydrostatics, model.controls)
        self._order = np.asfortranarray if soa else np.ascontiguousarray
        self._nocur = self._order(np.zeros((0, 3)))
        if soa:
            from auvcli.vehicle.dynamics_soa import pack_soa

            self.par = pack_soa(self.C, self.XS, self.Minv, self.MA)

    def __call__(self, x: np.ndarray, u: np.ndarray, current_ned: np.ndarray | None = None,
                 out: np.ndarray | None = None) -> np.ndarray:
        """dx/dt for states ``x`` (N, 12); see :meth:`auvcli.vehicle.dynamics.Model.derivative`."""
        X = self._order(x, dtype=float)
        if X.ndim != 2 or X.shape[1] != 12:
            raise ValueError("compiled kernel: states must have shape (N, 12)")
        n = X.shape[0]
        U = self._order(np.atleast_2d(np.asarray(u, dtype=float)))
        cur = self._nocur if current_ned is None else self._order(np.atleast_2d(np.asarray(current_ned, dtype=float)))
        for what, rows in (("parameter", self.C.shape[0]), ("input", U.shape[0]), ("current", max(cur.shape[0], 1))):
            if rows not in (1, n):
                raise ValueError(f"compiled kernel: the {what} batch must be 1 or equal the state batch")
        return self._soa(X, U, cur, out) if self.soa else self._scalar(X, U, cur, out)

    def _scalar(self, X, U, cur, out):
        if out is None:
            out = np.empty_like(X)
        # The serial kernel compiles in ~1.3 s (the parallel one in ~2.8 s), so the parallel
        # wrapper is only compiled and used when more than one numba thread is in force.
        big = X.shape[0] >= PARALLEL_MIN_BATCH and numba.get_num_threads() > 1
        (self.rows.kernel_parallel if big else self.rows.kernel)(X, U, cur, self.C, self.XS, self.Minv, self.MA,
                                                                  *self._flags, out)
        return out

    def _soa(self, X, U, cur, out):
        from auvcli.vehicle.dynamics_soa import static

        free = out is not None and out.flags.f_contiguous and not any(np.shares_memory(out, a) for a in (X, U, cur))
        res = out if free else np.empty(X.shape, order="F")  # noalias: out must not overlap an input
        cfg = static(self.XS.shape[1], (int(self.C.shape[0] > 1), int(U.shape[0] > 1), int(cur.shape[0] > 1)),
                     (cur.shape[0] > 0, *self._flags))
        self.rows.kernel_soa(X, U, cur, self.par, cfg, res)
        if out is not None and res is not out:
            out[...] = res
            return out
        return res
