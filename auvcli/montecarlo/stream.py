"""The streamed reduction of the yaw Monte Carlo: flat memory for any number of samples.

:func:`reduce_streamed` is a ``reduce`` of :func:`auvcli.montecarlo.chunks.run_plan`: it takes the
chunk results as they come (in sample order, in-process or from a Dask cluster) and

- writes each chunk's rows of the per-sample table (``results.csv``: one row per (sample, law),
  :func:`auvcli.montecarlo.run.table_rows`) at once, as CSV text appended to one part file per law,
  joined in law order at the end (:class:`ResultsTable`): the same bytes as writing the whole table
  in one go, for any chunking, because a CSV row's text depends only on that row;
- keeps of every sample only what the summary, the worst-sample list and the figures read (the
  :data:`auvcli.montecarlo.run.SUMMARY_KEYS` metrics of each law and the current speed, ~180 bytes a
  sample); the factor rows of the worst samples are drawn again from their streams
  (:class:`SampleIndex`, exact: a sample's draw depends only on seed and index).

The chunk's models and packed parameter rows are released in
:func:`auvcli.montecarlo.chunks.run_chunk`. The summary is computed once, at the end, from the
kept arrays (exact percentiles: the same numbers as the in-memory result).

Why CSV chunks and not Parquet: ``results.csv`` stays byte-identical to the in-memory table
(the report's link, users' scripts), appending text needs nothing beyond pandas, and pyarrow
(~100 MB installed) would be a new dependency for a file format nobody asked for here.
"""

from __future__ import annotations

import dataclasses
import shutil
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from auvcli.montecarlo.chunks import ChunkResult, Plan, in_order
from auvcli.montecarlo.run import LAWS, SUMMARY_KEYS, MonteCarloResult, success_of, table_rows
from auvcli.montecarlo.sampling import draw_factors
from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.output.serialize import csv_text


@dataclasses.dataclass(frozen=True)
class SampleIndex:
    """The samples of a streamed Monte Carlo without their factor table.

    Holds what the summary reads of every sample (the current speed); the factor rows of any
    sample are drawn again on demand (:func:`auvcli.montecarlo.sampling.draw_factors`).

    Attributes
    ----------
    spec : MonteCarloSection
        The settings the samples were drawn with.
    current_speed_mps : ndarray, (n,)
        Speed of each sample's ocean current, m/s.
    seed : int
    """

    spec: MonteCarloSection
    current_speed_mps: np.ndarray
    seed: int

    def __len__(self) -> int:
        return len(self.current_speed_mps)

    def factor_rows(self, index: np.ndarray) -> pd.DataFrame:
        """The factor rows of samples ``index`` (as :meth:`auvcli.montecarlo.sampling.Samples.factor_rows`)."""
        return draw_factors(self.spec, np.asarray(index, int), self.seed)


class ResultsTable:
    """``results.csv`` written chunk by chunk: rows of each law appended to its part file, joined at the end.

    Parameters
    ----------
    path : Path
        The table's final file (its folder holds the part files meanwhile).
    laws : tuple of str
        Row order of the table (all rows of ``laws[0]`` first).
    """

    def __init__(self, path: Path, laws: tuple[str, ...] = LAWS) -> None:
        self.path = Path(path)
        self.laws = laws
        self.header: str | None = None
        self._parts = {law: self.path.with_name(f".{self.path.name}.{law}.part") for law in laws}
        for p in self._parts.values():
            p.write_bytes(b"")

    def add(self, rows: dict[str, pd.DataFrame]) -> None:
        """Append ``rows[law]`` (a chunk's rows of each law) as CSV text (the header is kept once)."""
        for law in self.laws:
            text = csv_text(rows[law])
            head, _, body = text.partition("\n")
            if self.header is None:
                self.header = head + "\n"
            elif head + "\n" != self.header:
                raise ValueError(f"ResultsTable: columns of a chunk ({head!r}) differ from the first chunk's")
            with self._parts[law].open("a", encoding="utf-8", newline="\n") as fh:
                fh.write(body)

    def close(self) -> Path:
        """Join the parts into :attr:`path` (header, then each law's rows) and delete them."""
        with self.path.open("w", encoding="utf-8", newline="\n") as out:
            out.write(self.header or "")
            for law in self.laws:
                with self._parts[law].open(encoding="utf-8", newline="\n") as fh:
                    shutil.copyfileobj(fh, out, 1 << 20)
        for p in self._parts.values():
            p.unlink()
        return self.path


def reduce_streamed(plan: Plan, parts: Iterable[ChunkResult], *, table: ResultsTable) -> MonteCarloResult:
    """Reduce the yaw Monte Carlo's chunks as they come: rows to ``table``, the summary's columns kept.

    Parameters
    ----------
    plan : Plan
        The plan of a yaw Monte Carlo (:func:`auvcli.montecarlo.chunks.make_plan`).
    parts : iterable of ChunkResult
        Consecutive chunks from sample 0, in order (consumed one at a time).
    table : ResultsTable
        Receives every (sample, law) row; closed here.

    Returns
    -------
    MonteCarloResult
        Its ``metrics`` hold the :data:`SUMMARY_KEYS` of each law, its ``samples`` a
        :class:`SampleIndex` (``to_pandas`` refuses: the rows are in ``table``).
    """
    n = int(plan.spec.samples)
    kept: dict = {law: {} for law in LAWS}  # filled in place: one (n,) array per law and key, no copies
    speeds = np.empty(n)
    trimmed, residuals, sl = 0, [0.0], slice(0, 0)
    for p in in_order(parts, "reduce_streamed"):
        table.add({law: table_rows(law, p.start, p.factors, p.metrics[law], success_of(p.metrics[law], plan.spec))
                   for law in LAWS})
        sl = slice(p.start, p.start + len(p.factors))
        for law in LAWS:
            for k in SUMMARY_KEYS:
                v = np.asarray(p.metrics[law][k])
                kept[law].setdefault(k, np.empty(n, v.dtype))[sl] = v
        speeds[sl] = p.factors["current_speed_mps"].to_numpy(float)
        trimmed += p.trimmed
        residuals.append(p.residual)  # (the first entry: max of no chunk, as an empty study's residual)
    table.close()
    if sl.stop != n:
        raise ValueError(f"reduce_streamed: the chunks cover {sl.stop} of {n} samples")
    samples = SampleIndex(plan.spec, speeds, int(plan.spec.seed))
    return plan.flight.result(plan, samples, kept, "per-sample" if trimmed else "nominal",
                              max(residuals[1:] or residuals))


__all__ = ["ResultsTable", "SampleIndex", "reduce_streamed"]
