"""Optional compiled (numba) kernel of the 6-DOF state derivative.

The NumPy implementation in :mod:`auvcli.vehicle.dynamics` is the reference; this kernel
evaluates exactly the same equations, one vehicle per loop iteration, and the tests check it
against the reference. With more than one numba thread in force (``numba.set_num_threads``),
large batches are split into one contiguous chunk per thread (``_kernel_parallel``); the
result does not depend on the thread count. It is used for large
batches (Monte Carlo, benchmarks) when numba is installed; everything works without it.

Supported shapes: states ``(N, 12)``, inputs ``(N, 3|5)`` or ``(3|5,)``, current
``(N, 3)``, ``(3,)`` or ``None``, parameters single or batched with batch ``(N,)``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from auvcli.vehicle import kinematics
from auvcli.vehicle.dynamics import U_MIN, UCF_MIN, Model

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


#: Coefficients packed into one array, in this order (rows of ``pack(model)``).
COEFS = (
    "Xvv", "Xww", "Xvr", "Xwq", "Xvp", "Xqq", "Xrr", "Xpr", "Xpp",
    "Yv", "Yvw", "Yp", "Yr", "Yvq", "Ywp", "Ywr", "Ypq", "Yqr",
    "Zw", "Zvv", "Zq", "Zvp", "Zvr", "Zpp", "Zpr", "Zrr",
    "Kv", "Kvw", "Kp", "Kr", "Kvq", "Kwp", "Kwr", "Kpq", "Kqr",
    "Muw", "Mvv", "Muq", "Mvp", "Mvr", "Mpp", "Mpr", "Mrr",
    "Nv", "Nvw", "Np", "Nr", "Nvq", "Nwp", "Nwr", "Npq", "Nqr",
    "Xrdr", "Xqds", "Xqdb2", "Xvdr", "Xwds", "Xwdb2", "Xdsds", "Xdrdr", "Xqdsn", "Xwdsn",
    "Xdsdsn", "Ydr", "Zds", "Zdb2", "Zqn", "Zwn", "Zdsn", "Kpn", "Kprop", "Kdb2",
    "Mqn", "Mwn", "Mdsn", "Mds", "Mdb2", "Nprop", "Ndr",
    "m", "xg", "yg", "zg", "Ix", "Iy", "Iz", "Ixy", "Iyz", "Ixz", "W", "B", "xb", "yb", "zb",
    "thrust", "Ct1", "cfy", "cfz",
)


def pack(model: Model) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients ``(Pb, n_coef)``, stations ``(Pb, n_st)``, M^-1 and M_A ``(Pb, 6, 6)``."""
    P = model.batch_shape
    if len(P) > 1:
        raise ValueError("the compiled kernel supports at most one parameter batch axis")
    Pb = P[0] if P else 1
    k = model.k
    C = np.empty((Pb, len(COEFS)))
    for j, name in enumerate(COEFS):
        C[:, j] = np.broadcast_to(k[name], P).reshape(-1) if P else float(k[name])
    xs = np.ascontiguousarray(np.asarray(k["xs"]).reshape(Pb, -1))
    Minv = np.ascontiguousarray(model.M_inv.reshape(Pb, 6, 6))
    MA = np.ascontiguousarray(model.M_A.reshape(Pb, 6, 6))
    return np.ascontiguousarray(C), xs, Minv, MA


if HAVE_NUMBA:  # pragma: no branch
    #: The kinematics of :mod:`auvcli.vehicle.kinematics` (one source), inlined in numba IR on scalars.
    ned_from_body = numba.njit(inline="always")(kinematics.ned_from_body)
    body_from_ned = numba.njit(inline="always")(kinematics.body_from_ned)
    euler_rates = numba.njit(inline="always")(kinematics.euler_rates)
    safe_cos = numba.njit(inline="always")(kinematics.safe_cos_scalar)

    _inline = numba.njit(inline="always", fastmath=False)

    @_inline
    def _rigid_body(C, jr, u, v, w, p, q, r):
        # -C_RB(nu) nu (Fossen 2021, eq. 3.63): (X, Y, Z, K, M, N)
        m = C[jr, 79]
        xg = C[jr, 80]
        yg = C[jr, 81]
        zg = C[jr, 82]
        c1 = q * w - r * v
        c2 = r * u - p * w
        c3 = p * v - q * u
        d1 = q * zg - r * yg
        d2 = r * xg - p * zg
        d3 = p * yg - q * xg
        e1 = q * d3 - r * d2
        e2 = r * d1 - p * d3
        e3 = p * d2 - q * d1
        f1 = yg * c3 - zg * c2
        f2 = zg * c1 - xg * c3
        f3 = xg * c2 - yg * c1
        h1 = C[jr, 83] * p - C[jr, 86] * q - C[jr, 88] * r
        h2 = -C[jr, 86] * p + C[jr, 84] * q - C[jr, 87] * r
        h3 = -C[jr, 88] * p - C[jr, 87] * q + C[jr, 85] * r
        g1 = q * h3 - r * h2
        g2 = r * h1 - p * h3
        g3 = p * h2 - q * h1
        return -m * (c1 + e1), -m * (c2 + e2), -m * (c3 + e3), -(m * f1 + g1), -(m * f2 + g2), -(m * f3 + g3)

    @_inline
    def _hydro(C, jr, ur, vr, wr, p, q, r):
        # the hydrodynamic derivative terms on the velocity relative to the water (added to X .. N)
        pp = p * p
        qq = q * q
        rr = r * r
        pq = p * q
        pr = p * r
        qr = q * r
        vv = vr * vr
        ww = wr * wr
        uv = ur * vr
        uw = ur * wr
        vw = vr * wr
        return ((C[jr, 0] * vv + C[jr, 1] * ww + C[jr, 2] * vr * r + C[jr, 3] * wr * q + C[jr, 4] * vr * p
                 + C[jr, 5] * qq + C[jr, 6] * rr + C[jr, 7] * pr + C[jr, 8] * pp),
                (C[jr, 9] * uv + C[jr, 10] * vw + C[jr, 11] * ur * p + C[jr, 12] * ur * r + C[jr, 13] * vr * q
                 + C[jr, 14] * wr * p + C[jr, 15] * wr * r + C[jr, 16] * pq + C[jr, 17] * qr),
                (C[jr, 18] * uw + C[jr, 19] * vv + C[jr, 20] * ur * q + C[jr, 21] * vr * p + C[jr, 22] * vr * r
                 + C[jr, 23] * pp + C[jr, 24] * pr + C[jr, 25] * rr),
                (C[jr, 26] * uv + C[jr, 27] * vw + C[jr, 28] * ur * p + C[jr, 29] * ur * r + C[jr, 30] * vr * q
                 + C[jr, 31] * wr * p + C[jr, 32] * wr * r + C[jr, 33] * pq + C[jr, 34] * qr),
                (C[jr, 35] * uw + C[jr, 36] * vv + C[jr, 37] * ur * q + C[jr, 38] * vr * p + C[jr, 39] * vr * r
                 + C[jr, 40] * pp + C[jr, 41] * pr + C[jr, 42] * rr),
                (C[jr, 43] * uv + C[jr, 44] * vw + C[jr, 45] * ur * p + C[jr, 46] * ur * r + C[jr, 47] * vr * q
                 + C[jr, 48] * wr * p + C[jr, 49] * wr * r + C[jr, 50] * pq + C[jr, 51] * qr))

    @_inline
    def _crossflow(C, XS, jr, nst, vr, wr, q, r):
        # strip theory over the hull: sums (Y, Z, M, N) of the station integrands (subtracted / added)
        sy = 0.0
        sz = 0.0
        sm = 0.0
        sn = 0.0
        for s in range(nst):
            xx = XS[jr, s]
            vx = vr + xx * r
            wx = wr - xx * q
            vx2 = vx * vx
            wx2 = wx * wx
            ucf = np.sqrt(vx2 + wx2)
            if ucf < UCF_MIN:
                ucf = UCF_MIN
            dd = (C[jr, 96] * vx2 + C[jr, 97] * wx2) / ucf
            dv = dd * vx
            dw = dd * wx
            sy += dv
            sz += dw
            sm += dw * xx
            sn += dv * xx
        return sy, sz, sm, sn

    @_inline
    def _hydrostatics(C, jr, cf, sf, ct, st):
        # g(eta), the terms subtracted from X, added to Y, Z, subtracted from K, M, N
        W = C[jr, 89]
        Bb = C[jr, 90]
        wb = W - Bb
        gx = C[jr, 80] * W - C[jr, 91] * Bb
        gy = C[jr, 81] * W - C[jr, 92] * Bb
        gz = C[jr, 82] * W - C[jr, 93] * Bb
        return (wb * st, wb * ct * sf, wb * ct * cf, -gy * ct * cf + gz * ct * sf, gz * st + gx * ct * cf,
                -gx * ct * sf - gy * st)

    @_inline
    def _controls(C, jr, U, ur_, nu_in, ur, vr, wr, p, q, r):
        # fins, propeller and propulsion (added to X .. N)
        dr = U[ur_, 0]
        ds = U[ur_, 1]
        n = U[ur_, 2]
        db = 0.0
        if nu_in >= 5:
            db = U[ur_, 3] + U[ur_, 4]
        uu = ur * ur
        a = 0.012 * n
        us = ur if ur > U_MIN else U_MIN
        prop = a / us
        ctv = C[jr, 95] * abs(prop) * prop
        sgn = 1.0 if n > 0 else (-1.0 if n < 0 else 0.0)
        eps = -1.0 + sgn * (np.sqrt(abs(ctv) + 1.0) - 1.0) / (np.sqrt(C[jr, 95] + 1.0) - 1.0)
        return ((C[jr, 52] * ur * r * dr + (C[jr, 53] * ds + C[jr, 54] * db) * ur * q
                 + C[jr, 55] * ur * vr * dr + (C[jr, 56] * ds + C[jr, 57] * db) * ur * wr
                 + (C[jr, 58] * ds * ds + C[jr, 59] * dr * dr) * uu
                 + (C[jr, 60] * ur * q * ds + C[jr, 61] * ur * wr * ds + C[jr, 62] * uu * ds * ds) * eps
                 + C[jr, 94] * (a * abs(a) - ur * abs(ur))),
                C[jr, 63] * uu * dr,
                (C[jr, 64] * ds + C[jr, 65] * db) * uu + (C[jr, 66] * ur * q + C[jr, 67] * ur * wr
                                                          + C[jr, 68] * uu * ds) * eps,
                C[jr, 69] * ur * p * eps + C[jr, 70] * uu + C[jr, 71] * uu * db,
                (C[jr, 72] * ur * q + C[jr, 73] * ur * wr + C[jr, 74] * uu * ds) * eps + (
                    C[jr, 75] * ds + C[jr, 76] * db) * uu,
                C[jr, 77] * uu + C[jr, 78] * uu * dr)

    @_inline
    def _added_mass(MA, jr, p, q, r, ucb, vcb, wcb):
        # M_A acting on the relative acceleration: M_A [-(omega x v_c,body), 0] (added to tau)
        a1 = -(q * wcb - r * vcb)
        a2 = -(r * ucb - p * wcb)
        a3 = -(p * vcb - q * ucb)
        return (MA[jr, 0, 0] * a1 + MA[jr, 0, 1] * a2 + MA[jr, 0, 2] * a3,
                MA[jr, 1, 0] * a1 + MA[jr, 1, 1] * a2 + MA[jr, 1, 2] * a3,
                MA[jr, 2, 0] * a1 + MA[jr, 2, 1] * a2 + MA[jr, 2, 2] * a3,
                MA[jr, 3, 0] * a1 + MA[jr, 3, 1] * a2 + MA[jr, 3, 2] * a3,
                MA[jr, 4, 0] * a1 + MA[jr, 4, 1] * a2 + MA[jr, 4, 2] * a3,
                MA[jr, 5, 0] * a1 + MA[jr, 5, 1] * a2 + MA[jr, 5, 2] * a3)

    @cached_njit(fastmath=False)
    def derivative_rows(X, xs_, U, us_, Cur, cs_, model, flags, out, io, nrows):
        # dx/dt of nrows vehicles: vehicle r (0 <= r < nrows) has state X[ix + r sx] (12,), inputs
        # U[iu + r su] (nu_in,), current Cur[ic + r sc] (3,) (read only when has_cur), coefficients
        # C[j + r sj], stations XS[j + r sj] (nst,), M^-1 and M_A Minv, MA[j + r sj] (6, 6), and
        # writes out[io + r] (12,); xs_ = (ix, sx), us_ = (iu, su, nu_in), cs_ = (ic, sc),
        # model = (C, j, sj, XS, nst, Minv, MA), flags = (has_cur, hydro, hstat, ctrl). Rows are
        # addressed by index, never sliced: a slice or a call per vehicle costs as much as a third of
        # the derivative. The batch kernel calls it once for all rows; the plant kernel of the
        # compiled closed loop once per RK4 stage for a group of runs.
        ix, sx = xs_
        iu, su, nu_in = us_
        ic, sc = cs_
        C, j, sj, XS, nst, Minv, MA = model
        has_cur, hydro, hstat, ctrl = flags
        for r0 in range(nrows):
            rr_ = np.int64(r0)
            xr = ix + rr_ * sx
            ur_ = iu + rr_ * su
            cr = ic + rr_ * sc
            jr = j + rr_ * sj
            orow = io + rr_
            u = X[xr, 0]
            v = X[xr, 1]
            w = X[xr, 2]
            p = X[xr, 3]
            q = X[xr, 4]
            r = X[xr, 5]
            cf = np.cos(X[xr, 9])
            sf = np.sin(X[xr, 9])
            ct = np.cos(X[xr, 10])
            st = np.sin(X[xr, 10])
            cp = np.cos(X[xr, 11])
            sp = np.sin(X[xr, 11])
            ucb = 0.0
            vcb = 0.0
            wcb = 0.0
            if has_cur:
                ucb, vcb, wcb = body_from_ned(cf, sf, ct, st, cp, sp, Cur[cr, 0], Cur[cr, 1], Cur[cr, 2])
            ur = u - ucb
            vr = v - vcb
            wr = w - wcb
            FX, FY, FZ, FK, FM, FN = _rigid_body(C, jr, u, v, w, p, q, r)
            if hydro:
                hx, hy, hz, hk, hm, hn = _hydro(C, jr, ur, vr, wr, p, q, r)
                FX += hx
                FY += hy
                FZ += hz
                FK += hk
                FM += hm
                FN += hn
                sy, sz, sm, sn = _crossflow(C, XS, jr, nst, vr, wr, q, r)
                FY -= sy
                FZ -= sz
                FM += sm
                FN -= sn
            if hstat:
                gx_, gy_, gz_, gk, gm, gn = _hydrostatics(C, jr, cf, sf, ct, st)
                FX -= gx_
                FY += gy_
                FZ += gz_
                FK -= gk
                FM -= gm
                FN -= gn
            if ctrl:
                tx, ty, tz, tk, tm, tn = _controls(C, jr, U, ur_, nu_in, ur, vr, wr, p, q, r)
                FX += tx
                FY += ty
                FZ += tz
                FK += tk
                FM += tm
                FN += tn
            if has_cur and hydro:
                ax, ay, az, ak, am, an = _added_mass(MA, jr, p, q, r, ucb, vcb, wcb)
                FX += ax
                FY += ay
                FZ += az
                FK += ak
                FM += am
                FN += an
            for k in range(6):
                out[orow, k] = (Minv[jr, k, 0] * FX + Minv[jr, k, 1] * FY + Minv[jr, k, 2] * FZ
                                + Minv[jr, k, 3] * FK + Minv[jr, k, 4] * FM + Minv[jr, k, 5] * FN)
            xd, yd, zd = ned_from_body(cf, sf, ct, st, cp, sp, u, v, w)
            out[orow, 6] = xd
            out[orow, 7] = yd
            out[orow, 8] = zd
            phid, thetad, psid = euler_rates(cf, sf, safe_cos(ct), st, p, q, r)
            out[orow, 9] = phid
            out[orow, 10] = thetad
            out[orow, 11] = psid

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
