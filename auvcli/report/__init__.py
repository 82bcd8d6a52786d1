"""Reports: figures (matplotlib, Agg), the self-contained ``index.html`` and the paper report.

Submodules are imported on use (matplotlib is only loaded when figures are drawn):
:mod:`auvcli.report.paper_report` (``reproduce-paper``), :mod:`auvcli.report.figures`,
:mod:`auvcli.report.html`.
"""
