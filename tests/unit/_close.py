"""Comparisons shared by the compiled-vs-NumPy loop tests (not a test module)."""

from __future__ import annotations

import numpy as np


def series_close(a, b, name: str, rtol: float) -> None:
    """Assert ``b`` equals ``a`` within ``rtol`` of each series' peak |a| (per run and column)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, name
    scale = np.max(np.abs(a), axis=0, keepdims=True)  # peak of each series (per run and column)
    err = np.abs(a - b) / np.where(scale > 0, scale, 1.0)
    assert float(np.max(err, initial=0.0)) <= rtol, f"{name}: {float(np.max(err)):.3g}"


def frames_close(ref, fast, rtol: float) -> None:
    """Assert two tables have the same columns, NaNs where the other has them, numbers within
    ``rtol`` relative (no absolute floor) and equal non-numeric columns."""
    assert list(ref.columns) == list(fast.columns)
    for col in ref.columns:
        if ref[col].dtype.kind in "fi":
            x, y = ref[col].to_numpy(float), fast[col].to_numpy(float)
            assert np.array_equal(np.isnan(x), np.isnan(y)), col
            np.testing.assert_allclose(y[np.isfinite(x)], x[np.isfinite(x)], rtol=rtol, atol=0.0, err_msg=col)
        else:
            assert ref[col].tolist() == fast[col].tolist(), col
