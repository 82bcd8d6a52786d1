"""Modules a newcomer can hold in their head (issue 23, item 6): a test over the AST of ``auvcli/``.

Rules (analytic: counted from the source, no tolerance):

* no function or method longer than :data:`MAX_FUNCTION_LINES` lines (``def`` line to last line,
  docstring included, decorators not);
* none with more than :data:`MAX_PARAMETERS` parameters (positional, keyword-only, ``*args`` and
  ``**kwargs`` each count one), except the CLI commands' option lists: the functions ending in
  ``_cmd`` in ``auvcli/cli/cmd_*.py``, whose parameters are the command's options;
* no module longer than :data:`MAX_MODULE_LINES` lines ("about 400").

The allowlist :data:`ALLOWED` names known breaks (none today). It can only shrink: an entry that
no longer breaks its rule fails the test, so that it is taken out.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "auvcli"

#: Longest function, lines.
MAX_FUNCTION_LINES = 120
#: Most parameters of a function.
MAX_PARAMETERS = 12
#: Longest module, lines ("about 400": 400 and a tenth of slack).
MAX_MODULE_LINES = 440

#: (module path relative to the repository, function name or None for the module, rule) of the
#: known breaks, each with the reason in a comment. Rules: "lines", "parameters", "module lines".
ALLOWED: frozenset[tuple[str, str | None, str]] = frozenset()


def _option_list(rel: str, name: str) -> bool:
    """Whether ``name`` in ``rel`` is a CLI command whose parameters are its options."""
    p = Path(rel)
    return p.parent.as_posix() == "auvcli/cli" and p.name.startswith("cmd_") and name.endswith("_cmd")


def _n_parameters(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = fn.args
    return len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) + (a.vararg is not None) + (a.kwarg is not None)


def breaks() -> dict[tuple[str, str | None, str], str]:
    """Every break of the rules in ``auvcli/``: ``{(module, function or None, rule): what}``."""
    found: dict[tuple[str, str | None, str], str] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        text = path.read_text(encoding="utf-8")
        n_lines = len(text.splitlines())
        if n_lines > MAX_MODULE_LINES:
            found[(rel, None, "module lines")] = f"{n_lines} lines"
        for node in ast.walk(ast.parse(text, filename=rel)):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            length = node.end_lineno - node.lineno + 1
            if length > MAX_FUNCTION_LINES:
                found[(rel, node.name, "lines")] = f"{length} lines"
            n = _n_parameters(node)
            if n > MAX_PARAMETERS and not _option_list(rel, node.name):
                found[(rel, node.name, "parameters")] = f"{n} parameters"
    return found


def test_no_function_module_or_signature_is_too_long():
    """analytic: outside the allowlist no function over 120 lines or 12 parameters, no module over ~400 lines."""
    new = {k: v for k, v in breaks().items() if k not in ALLOWED}
    assert not new, "over the limits (split it, or pass a frozen spec): " + "; ".join(
        f"{m}{'' if f is None else ' ' + f}: {what}" for (m, f, _), what in sorted(new.items(), key=str))


def test_the_allowlist_only_shrinks():
    """analytic: every allowlisted entry still breaks its rule; one that no longer does must be taken out."""
    found = breaks()
    stale = sorted((k for k in ALLOWED if k not in found), key=str)
    assert not stale, f"no longer over the limits, remove from ALLOWED: {stale}"


@pytest.mark.parametrize(("source", "rule"), [
    ("def f(" + ", ".join(f"a{i}" for i in range(13)) + "):\n    pass\n", "parameters"),
    ("def f(*, " + ", ".join(f"a{i}" for i in range(12)) + ", **kw):\n    pass\n", "parameters"),
    ("def f():\n" + "    x = 1\n" * 120, "lines"),
])
def test_the_rules_catch_a_break(tmp_path, monkeypatch, source, rule):
    """analytic: a 13-parameter function (positional, or keyword-only with **kwargs) and a 121-line one are breaks."""
    pkg = tmp_path / "auvcli"
    pkg.mkdir()
    (pkg / "m.py").write_text(source)
    monkeypatch.setitem(globals(), "ROOT", tmp_path)
    monkeypatch.setitem(globals(), "PACKAGE", pkg)
    assert ("auvcli/m.py", "f", rule) in breaks()


def test_a_cli_option_list_is_exempt_from_the_parameter_rule_only():
    """analytic: the exemption covers ``*_cmd`` in ``auvcli/cli/cmd_*.py``, nothing else."""
    assert _option_list("auvcli/cli/cmd_montecarlo.py", "montecarlo_cmd")
    assert not _option_list("auvcli/cli/cmd_montecarlo.py", "_run")
    assert not _option_list("auvcli/cli/__init__.py", "main_cmd")
    assert not _option_list("auvcli/montecarlo/cmd_x.py", "x_cmd")
