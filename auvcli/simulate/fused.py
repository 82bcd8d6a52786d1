"""The fused compiled loop, written from the block list.

:func:`runner` packs every block's compiled form (``block.kernel(kctx)``, see
:mod:`auvcli.simulate.kernel`) and flies the runs in one numba function whose source
:func:`source` writes from the kernels in loop order: references, channels, actuator, observers,
then one classical RK4 step of the plant and the divergence check (the order and arithmetic of
:func:`auvcli.simulate.loop.run`). The source goes to a file in the cache folder named by a
digest of itself and of the kernels' source files, so numba's disk cache holds one compiled loop
per block combination, stamped by :mod:`auvcli.jitcache` with every source it imports.

Runs are flown in groups of :data:`auvcli.simulate.compiled.LANES` in lockstep: the control blocks run one vehicle at a
time, and each RK4 stage evaluates the derivative of the whole group in one call, so the CPU
overlaps independent vehicles (one vehicle's four stages are strictly sequential). Every
vehicle's arithmetic is the same as when flown alone.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

#: The loop looks at its stop flag every this many steps (see :func:`auvcli.simulate.compiled.interruptible`).
STOP_EVERY = 1024

_LOADED: dict[str, object] = {}

_HEAD = """\"\"\"The fused closed loop of one block combination (written by auvcli.simulate.fused; do not edit).\"\"\"
# kernel sources: {digest}
import numpy as np

from auvcli.simulate.blocks.kernels._jit import loop_kernel
{imports}

STOP_EVERY = {stop_every}


@loop_kernel
def fly(lo, hi, X, run, work, plant, refs, chans, act, obs):
    h, n_steps, flag, nval, u_hold, divt, divk, stop = run
    # work rows (see auvcli.simulate.fused.work): S block b of L rows (lane l in row b L + l): 0 state,
    # 1 stage state, 2 .. 5 k1 .. k4; XP the state before the step (flag mode restores it); U3, F, CW
    # the actuator positions, disturbance force and current at t, t + h/2, t + h (blocks 0, 1, 2);
    # V the references and signals by slot; io the command, actual position, saturated (1/0) at t
    S, XP, U3, F, CW, alive, V, io = work
{unpack}
    h2 = 0.5 * h
    L = XP.shape[0]
    for g0 in range(lo, hi, L):
        nl = min(L, hi - g0)
        for ln in range(nl):
            for q in range(12):
                S[ln, q] = X[g0 + ln, q]
            alive[ln] = True
        nalive = nl
        for k in range(n_steps + 1):
            if k % STOP_EVERY == 0 and stop[0] != 0:
                return  # interrupted: the results are discarded
            t = k * h
            for ln in range(nl):
                if not alive[ln]:
                    continue
                i = g0 + ln
                {p_at}(pd, i, t, CW, F, ln)
{references}
                for q in range(3):
                    io[0, q] = u_hold[i, q]
{channels}
                {a_step}(ad, i, io, U3, ln, h)
{observers}
                if k < n_steps:
                    if flag:
                        for q in range(12):
                            XP[ln, q] = S[ln, q]
                    {p_at}(pd, i, t + h2, CW, F, L + ln)
                    {p_at}(pd, i, t + h, CW, F, 2 * L + ln)
            if k == n_steps:
                break
            for sg in range(4):
                {p_deriv}(pv, g0, nl, S, sg, U3, CW, F)
                if sg < 3:
                    io_ = (sg + 2) * L
                    hh = h if sg == 2 else h2
                    for ln in range(nl):
                        if alive[ln]:
                            for q in range(12):
                                S[L + ln, q] = S[io_ + ln, q] * hh + S[ln, q]
            hs = h / 6.0
            for ln in range(nl):
                if not alive[ln]:
                    continue
                ok = True
                for q in range(12):
                    S[ln, q] += ((((S[3 * L + ln, q] + S[4 * L + ln, q]) * 2.0) + S[2 * L + ln, q])
                                 + S[5 * L + ln, q]) * hs
                    if not np.isfinite(S[ln, q]):
                        ok = False
                {a_adv}(ad, g0 + ln, U3, ln)
                if not ok:
                    i = g0 + ln
                    if flag:
                        if divt[i] != divt[i]:
                            divt[i] = t + h
                        for q in range(12):
                            S[ln, q] = XP[ln, q]
                    else:
                        divk[i] = k
                        for q in range(12):
                            X[i, q] = S[ln, q]
                        alive[ln] = False
                        nalive -= 1
            if nalive == 0:
                break
        for ln in range(nl):
            if alive[ln]:
                for q in range(12):
                    X[g0 + ln, q] = S[ln, q]
"""


def _where(fn) -> tuple[str, str]:
    """(module, name) of a kernel (a numba dispatcher or a plain function)."""
    py = getattr(fn, "py_func", fn)
    return py.__module__, py.__name__


def source(loop_kernels) -> str:
    """The source of the fused loop for the kernels of each place, in loop order.

    Parameters
    ----------
    loop_kernels : dict
        ``plant``, ``act``: (step, advance, number of fields, number of advance fields);
        ``refs``, ``chans``, ``obs``: lists of (step, number of fields); kernels as (module, name).

    Returns
    -------
    str
    """
    names: dict[tuple[str, str], str] = {}

    def alias(where: tuple[str, str]) -> str:
        if where not in names:
            names[where] = f"_k{len(names)}"
        return names[where]

    def fields(var: str, src: str, n: int) -> tuple[str, str]:
        """The unpacking of tuple ``src`` into ``n`` locals, and their list."""
        locs = ", ".join(f"{var}_{q}" for q in range(n))
        return (f"    {locs}{',' if n == 1 else ''} = {src}" if n else ""), locs

    p_step, p_adv, pn, pvn = loop_kernels["plant"]
    a_step, a_adv, an, _ = loop_kernels["act"]
    unpack, pd = fields("pd", "plant[0]", pn)
    u2, pv = fields("pv", "plant[1]", pvn)
    u3, ad = fields("ad", "act", an)
    unpack = [unpack, u2, u3]
    ind = " " * 16
    lines: dict[str, list[str]] = {"references": [], "channels": [], "observers": []}
    tails = {"references": "i, t, S, ln, V", "channels": "i, t, S, ln, V, io, CW",
             "observers": "i, k, t, S, ln, V, io, F"}
    for key, group, var in (("references", "refs", "r"), ("channels", "chans", "c"), ("observers", "obs", "o")):
        for j, (w, n) in enumerate(loop_kernels[group]):
            u, locs = fields(f"{var}{j}", f"{group}[{j}]", n)
            unpack.append(u)
            lines[key].append(f"{ind}{alias(w)}({locs + ', ' if n else ''}{tails[key]})")
    sens = loop_kernels.get("sens") or []
    for j, (w, n) in enumerate(sens):
        u, locs = fields(f"s{j}", f"sens[{j}]", n)
        unpack.append(u)
        lines.setdefault("sensors", []).append(f"{ind}{alias(w)}({locs + ', ' if n else ''}i, t, S, ln, CW, M, MC)")
    imports = "\n".join(f"from {m} import {n} as {a}" for (m, n), a in names.items())
    body = {k: "\n".join(v) if v else f"{ind}pass" for k, v in lines.items() if k != "sensors"}
    text = _HEAD.format(digest="{digest}", imports="{imports}", stop_every=STOP_EVERY,
                        unpack="\n".join(u for u in unpack if u), p_at=alias(p_step), p_deriv=alias(p_adv),
                        a_step=alias(a_step), a_adv=alias(a_adv), **body)
    text = text.replace("(pd, ", f"({pd}, ").replace("(pv, ", f"({pv}, ").replace("(ad, ", f"({ad}, ")
    if sens:
        text = _sensed(text, lines["sensors"], pd)
    imports = "\n".join(f"from {m} import {n} as {a}" for (m, n), a in names.items())
    # every source the kernels import (a user's kernel calling a helper in another of their files too)
    files = sorted({str(f) for (m, _n) in names for f in _sources(_file_of(m))})
    digest = hashlib.sha256("\n".join(files).encode() + b"".join(_file_digest(f) for f in files)).hexdigest()[:16]
    return text.replace("{digest}", digest).replace("{imports}", imports)


def _sensed(text: str, calls: list[str], pd: str) -> str:
    """The loop ``text`` with the sensor stage (see :mod:`auvcli.simulate.kernel`): after the plant's
    ``at`` of t, M and MC start as copies of the state and the current and the sensors write them;
    references and channels then read M and MC in the place of S and CW."""
    ind = " " * 16
    at = f"({pd}, i, t, CW, F, ln)\n"
    stage = "\n".join([f"{ind}for q in range(12):", f"{ind}    M[ln, q] = S[ln, q]", f"{ind}for q in range(3):",
                        f"{ind}    MC[ln, q] = CW[ln, q]", *calls]) + "\n"
    for old, new in ((at, at + stage), ("i, t, S, ln, V)\n", "i, t, M, ln, V)\n"),
                     ("i, t, S, ln, V, io, CW)\n", "i, t, M, ln, V, io, MC)\n"),
                     ("chans, act, obs):\n", "chans, act, obs, sens):\n"),
                     ("V, io = work\n", "V, io, M, MC = work\n")):
        assert old in text, old
        text = text.replace(old, new)
    return text


def loaded() -> list:
    """The compiled loops loaded in this process (numba dispatchers)."""
    return list(_LOADED.values())


def work(L: int, nval: int, sensed: bool = False, lanes_contiguous: bool = False) -> tuple:
    """The loop's work arrays for groups of ``L`` runs and ``nval`` reference and signal slots (one set
    per thread; the compiled loop allocates nothing, so it runs without numba's reference counting);
    ``sensed``: also the measured state M (L, 12) and current MC (L, 3) of the sensor stage.

    ``lanes_contiguous`` (the plant's SoA stage, :attr:`KernelContext.lanes_contiguous
    <auvcli.simulate.kernel.KernelContext.lanes_contiguous>`): S, U3 and CW Fortran-ordered, the lanes of a
    block contiguous; else C-ordered, each vehicle's 12 states contiguous, so the loop's per-vehicle sums
    over them vectorise (one vehicle, scalar rows: 1.45x the vehicle-steps/s of the Fortran order; the same
    operations, the same bits)."""
    order = "F" if lanes_contiguous else "C"
    base = (np.empty((6 * L, 12), order=order), np.empty((L, 12)), np.empty((3 * L, 3), order=order),
            np.zeros((3 * L, 2)), np.zeros((3 * L, 3), order=order), np.zeros(L, np.bool_), np.zeros(max(nval, 1)),
            np.zeros((3, 3)))
    return (*base, np.zeros((L, 12)), np.zeros((L, 3))) if sensed else base


_FILES: dict[tuple[str, int], str] = {}


def _file_of(module: str) -> str:
    """The resolved source file of the loaded module ``module`` (its name when it has none)."""
    mod = sys.modules.get(module)
    key = (module, id(mod))
    if key not in _FILES:
        try:
            _FILES[key] = str(Path(inspect.getsourcefile(mod)).resolve()) if mod is not None else module
        except TypeError:  # a module without a file
            _FILES[key] = module
    return _FILES[key]


@functools.cache
def _sources(path: str) -> tuple:
    """``path`` and every source it imports (:func:`auvcli.jitcache.source_files`; a module without a
    file: its name alone)."""
    from auvcli.jitcache import source_files

    return source_files(path) if Path(path).is_file() else (path,)


_DIGESTS: dict[str, tuple] = {}


def _file_digest(path: str) -> bytes:
    """SHA-256 of the file's bytes, read again only when its size or modification time changed (a
    short run pays a stat per source, not a read)."""
    try:
        st = os.stat(path)
        key = (st.st_mtime_ns, st.st_size, st.st_ino)
    except OSError:
        return b""
    seen = _DIGESTS.get(path)
    if seen is None or seen[0] != key:
        seen = (key, hashlib.sha256(_read(path)).digest())
        _DIGESTS[path] = seen
    return seen[1]


def _read(path: str) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError:
        return b""


def _folder() -> Path:
    """A writable folder for the generated sources (next to numba's cache)."""
    for base in (os.environ.get("NUMBA_CACHE_DIR"), os.environ.get("XDG_CACHE_HOME"),
                 os.path.join(os.path.expanduser("~"), ".cache"), tempfile.gettempdir()):
        if not base:
            continue
        folder = Path(base) / "auvcli-fused"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if os.access(folder, os.W_OK):
                return folder
        except OSError:
            continue
    raise OSError("no writable folder for the compiled loop")


def compiled(src: str, attr: str | None = "fly") -> object:
    """The compiled ``fly`` of source ``src`` (written once to the cache folder; numba caches it).

    Parameters
    ----------
    src : str
        From :func:`source`.
    attr : str or None
        What of the module to return (None: the module, e.g. a user law's kernel module).
    """
    key = hashlib.sha256(src.encode()).hexdigest()[:20]
    fly = _LOADED.get(key) if attr == "fly" else None
    if fly is not None:
        return fly
    mod = sys.modules.get(f"auvcli_fly_{key}")
    if mod is None:
        path = _folder() / f"auvcli_fly_{key}.py"
        if not path.is_file() or path.read_text(encoding="utf-8", errors="replace") != src:
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(src, encoding="utf-8")
            os.replace(tmp, path)
        spec = importlib.util.spec_from_file_location(f"auvcli_fly_{key}", path)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = mod  # numba's cache finds the function's globals by the module name
        spec.loader.exec_module(mod)
    if attr != "fly":
        return mod if attr is None else getattr(mod, attr)
    _LOADED[key] = mod.fly
    return mod.fly


def without_kernel(loop) -> str | None:
    """Name of the first block of ``loop`` without a compiled form: a ``kernel`` method defined by its
    own class (a subclass may change the equations, so it flies compiled once it declares its kernel);
    None when every block has one."""
    for b in (loop.plant, *getattr(loop, "sensors", ()), *loop.references, *loop.channels, loop.actuator,
              *loop.observers):
        if not callable(type(b).__dict__.get("kernel")):
            return type(b).__name__
    return None


def pack(loop, x0: np.ndarray, dt: float, n_steps: int) -> tuple | str:
    """The kernels of ``loop``'s blocks for one run, packed in loop order.

    Returns
    -------
    tuple or str
        ``(kctx, plant, refs, chans, act, obs, sens)`` (Kernel objects), else the name of the block
        that has no compiled form for this run (or :data:`~auvcli.simulate.kernel.NOT_COMPILED`).
    """
    from auvcli.simulate.kernel import NOT_COMPILED, KernelContext

    pl = loop.plant
    B = len(x0)
    kctx = KernelContext(B, float(dt), int(n_steps), tuple(pl.state_names), getattr(pl, "current_ned", None),
                         x0, np.asarray(loop.u_hold, float))
    out = []
    for group in ((pl,), getattr(loop, "sensors", ()), loop.references, loop.channels, (loop.actuator,),
                  loop.observers):
        ks = []
        for b in group:
            k = b.kernel(kctx)
            if k is None or k is NOT_COMPILED:
                return NOT_COMPILED if k is NOT_COMPILED else type(b).__name__
            ks.append(k)
        out.append(ks)
    return kctx, out[0][0], out[2], out[3], out[4][0], out[5], out[1]


_ROWS = """\"\"\"One block's kernel over the rows of the NumPy loop (written by auvcli.simulate.fused).\"\"\"
# kernel sources: {digest}
from auvcli.vehicle.dynamics_numba import cached_njit
from {module} import {name} as _k


@cached_njit(fastmath=False)
def fly({args}):
{unpack}
    for i in range(B):
        _k({fields}{tail})
"""

#: The arguments of each place's kernel after its fields (see :mod:`auvcli.simulate.kernel`), with the
#: NumPy loop's arrays: run i is row i of X, V, IO, CW and F, and U3 holds the three stage times' blocks
#: of B rows.
ROW_CALLS = {"reference": "i, t, X, i, V[i]", "channel": "i, t, X, i, V[i], IO[i], CW",
             "actuator": "i, IO[i], U3, i, h", "advance": "i, U3, i", "observer": "i, k, t, X, i, V[i], IO[i], F",
             "sensor": "i, t, X, i, CW, M, MC"}
#: The row loop's arguments: ``fly(data, B, k, t, h, X, V, IO, U3, CW, F)``; a sensor's
#: ``fly(data, B, k, t, h, X, CW, M, MC)`` (M (B, 12), MC (B, 3) the measured state and current).
ROW_ARGS = {"sensor": "d, B, k, t, h, X, CW, M, MC"}


def row_loop(place: str, fn, n_fields: int) -> object:
    """The compiled loop over the rows that calls kernel ``fn`` (of place ``place``, see :data:`ROW_CALLS`)
    for every run of the NumPy loop: ``fly(data, B, k, t, h, X, V, IO, U3, CW, F)``.

    Parameters
    ----------
    place : str
        Key of :data:`ROW_CALLS`.
    fn : numba dispatcher
        The block's kernel.
    n_fields : int
        Number of fields of its ``data`` tuple.
    """
    module, name = _where(fn)
    locs = ", ".join(f"d_{q}" for q in range(n_fields))
    unpack = f"    {locs}{',' if n_fields == 1 else ''} = d" if n_fields else "    pass"
    file = _file_of(module)
    digest = hashlib.sha256(file.encode() + _read(file)).hexdigest()[:16]
    src = _ROWS.format(digest=digest, module=module, name=name, unpack=unpack,
                       fields=locs + ", " if n_fields else "", tail=ROW_CALLS[place],
                       args=ROW_ARGS.get(place, "d, B, k, t, h, X, V, IO, U3, CW, F"))
    return compiled(src)
