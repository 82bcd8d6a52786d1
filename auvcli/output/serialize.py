"""Deterministic serialisation: the same inputs give the same JSON and CSV bytes."""

from __future__ import annotations

import datetime as _dt
import io
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

#: printf-style float format for CSV files: 12 significant digits, same bytes every run.
DEFAULT_FLOAT_FORMAT = "%.12g"


def _json_default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, complex):
        return {"re": o.real, "im": o.imag}
    if isinstance(o, np.complexfloating):
        return {"re": float(o.real), "im": float(o.imag)}
    if isinstance(o, (Path, os.PathLike)):
        return os.fspath(o)
    if isinstance(o, (set, frozenset)):
        return sorted(o)
    if isinstance(o, (_dt.datetime, _dt.date)):
        return o.isoformat()
    if hasattr(o, "__dataclass_fields__"):
        import dataclasses

        return {f.name: getattr(o, f.name) for f in dataclasses.fields(o)}
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def dumps_json(obj: Any, *, sort_keys: bool = False) -> str:
    """Deterministic JSON text: indent 2, ``allow_nan=False``, newline at the end.

    Key order is the insertion order of the dicts (part of each output's schema, and the
    same for the same inputs); pass ``sort_keys=True`` for maps whose order is arbitrary.
    NumPy scalars and arrays, paths, sets, dataclasses and datetimes are converted.

    Parameters
    ----------
    obj : any
        The value to encode.
    sort_keys : bool
        Sort the keys of every dict.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        On NaN or infinity (JSON has neither); convert them first with :func:`json_safe`
        if ``null`` is what the schema means.
    """
    return json.dumps(obj, indent=2, allow_nan=False, default=_json_default, sort_keys=sort_keys,
                      ensure_ascii=False) + "\n"


def json_safe(obj: Any) -> Any:
    """A copy of ``obj`` with every non-finite float (NaN, +-inf) replaced by ``None``.

    Also turns NumPy arrays and scalars into lists and Python numbers and tuples into lists.
    """
    import numpy as np

    if isinstance(obj, Mapping):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def csv_text(
    data: Any, *, float_format: str = DEFAULT_FLOAT_FORMAT, index: bool = False, columns: Sequence[str] | None = None,
) -> str:
    """Deterministic CSV text of a table.

    Parameters
    ----------
    data : pandas.DataFrame, mapping of columns, or sequence of row dicts
        The table.
    float_format : str
        printf-style format for float cells (default ``%.12g``); the same numbers always
        give the same bytes. NaN is written as an empty cell.
    index : bool
        Write the DataFrame index as the first column.
    columns : sequence of str, optional
        Column order (default: the table's own).

    Returns
    -------
    str
        ``\\n``-terminated lines, header first.
    """
    import pandas as pd

    df = data if isinstance(data, pd.DataFrame) else pd.DataFrame(data)
    buf = io.StringIO()
    df.to_csv(buf, index=index, columns=columns, float_format=float_format, lineterminator="\n")
    return buf.getvalue()
