"""Text of a report page: escaping, numbers, and links from every mention of a check or finding id to its anchor.

Every check row of the paper page has the anchor ``#check-<id>`` and every finding card
``#finding-<id>`` (:func:`anchor`); a mention of a check or finding id in any text links to it
(:func:`link_ids`, :class:`IdLinker`).
"""

from __future__ import annotations

import html
import math
import re

from auvcli.report import layout as L


def escape(s: object) -> str:
    """HTML-escaped text of ``s`` (quotes included)."""
    return html.escape(str(s), quote=True)


def fmt_number(x: object, fmt: str = ".6g", inf: str = "&infin;") -> str:
    """A number for an HTML table: dash for None/NaN, ``inf`` for infinities, text escaped."""
    if x is None:
        return "&ndash;"
    try:
        xf = float(x)
    except (TypeError, ValueError):
        return escape(x)
    if math.isnan(xf):
        return "&ndash;"
    if math.isinf(xf):
        return inf
    return L.num(xf, fmt)


def anchor(kind: str, ident: str) -> str:
    """The element id of a check (``kind="check"``) or finding: ``check-eq10.A.v.r``, ``finding-F24``.

    Parameters
    ----------
    kind : {"check", "finding"}
        What is anchored.
    ident : str
        The check or finding id.
    """
    return f"{kind}-{ident}"


class IdLinker:
    """Turns every mention of a known check or finding id in (escaped) text into a link to its anchor.

    Parameters
    ----------
    check_ids : iterable of str
        Ids of the checks on the page.
    finding_ids : iterable of str
        Ids of the findings on the page.
    """

    def __init__(self, check_ids, finding_ids) -> None:
        self.targets = {i: anchor("check", i) for i in check_ids}
        self.targets.update({i: anchor("finding", i) for i in finding_ids})
        words = sorted(self.targets, key=len, reverse=True)
        self.rx = re.compile(r"(?<![\w.#-])(" + "|".join(re.escape(w) for w in words) + r")(?![\w-]|\.\w)") \
            if words else None

    def __call__(self, text: str, skip: str | None = None) -> str:
        """Escape ``text`` and link the ids in it (except ``skip``, the element's own id).

        Parameters
        ----------
        text : str
            Plain text.
        skip : str, optional
            An id not to link (a row does not link to itself).
        """
        out = escape(text)
        if self.rx is None:
            return out
        return self.rx.sub(lambda m: m.group(1) if m.group(1) == skip else
                           f'<a href="#{escape(self.targets[m.group(1)])}">{m.group(1)}</a>', out)


def link_ids(text: str, check_ids, finding_ids) -> str:
    """``text`` escaped, with each known check/finding id linked to ``#check-<id>`` / ``#finding-<id>``.

    Parameters
    ----------
    text : str
        Plain text.
    check_ids : iterable of str
        Check ids on the page.
    finding_ids : iterable of str
        Finding ids on the page.
    """
    return IdLinker(check_ids, finding_ids)(text)
