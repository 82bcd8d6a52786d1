"""Meta-tests: public API documentation stays honest (in the spirit of python-control's).

- every public module, class, function and method of the package has a docstring;
- where a numpydoc ``Parameters`` section exists, it names exactly the function's parameters
  (no stale names, none missing).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import auvcli

SKIP_MODULES = ("auvcli.__main__",)


def _modules():
    out = []
    for info in pkgutil.walk_packages(auvcli.__path__, "auvcli."):
        if info.name in SKIP_MODULES:
            continue
        out.append(importlib.import_module(info.name))
    return out


MODULES = _modules()


def _public_objects():
    for mod in MODULES:
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            if inspect.isfunction(obj):
                yield f"{mod.__name__}.{name}", obj
            elif inspect.isclass(obj):
                yield f"{mod.__name__}.{name}", obj
                for mname, meth in vars(obj).items():
                    if mname.startswith("_") or not inspect.isfunction(meth):
                        continue
                    yield f"{mod.__name__}.{name}.{mname}", meth


PUBLIC = list(_public_objects())


def test_every_module_has_a_docstring():
    missing = [m.__name__ for m in MODULES if not (m.__doc__ or "").strip()]
    assert not missing, f"modules without a docstring: {missing}"


def test_every_public_function_and_class_has_a_docstring():
    missing = [name for name, obj in PUBLIC if not (inspect.getdoc(obj) or "").strip()]
    assert not missing, f"public objects without a docstring ({len(missing)}): {missing}"


_SECTION = re.compile(r"^Parameters\n-{3,}\n(.*?)(?:\n\n[A-Z][A-Za-z ]+\n-{3,}\n|\Z)", re.S | re.M)
_ENTRY = re.compile(r"^([*\w][\w, *]*?)\s*(?::|$)", re.M)  # "name : type" or a bare "**kwargs"


def _documented(doc: str) -> set[str] | None:
    m = _SECTION.search(doc)
    if not m:
        return None
    names: set[str] = set()
    for line in m.group(1).splitlines():
        if line.startswith(" ") or not line.strip():
            continue
        e = _ENTRY.match(line)
        if e:
            names.update(n.strip().lstrip("*") for n in e.group(1).split(","))
    return names


WITH_PARAMETERS = [(n, o) for n, o in PUBLIC if inspect.isfunction(o) and _documented(inspect.getdoc(o) or "")]


def test_many_functions_document_their_parameters():
    # guards the parser below: if it stopped recognising sections every case would vanish silently
    assert len(WITH_PARAMETERS) >= 40, f"only {len(WITH_PARAMETERS)} functions with a Parameters section found"


@pytest.mark.parametrize("name, obj", WITH_PARAMETERS, ids=[n for n, _ in WITH_PARAMETERS])
def test_parameters_section_matches_signature(name, obj):
    documented = _documented(inspect.getdoc(obj) or "")
    params = {p.name for p in inspect.signature(obj).parameters.values() if p.name not in ("self", "cls")}
    stale = documented - params
    missing = params - documented
    assert not stale and not missing, f"{name}: documented but not parameters {sorted(stale)}, " \
                                      f"parameters not documented {sorted(missing)}"


def test_public_functions_have_return_annotations():
    missing = [n for n, o in PUBLIC
               if inspect.isfunction(o) and inspect.signature(o).return_annotation is inspect.Signature.empty]
    assert not missing, f"public functions without a return type hint: {missing}"
