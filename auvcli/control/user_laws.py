"""Your own controller in a file: load, check and describe a user's control law (``--laws FILE.py:Name``).

A user law replaces one plane's channel (the rudder of the yaw plane or the stern plane of the depth
plane) with the law's per-sample equations, written once in a Python file::

    import numpy as np

    class HeadingPD:
        plane = "yaw"                       # "yaw" (rudder) or "depth" (stern plane)
        parameters = {"kp": 0.6, "kd": 6.0}  # named constants, SI (p[0], p[1] in the law)
        memory = 1                          # per-run memory m[0] .. m[memory - 1], zero at the start

        @staticmethod
        def law(t, dt, x, e, ref, u_trim, p, m):
            return u_trim + p[0] * e[2] + p[1] * e[1]

or a function with that signature (``plane``, ``parameters``, ``memory`` then its attributes, by
default ``"yaw"``, none, 0). Every sample, for each run:

``t``, ``dt``
    time and sample period, s.
``x``
    the state (12: u v w p q r x y z phi theta psi; SI, NED, zyx Euler; the measured one with sensors).
``e``
    the plane's errors, as the sliding-mode law of that plane forms them: x_j - trim_j for its states
    (yaw: v, r, psi; depth: the plane's, e.g. q, theta, z), velocities relative to the water where that
    law is, the tracked state (psi, z) minus its reference, angles wrapped to [-pi, pi).
``ref``
    the tracked reference (psi_d rad, z_d m); ``u_trim`` the fin's trim angle, rad.
``p``, ``m``
    the parameters in the order of ``parameters`` and the memory, which the law may write.

It returns the fin command, rad (the actuator applies the fin limits). Written with indexing and
scalar functions only (no Python ``if`` on values: ``np.minimum``, ``np.maximum``, ``abs``, ``np.sign``,
``math.copysign``), the same law is compiled by numba on scalars (``x[5]`` is r of one run) and runs as
NumPy on every run at once (``x[5]`` is r of all runs): the simulation flies it compiled when numba compiles
it as the compiled loop does (without allocation: no ``np.where``, dict or list), else on the NumPy loop
with one notice. A raise or a non-finite command in flight is one line naming the law and the time.
:func:`load` refuses, in one line naming the file and Name, a missing file or
module, a missing Name, a wrong signature or attributes, and a law that raises on a sample.

The law's file is an input in use (no output replaces it or a folder holding it, even with ``--force``) and
is named on stderr with the other files read. Compiled, the law is bounds-checked: an index past ``x``,
``e``, ``p`` or ``m`` stops the run with one line. Its prints (at import, at the check at trim, in flight)
go to stderr, so that ``--json`` stays valid. Names differ from the shipped laws' and each other in more
than case (``Smc`` beside ``smc`` is refused).
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import importlib.util
import inspect
import math
import sys
from pathlib import Path

import numpy as np

from auvcli.errors import UsageError

#: The law's arguments, in order.
SIGNATURE = ("t", "dt", "x", "e", "ref", "u_trim", "p", "m")
#: Planes a law may command, and the errors ``e`` it receives (the shipped sliding-mode laws' states).
PLANES = ("yaw", "depth")
#: What a law spec looks like (the one-line refusals say it).
FORM = "FILE.py:Name or module:Name"
#: The law's signature in words.
SIGNATURE_TEXT = f"law({', '.join(SIGNATURE)}) -> fin command rad"
_MAX_MEMORY = 64


def is_user_law(name: str) -> bool:
    """True when ``name`` names a law in a file or module (``FILE.py:Name``, ``module:Name``)."""
    return ":" in str(name)


@dataclasses.dataclass(frozen=True)
class UserLaw:
    """A user's control law, loaded and checked.

    Attributes
    ----------
    spec : str
        As given (``examples/heading_pd.py:HeadingPD``).
    name : str
        The Name (the law's name in tables and JSON).
    module : str
        The module it was loaded as (in ``sys.modules``).
    file : str
        Its source file.
    digest : str
        Digest of the file's bytes (a new one after an edit).
    plane : str
        ``yaw`` or ``depth``.
    parameters : tuple of (str, float)
        Names and values, in the order of ``p``.
    memory : int
        Length of ``m``.
    fn : callable
        The law (plain Python).
    """

    spec: str
    name: str
    module: str
    file: str
    digest: str
    plane: str
    parameters: tuple
    memory: int
    fn: object

    @property
    def values(self) -> np.ndarray:
        """The parameter values, (k,)."""
        return np.array([v for _, v in self.parameters], float)

    def record(self) -> dict:
        """JSON-ready description (the law's name, where it is (shown relative, as every path), its plane
        and parameters)."""
        from auvcli.resources import display_path

        return {"law": self.name, "source": self.spec, "file": display_path(self.file), "plane": self.plane,
                "parameters": dict(self.parameters), "memory": self.memory}

    def __reduce__(self):
        """Pickled as its file (or module) and Name: loaded again where it is unpickled (a Dask worker)."""
        where = f"{self.file}:{self.name}" if self.module.startswith("auvcli_user_") else self.spec
        return _reloaded, (where, self.spec)

    def call(self, *args, flying: bool = False) -> object:
        """The law on ``args`` (a raise inside is one UsageError line naming the law; ``flying``: a sample of
        the run, named by its time ``args[0]``, :meth:`in_flight`)."""
        try:
            with quiet_stdout():  # a print in the law goes to stderr: stdout is the command's (its JSON)
                return self.fn(*args)
        except Exception as exc:  # noqa: BLE001 - the user's code: one line, no traceback
            if flying:
                raise self.in_flight(f"raised {type(exc).__name__}: {exc}", float(args[0])) from None
            raise UsageError(f"{self.spec}: the law raised {type(exc).__name__}: {exc} (it must return the fin "
                             f"command, rad, from {SIGNATURE_TEXT}, with NumPy on scalars or arrays)") from None

    def in_flight(self, what: str, t: float) -> UsageError:
        """The one line of the law failing on the sample at ``t`` s: ``what`` it did (``raised ...``,
        ``returned nan``), its name and file (compiled and on the NumPy loop alike)."""
        from auvcli.resources import display_path

        return UsageError(f"law {self.name} ({display_path(self.file)}) {what} at t = {t:.6g} s; allowed: a "
                          f"finite fin command, rad, on every sample ({SIGNATURE_TEXT})")


def _reloaded(where: str, spec: str) -> UserLaw:
    """The law loaded from ``where`` (its absolute file: a worker's folder may differ), named ``spec`` as the user
    wrote it (its messages show the path as given)."""
    return dataclasses.replace(load(where), spec=spec)


def split_laws(laws: str, check, option: str = "--laws") -> tuple[list[str], dict]:
    """A ``--laws`` list with users' laws among the shipped ones: the names flown (the shipped ones as
    ``check`` returns them, then each user law's Name) and Name -> :class:`UserLaw`.

    Parameters
    ----------
    laws : str
        Comma list (a user law ``FILE.py:Name`` / ``module:Name`` among them).
    check : callable
        The command's check of the shipped names (a comma list -> list of names).
    option : str
        How the option is named in messages.
    """
    items = [x.strip() for x in str(laws).split(",")]
    shipped = [x for x in items if not is_user_law(x)]
    names = list(check(",".join(shipped))) if shipped else []
    users: dict = {}
    for spec in (x for x in items if is_user_law(x)):
        law = load(spec)
        if _taken(law.name, [*names, *users, "all"]) or _shipped(law.name, check):
            raise UsageError(f"{option}: {spec}: the name {law.name} is taken (a shipped law or another of "
                             f"--laws): rename the class or function")
        users[law.name] = law
    return names + list(users), users


def config_laws(entries, file: str | None, key: str) -> tuple[tuple[str, ...], dict]:
    """A config's law list with users' laws among the shipped ones (``[autopilot] switching``): the names
    flown (a user law's Name in its place) and Name -> :class:`UserLaw`; a bad one is one line naming
    ``file`` and ``key``.

    Parameters
    ----------
    entries : sequence of str
    file : str or None
        The config file (for the message).
    key : str
        Its dotted key.
    """
    from auvcli.errors import ConfigError

    names: list[str] = []
    users: dict = {}
    for x in entries:
        if not is_user_law(x):
            names.append(x)
            continue
        try:
            law = load(x)
        except UsageError as exc:
            raise ConfigError(file, key, str(exc)) from None
        if _taken(law.name, [*names, *users]):
            raise ConfigError(file, key, f"{x}: the name {law.name} is taken (a shipped law or another entry): "
                                         "rename the class or function")
        users[law.name] = law
        names.append(law.name)
    return tuple(names), users


def _taken(name: str, others) -> bool:
    """True when ``name`` equals one of ``others`` but for case (the shipped names, the other laws): tables and
    a case-insensitive file system (``smc.mcap``, ``Smc.mcap``) would not tell them apart."""
    return name.casefold() in {str(o).casefold() for o in others}


def _shipped(name: str, check) -> bool:
    """True when ``check`` (a command's check of its shipped names) accepts ``name`` in lower case."""
    try:
        check(name.casefold())
    except UsageError:
        return False
    return True


def quiet_stdout() -> contextlib.redirect_stdout:
    """Standard output sent to standard error while the user's code runs (its prints must not mix with
    the command's output, e.g. ``--json``)."""
    return contextlib.redirect_stdout(sys.stderr)


def split(spec: str) -> tuple[str, str]:
    """``(where, Name)`` of a law spec (UsageError when it is not ``FILE.py:Name`` / ``module:Name``)."""
    where, _, name = str(spec).rpartition(":")
    if not where or not name.isidentifier():
        raise UsageError(f"law {spec!r}: not a law in a file: write {FORM} (Name a class or function)")
    return where, name


def _load_module(spec: str, where: str):
    """The module of ``where`` (a ``.py`` path, loaded fresh under a name with its digest; or an importable
    module, the current folder first)."""
    import hashlib  # here, not at the top: reading a config must not load OpenSSL (~3 ms of every command)

    if where.endswith(".py") or "/" in where or "\\" in where:
        path = Path(where).expanduser()
        if not path.is_file():
            raise UsageError(f"law {spec!r}: file {where} not found (write {FORM})")
        data = path.read_bytes()
        digest = hashlib.sha256(data).hexdigest()[:12]
        modname = f"auvcli_user_{''.join(c if c.isalnum() else '_' for c in path.stem)}_{digest}"
        mod = sys.modules.get(modname)
        if mod is None:
            ms = importlib.util.spec_from_file_location(modname, path.resolve())
            mod = importlib.util.module_from_spec(ms)
            sys.modules[modname] = mod
            try:
                with quiet_stdout():
                    ms.loader.exec_module(mod)
            except Exception as exc:  # noqa: BLE001 - the user's file: one line
                del sys.modules[modname]
                raise UsageError(f"law {spec!r}: {where} failed to load: {type(exc).__name__}: {exc}") from None
        return mod, str(path.resolve()), digest
    if "" not in sys.path and "." not in sys.path:
        sys.path.insert(0, "")  # a module in the current folder, as python -m finds it
    importlib.invalidate_caches()  # a module written since the start (a notebook's cell)
    try:
        with quiet_stdout():
            mod = importlib.import_module(where)
    except ModuleNotFoundError as exc:
        raise UsageError(f"law {spec!r}: module {where} not found ({exc}; write {FORM})") from None
    except Exception as exc:  # noqa: BLE001 - the user's module: one line
        raise UsageError(f"law {spec!r}: module {where} failed to load: {type(exc).__name__}: {exc}") from None
    file = getattr(mod, "__file__", None) or where
    data = Path(file).read_bytes() if Path(file).is_file() else where.encode()
    return mod, str(file), hashlib.sha256(data).hexdigest()[:12]


def load(spec) -> UserLaw:
    """Load and check the law ``spec`` (``FILE.py:Name`` or ``module:Name``; module docstring).

    The law's file is an input in use (:func:`auvcli.output.paths.note_input`): no output replaces it.

    Parameters
    ----------
    spec : str, or a class or function
        A law in a file or module, or the law itself (defined at the top level of a module).

    Returns
    -------
    UserLaw

    Raises
    ------
    UsageError
        One line naming the file / module and Name and what is allowed: not found, no Name, not a
        class or function, a wrong signature, ``plane`` / ``parameters`` / ``memory`` not allowed, or a
        law that raises or returns no finite number on a sample at trim.
    """
    if not isinstance(spec, str):  # a class or function object (Python callers)
        return _from_object(spec)
    where, name = split(spec)
    mod, file, digest = _load_module(spec, where)
    if Path(file).is_file():
        from auvcli.output.paths import note_input

        note_input(file)  # an input in use: no output of the run may replace it (or a folder holding it)
    return _checked(spec, where, name, mod, file, digest)


def _from_object(obj) -> UserLaw:
    """The :class:`UserLaw` of a class or function object, named ``module:Name`` by where it is defined."""
    import hashlib

    name, modname = getattr(obj, "__name__", None), getattr(obj, "__module__", None)
    mod = sys.modules.get(str(modname))
    if not (inspect.isclass(obj) or inspect.isfunction(obj)) or mod is None or getattr(mod, str(name), None) is not obj:
        raise UsageError(f"law {obj!r}: not allowed: name a law {FORM}, or pass a class or function defined at "
                         "the top level of a module")
    try:
        src, file = inspect.getsource(obj).encode(), inspect.getsourcefile(obj) or str(modname)
    except (OSError, TypeError):
        src, file = repr(obj).encode(), str(modname)
    return _checked(f"{modname}:{name}", str(modname), str(name), mod, file, hashlib.sha256(src).hexdigest()[:12])


def _checked(spec: str, where: str, name: str, mod, file: str, digest: str) -> UserLaw:
    """The law ``name`` of module ``mod``, checked (:func:`load`)."""
    obj = getattr(mod, name, None)
    if obj is None:
        found = [k for k, v in vars(mod).items() if not k.startswith("_") and (inspect.isclass(v) or callable(v))
                 and getattr(v, "__module__", None) == mod.__name__]
        raise UsageError(f"law {spec!r}: {where} has no {name} (it defines: {', '.join(found) or 'nothing'}; "
                         f"name a class with a law method or a function {SIGNATURE_TEXT})")
    fn = obj.law if inspect.isclass(obj) and hasattr(obj, "law") else obj
    if inspect.isclass(fn) or not callable(fn):
        raise UsageError(f"law {spec!r}: {name} is not a class with a law method nor a function "
                         f"(allowed: {SIGNATURE_TEXT})")
    try:
        params = list(inspect.signature(fn).parameters.values())
    except (TypeError, ValueError):
        params = None
    if params is None or len(params) != len(SIGNATURE) or any(
            q.kind not in (q.POSITIONAL_ONLY, q.POSITIONAL_OR_KEYWORD) for q in params):
        got = "?" if params is None else ", ".join(q.name for q in params)
        raise UsageError(f"law {spec!r}: {name} has the signature ({got}); allowed: {SIGNATURE_TEXT} "
                         "(a static method of the class, or a function)")
    plane = getattr(obj, "plane", "yaw")
    if plane not in PLANES:
        raise UsageError(f"law {spec!r}: {name}.plane value {plane!r} not allowed: choose one of {', '.join(PLANES)}")
    raw = getattr(obj, "parameters", {}) or {}
    try:
        pars = tuple((str(k), float(v)) for k, v in dict(raw).items())
    except (TypeError, ValueError):
        pars = None
    if pars is None or not all(math.isfinite(v) and k.isidentifier() for k, v in pars):
        raise UsageError(f"law {spec!r}: {name}.parameters must be a dict of name -> finite number "
                         f"(SI; p[0], p[1], ... in the law), got {raw!r}")
    memory = getattr(obj, "memory", 0)
    if isinstance(memory, bool) or not isinstance(memory, int) or not 0 <= memory <= _MAX_MEMORY:
        raise UsageError(f"law {spec!r}: {name}.memory must be an integer 0 .. {_MAX_MEMORY} (floats of memory "
                         f"m per run), got {memory!r}")
    law = UserLaw(str(spec), name, mod.__name__, file, digest, plane, pars, memory, fn)
    probe(law)
    return law


def probe_args(law: UserLaw, n_errors: int = 3) -> tuple:
    """Arguments of one sample at trim (zeros; t = 0, dt = 0.05 s) for a check of the law."""
    return 0.0, 0.05, np.zeros(12), np.zeros(n_errors), 0.0, 0.0, law.values.copy(), np.zeros(law.memory)


def probe(law: UserLaw, n_errors: int = 3) -> float:
    """The law's command at trim (zeros, ``n_errors`` errors) in plain Python: a raise, or a value that is
    no finite number, is refused in one line."""
    u = law.call(*probe_args(law, n_errors))
    try:
        val = float(np.asarray(u, float).reshape(()))
    except (TypeError, ValueError):
        val = None
    if val is None or not math.isfinite(val):
        raise UsageError(f"law {law.spec!r}: returned {u!r} at trim; allowed: one finite fin command, rad "
                         f"({SIGNATURE_TEXT})")
    return val
