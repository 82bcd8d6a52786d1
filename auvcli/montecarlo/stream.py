"""The streamed reduction of a Monte Carlo: flat memory for any number of samples.

:func:`reduce_streamed` is a ``reduce`` of :func:`auvcli.montecarlo.chunks.run_plan`: it takes the
chunk results as they come (in sample order, in-process or from a Dask cluster), hands each to the
flight's *digest* (``flight.digest(plan)``: :class:`YawDigest` for the yaw autopilot,
:class:`auvcli.autopilot.montecarlo.CoupledDigest` for the coupled one), and

- writes the chunk's rows of the per-sample table (``results.csv``: one row per (sample, law), the
  rows of the in-memory result's ``to_pandas``) at once, as CSV text appended to one part file per
  law, joined in law order at the end (:class:`ResultsTable`): the same bytes as writing the whole
  table in one go, for any chunking, because a CSV row's text depends only on that row;
- lets the digest keep of every sample only what the summary reads (yaw: the
  :data:`auvcli.montecarlo.run.SUMMARY_KEYS` metrics of each law and the current speed, ~180 bytes a
  sample, filled in place; the factor rows of the worst samples are drawn again from their streams,
  :class:`SampleIndex`, exact: a sample's draw depends only on seed and index).

The chunk's models and packed parameter rows are released in
:func:`auvcli.montecarlo.chunks.run_chunk`. The summary is computed once, at the end, from the
kept arrays (exact percentiles: the same numbers as the in-memory result).

Why CSV chunks and not Parquet: ``results.csv`` stays byte-identical to the in-memory table and
to earlier versions (the report links it, users' scripts read it), appending text needs only
pandas, and pyarrow is a large compiled dependency that auvcli does not have. The price is size:
about 1.6 kB per (sample, law) row, 4.8 GB at 10^6 samples of the yaw study.
"""

from __future__ import annotations

import dataclasses
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pandas as pd

from auvcli.montecarlo.chunks import ChunkResult, Plan, in_order
from auvcli.montecarlo.run import SUMMARY_KEYS, MonteCarloResult, success_of, table_rows
from auvcli.montecarlo.sampling import draw_factors
from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.output.serialize import DEFAULT_FLOAT_FORMAT, csv_text

#: Characters that make the csv module quote a cell (the fast path leaves such a table to pandas).
_QUOTED = frozenset(',"\r\n')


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
    spread: tuple | None = None  # the vehicle model's spread (None: the NPS AUV II's)

    def __len__(self) -> int:
        return len(self.current_speed_mps)

    def factor_rows(self, index: np.ndarray) -> pd.DataFrame:
        """The factor rows of samples ``index`` (as :meth:`auvcli.montecarlo.sampling.Samples.factor_rows`)."""
        return draw_factors(self.spec, np.asarray(index, int), self.seed, spread=self.spread)


class Digest(Protocol):
    """What a flight keeps of a streamed Monte Carlo (``flight.digest(plan)`` makes one per study)."""

    def add(self, part: ChunkResult) -> dict[str, pd.DataFrame]:
        """Keep what the summary needs of ``part``; return its rows of the per-sample table, per law."""

    def result(self, trim_source: str, residual: float) -> Any:
        """The study's result from what was kept."""


class ResultsTable:
    """``results.csv`` written chunk by chunk: rows of each law appended to its part file, joined at the end.

    Parameters
    ----------
    path : Path
        The table's final file (its folder holds the part files meanwhile).

    The laws and their order (all rows of the first law first) are those of the first chunk's rows.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.header: str | None = None
        self._parts: dict[str, Path] = {}

    def add(self, rows: dict[str, pd.DataFrame]) -> None:
        """Append ``rows[law]`` (a chunk's rows of each law) as CSV text (the header once, atop the first part)."""
        if not self._parts:
            self._parts = {law: self.path.with_name(f".{self.path.name}.{i}.part") for i, law in enumerate(rows)}
        if list(rows) != list(self._parts):
            raise ValueError(f"ResultsTable: laws of a chunk {list(rows)} differ from the first chunk's")
        for law, part in self._parts.items():
            head, body = table_text(rows[law])
            first = self.header is None
            if first:
                self.header = head + "\n"
            elif head + "\n" != self.header:
                raise ValueError(f"ResultsTable: columns of a chunk ({head!r}) differ from the first chunk's")
            with part.open("a", encoding="utf-8", newline="\n") as fh:
                fh.write(self.header + body if first else body)

    def close(self) -> Path:
        """Append the other laws' parts to the first one's (header and rows) as bytes; it becomes :attr:`path`."""
        parts = list(self._parts.values())
        if not parts:
            self.path.write_bytes(b"")
            return self.path
        with parts[0].open("ab") as out:  # the first law's rows are not copied again (a third of 10^6 samples' GBs)
            for part in parts[1:]:
                with part.open("rb") as fh:
                    shutil.copyfileobj(fh, out, 1 << 22)
                part.unlink()
        parts[0].replace(self.path)
        return self.path


def table_text(df: pd.DataFrame, float_format: str = DEFAULT_FLOAT_FORMAT) -> tuple[str, str]:
    """``(header, body)`` of :func:`auvcli.output.serialize.csv_text` of ``df``: the same bytes, about 3x faster.

    A cell's text is csv_text's rule written out (``float_format % x`` for a float, an empty cell for
    NaN, ``str`` of an integer, ``True``/``False``, a string as it is), formatted column by column
    instead of through pandas' per-cell formatter objects. A table that needs anything else (a
    dtype other than float64, integer, bool or string; a string that the csv module would quote or
    that is empty; a missing string) is written by :func:`csv_text` itself.

    Parameters
    ----------
    df : pandas.DataFrame
        The rows (their index is not written).
    float_format : str
        printf-style format of a float cell.

    Returns
    -------
    (str, str)
        The header line (without its newline) and the rows, each ``\\n``-terminated.
    """
    cols = [_cells(df[c].to_numpy(), float_format) for c in df.columns]
    if not cols or any(c is None for c in cols) or not all(isinstance(c, str) and _plain(c) for c in df.columns):
        head, _, body = csv_text(df, float_format=float_format).partition("\n")
        return head, body
    return ",".join(df.columns), "".join([",".join(r) + "\n" for r in zip(*cols, strict=True)])


def _plain(text: str) -> bool:
    """Whether the csv module writes ``text`` unquoted (non-empty, no delimiter, quote or line break)."""
    return bool(text) and _QUOTED.isdisjoint(text)


def _cells(v: np.ndarray, float_format: str) -> list[str] | None:
    """The CSV text of each value of one column (None: a column :func:`table_text` leaves to pandas)."""
    if v.dtype == np.float64:
        out = [float_format % x for x in v.tolist()]
        for i in np.flatnonzero(np.isnan(v)).tolist():
            out[i] = ""
        return out
    if v.dtype.kind in "iu":
        return [str(x) for x in v.tolist()]
    if v.dtype.kind == "b":
        return ["True" if x else "False" for x in v.tolist()]
    if v.dtype.kind == "O":
        out = v.tolist()
        return out if all(isinstance(x, str) and _plain(x) for x in out) else None
    return None


class YawDigest:
    """The yaw Monte Carlo's digest: the :data:`SUMMARY_KEYS` of each law and the current speed, in place.

    Parameters
    ----------
    plan : Plan
        The plan of a yaw Monte Carlo (:func:`auvcli.montecarlo.chunks.make_plan`).
    """

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        n = int(plan.spec.samples)
        self.kept: dict = {law: {} for law in plan.flight.laws}  # one (n,) array per law and key, filled in place
        self.speeds = np.empty(n)

    def add(self, part: ChunkResult) -> dict[str, pd.DataFrame]:
        """Keep the chunk's summary columns; its rows of results.csv (:func:`auvcli.montecarlo.run.table_rows`)."""
        n, sl = len(self.speeds), slice(part.start, part.start + len(part.factors))
        for law in self.plan.flight.laws:
            for k in SUMMARY_KEYS:
                v = np.asarray(part.metrics[law][k])
                self.kept[law].setdefault(k, np.empty(n, v.dtype))[sl] = v
        self.speeds[sl] = part.factors["current_speed_mps"].to_numpy(float)
        return {law: table_rows(law, part.start, part.factors, part.metrics[law],
                                success_of(part.metrics[law], self.plan.spec)) for law in self.plan.flight.laws}

    def result(self, trim_source: str, residual: float) -> MonteCarloResult:
        """The :class:`MonteCarloResult` (its ``samples`` a :class:`SampleIndex`; ``to_pandas`` refuses)."""
        samples = SampleIndex(self.plan.spec, self.speeds, int(self.plan.spec.seed),
                              self.plan.nominal.spread_quantities())
        return self.plan.flight.result(self.plan, samples, self.kept, trim_source, residual)


def reduce_streamed(plan: Plan, parts: Iterable[ChunkResult], *, table: ResultsTable) -> Any:
    """Reduce a Monte Carlo's chunks as they come: rows to ``table``, what the summary needs kept.

    Parameters
    ----------
    plan : Plan
        The plan (its flight makes the digest: ``plan.flight.digest(plan)``).
    parts : iterable of ChunkResult
        Consecutive chunks covering samples ``0 .. n - 1``, in order (consumed one at a time).
    table : ResultsTable
        Receives every (sample, law) row; closed here.

    Returns
    -------
    The flight's result (:class:`MonteCarloResult` for the yaw flight), without a per-sample table.
    """
    digest: Digest = plan.flight.digest(plan)
    trimmed, residuals, done = 0, [], 0
    for p in in_order(parts, "reduce_streamed"):
        table.add(digest.add(p))
        trimmed += p.trimmed
        residuals.append(p.residual)
        done += len(p.factors)
    table.close()
    if done != plan.spec.samples:
        raise ValueError(f"reduce_streamed: the chunks cover {done} of {plan.spec.samples} samples")
    return digest.result("per-sample" if trimmed else "nominal", max(residuals))


__all__ = ["Digest", "ResultsTable", "SampleIndex", "YawDigest", "reduce_streamed", "table_text"]
