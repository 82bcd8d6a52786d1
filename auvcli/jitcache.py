"""numba's disk cache, invalidated by every source a compiled function depends on.

numba keys a cached function on the content of the one file that defines it. A function that
calls (or inlines) jitted functions of other modules is then stale after an edit to those
modules: the loop of :mod:`auvcli.simulate.compiled` inlines the 6-DOF derivative of
:mod:`auvcli.vehicle.dynamics_numba`, so a changed model kept flying the old one from the cache
until ``compiled.py`` itself changed.

Here each function decorated through :func:`auvcli.vehicle.dynamics_numba.cached_njit` is
tracked, and its cache index is stamped with a digest of its own file **and of every module it
imports, transitively**, within its own top-level package and ``auvcli`` (read from the import
statements of the source, without importing anything). Any edit to any of them gives a new
stamp, and numba recompiles instead of loading the old machine code. Functions of other
libraries keep numba's own locators.

The locations are numba's (its locator classes in force when the first function is tracked:
``NUMBA_CACHE_DIR``, next to the source, the user cache folder, in that order); only the stamp
changes.

A tracked function (and any other jitted function of ``auvcli``) is also compiled (or loaded from
the cache) on a deep CPython data stack
(:func:`auvcli._stack.with_deep_stack`): numba's deep recursion otherwise maps and unmaps a frame
chunk ~500 000 times on a first run (3.3 s of system CPU of ``simulate``), in whichever thread the
first call happens.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import sys
import weakref
from pathlib import Path
from typing import Any

#: Functions whose cache is stamped with their dependencies' digest.
_TRACKED: weakref.WeakSet = weakref.WeakSet()
_INSTALLED: list[bool] = []

_FROM = re.compile(r"^[ \t]*from[ \t]+(\.*[\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^\n#]*)", re.M)
_IMPORT = re.compile(r"^[ \t]*import[ \t]+([\w., \t]+)", re.M)


def track(fn: Any) -> None:
    """Stamp ``fn``'s numba cache with the digest of its sources (call before decorating it).

    Parameters
    ----------
    fn : function
        The Python function about to be compiled with ``cache=True``.
    """
    _install()
    _TRACKED.add(fn)


def _top_dir(py_file: Path) -> tuple[str, Path]:
    """The top-level package (or module) name holding ``py_file`` and the folder it lives in."""
    parts = [py_file.stem] if py_file.name != "__init__.py" else []
    folder = py_file.parent
    while (folder / "__init__.py").is_file():
        parts.insert(0, folder.name)
        folder = folder.parent
    return (parts[0] if parts else py_file.stem), folder


def _module_name(py_file: Path, root: Path) -> str:
    rel = py_file.relative_to(root).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(py_file: Path, root: Path) -> list[str]:
    """Absolute module names named by the import statements of ``py_file`` (``from M import a``
    gives ``M`` and ``M.a``, since ``a`` may be a submodule)."""
    text = py_file.read_text(encoding="utf-8", errors="replace")
    own = _module_name(py_file, root).split(".")
    package = own if py_file.name == "__init__.py" else own[:-1]
    names: list[str] = []
    for mod, what in _FROM.findall(text):
        level = len(mod) - len(mod.lstrip("."))
        mod = mod.lstrip(".")
        if level:
            base = package[: len(package) - level + 1]
            mod = ".".join(base + ([mod] if mod else []))
        if not mod:
            continue
        names.append(mod)
        for item in what.strip("() \t\n").replace("\n", ",").split(","):
            item = item.strip().split(" as ")[0].strip()
            if item.isidentifier():
                names.append(f"{mod}.{item}")
    for group in _IMPORT.findall(text):
        names.extend(x.strip().split(" as ")[0].strip() for x in group.split(","))
    return names


def _module_file(name: str, roots: dict[str, Path], local: Path | None = None) -> Path | None:
    """The file of module ``name`` inside one of ``roots`` (top-level name -> folder holding it), else
    a sibling of the first file in ``local`` (a standalone script's folder), else None."""
    top = name.split(".")[0]
    base = roots.get(top, local)
    if base is None:
        return None
    stem = base.joinpath(*name.split("."))
    for cand in (stem.with_suffix(".py"), stem / "__init__.py"):
        if cand.is_file():
            return cand
    return None


@functools.cache
def source_files(py_file: str) -> tuple[Path, ...]:
    """``py_file`` and the files of every module it imports, transitively, inside its own top-level
    package (or, for a standalone module, the modules beside it) and ``auvcli``, sorted.

    Parameters
    ----------
    py_file : str
        A Python source file.

    Returns
    -------
    tuple of Path
    """
    start = Path(py_file).resolve()
    top, root = _top_dir(start)
    pkg_top, pkg_root = _top_dir(Path(__file__).resolve())
    roots = {top: root, pkg_top: pkg_root}
    # a standalone module (no package around it) imports the modules beside it; a module inside a
    # package is followed only within its package and auvcli (never the rest of site-packages)
    local = root if not (start.parent / "__init__.py").is_file() and start.parent != pkg_root else None
    seen: dict[Path, Path] = {}  # file -> the root its names are relative to
    todo = [(start, root)]
    key = (tuple(sorted(roots.items())), local, root)
    while todo:
        path, base = todo.pop()
        if path in seen:
            continue
        seen[path] = base
        todo.extend(d for d in _dependencies(path, base, key) if d[0] not in seen)
    return tuple(sorted(seen))


@functools.cache
def _dependencies(path: Path, base: Path, key: tuple) -> tuple[tuple[Path, Path], ...]:
    """The (file, root) of each module ``path`` imports that :func:`source_files` follows; once per
    file and search roots (the closures of a command's compiled functions share most of their files).

    ``key`` is (sorted (top-level name, folder) pairs, standalone folder or None, the start's root).
    """
    pairs, local, root = key
    roots = dict(pairs)
    out = []
    for name in _imports(path, base):
        dep = _module_file(name, roots, local)
        if dep is not None:
            out.append((dep.resolve(), roots.get(name.split(".")[0], root)))
    return tuple(out)


@functools.cache
def sources_digest(py_file: str) -> str:
    """SHA-256 over the names and contents of :func:`source_files` of ``py_file``.

    Parameters
    ----------
    py_file : str

    Returns
    -------
    str
        Hex digest.
    """
    h = hashlib.sha256()
    for path in source_files(py_file):
        h.update(os.fsencode(path))
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def _stamped(base: type) -> type:
    """A subclass of numba locator ``base`` that serves only tracked functions and adds the digest."""

    class Stamped(base):  # type: ignore[misc, valid-type]
        @classmethod
        def from_function(cls, py_func, py_file):  # noqa: D102 - numba's protocol
            if py_func not in _TRACKED:
                return None
            loc = super().from_function(py_func, py_file)
            if loc is not None:  # the cached code refers to its module by name: a file imported under
                loc._auvcli_module = py_func.__module__  # another name (a script, then a package) misses
            return loc

        def get_source_stamp(self):  # noqa: D102 - numba's protocol
            own = super().get_source_stamp()
            py_file = getattr(self, "_py_file", None)
            if not py_file or not os.path.isfile(py_file):  # a notebook cell, a file inside a zip
                return own
            return own, sources_digest(py_file), getattr(self, "_auvcli_module", "")

    Stamped.__name__ = Stamped.__qualname__ = "Sources" + base.__name__
    return Stamped


def _install() -> None:
    """Put the stamped locators ahead of numba's own, once per process."""
    if _INSTALLED:
        return
    _INSTALLED.append(True)
    caching = sys.modules.get("numba.core.caching")
    if caching is None:
        from numba.core import caching
    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    numba_own = list(impl._locator_classes)  # each in numba's order, stamped for the tracked functions
    impl._locator_classes = [_stamped(b) for b in numba_own] + numba_own
    _deep_compiles()


def _deep_compiles() -> None:
    """Compile auvcli's functions on a deep data stack (:mod:`auvcli._stack`); others' as numba does.

    numba's dispatcher (its C call path) looks up ``_compile_for_args`` on the dispatcher when a call
    has no compiled form yet; the wrapper runs numba's own method through
    :func:`~auvcli._stack.with_deep_stack` for the functions of :func:`track` and the other jitted
    functions of the ``auvcli`` package (e.g. the parallel derivative kernel, not cached).
    """
    from auvcli import _stack

    if not _stack.DEEP:  # another interpreter (or a benchmark's run without): numba's own
        return
    from numba.core.dispatcher import Dispatcher

    own = Dispatcher._compile_for_args
    if getattr(own, "_auvcli_deep", False):
        return

    @functools.wraps(own)
    def compile_for_args(self, *args, **kws):
        fn = getattr(self, "py_func", None)
        if fn in _TRACKED or str(getattr(fn, "__module__", "")).startswith("auvcli."):
            return _stack.with_deep_stack(own, self, *args, **kws)
        return own(self, *args, **kws)

    compile_for_args._auvcli_deep = True
    Dispatcher._compile_for_args = compile_for_args
