"""Links from mentions of check and finding ids in the paper page's texts (issue 16)."""

from __future__ import annotations

from auvcli.report.links import IdLinker, anchor, link_ids


def test_mentions_become_links_and_nothing_else_does():
    link = IdLinker(["eq10.A.v.r", "eq22.model.0.75"], ["F24", "F9-10"])
    out = link("see finding F24 and F9-10; eq10.A.v.r holds; F240 and eq10.A.v.rr are other words <b>")
    assert '<a href="#finding-F24">F24</a>' in out and '<a href="#finding-F9-10">F9-10</a>' in out
    assert '<a href="#check-eq10.A.v.r">eq10.A.v.r</a>' in out
    assert "F240" in out and "#finding-F240" not in out and "eq10.A.v.rr" in out
    assert "&lt;b&gt;" in out  # the text is escaped
    # a row does not link to itself
    assert link("F24 again", skip="F24") == "F24 again"
    assert anchor("check", "eq22.model.0.75") == "check-eq22.model.0.75"
    assert link_ids("x", [], []) == "x"
