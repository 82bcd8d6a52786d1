"""Ackermann pole placement (single input), the same arithmetic as python-control's ``acker``.

``K = e_n^T C^{-1} phi(A)`` with ``C = [b, A b, ..., A^{n-1} b]`` the controllability matrix and
``phi`` the desired characteristic polynomial (Ackermann's formula; e.g. Ogata, *Modern Control
Engineering*, 5th ed., sec. 10-2). :func:`acker` performs exactly the operations of
``control.statefbk.place_acker`` (python-control 0.10): the controllability matrix column by
column with ``np.dot``, its rank check, ``np.poly`` of the poles, ``phi(A)`` as a sum of
``np.linalg.matrix_power`` terms and one ``np.linalg.solve``, so the gains are bit for bit
python-control's (tested against ``control.acker`` in tests/unit/test_placement.py).

Why not call python-control here: importing the ``control`` package loads ``scipy.signal`` and
``matplotlib.pyplot`` (~2 s on the 2-core machine), and the design sits on the critical path of
``reproduce-paper`` and ``sweep`` (their closed-loop runs wait for it). python-control stays the
reference: the tests compare with it, and the paper report's evidence recomputes the gains by
two other methods (:mod:`auvcli.paper.evidence`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["acker", "ctrb"]


def ctrb(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Controllability matrix ``[b, A b, ..., A^{n-1} b]`` of a single-input pair.

    Parameters
    ----------
    A : ndarray, (n, n)
        State matrix.
    b : ndarray, (n,) or (n, 1)
        Input vector.

    Returns
    -------
    ndarray, (n, n)
    """
    A = np.array(A, dtype=float)  # a copy (see acker)
    n = A.shape[0]
    out = np.zeros((n, n))
    out[:, :1] = np.asarray(b, dtype=float).reshape(n, 1)
    for k in range(1, n):
        out[:, k:k + 1] = np.dot(A, out[:, k - 1:k])
    return out


def acker(A: np.ndarray, b: np.ndarray, poles) -> np.ndarray:
    """State-feedback gain ``K`` (n,) with ``eig(A - b K) = poles`` by Ackermann's formula.

    Parameters
    ----------
    A : ndarray, (n, n)
        State matrix.
    b : ndarray, (n,) or (n, 1)
        Input vector.
    poles : array_like, (n,)
        Desired closed-loop eigenvalues (complex ones in conjugate pairs).

    Returns
    -------
    ndarray, (n,)

    Raises
    ------
    ValueError
        ``(A, b)`` is not controllable (the message python-control gives).
    """
    # a fresh copy in the input's own order (np.array, order "K"), as python-control's _ssmatrix
    # makes: BLAS rounds differently on a strided view than on a compact copy of it
    A = np.array(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square, got shape {A.shape}")
    ct = ctrb(A, b)
    if np.linalg.matrix_rank(ct) != A.shape[0]:
        raise ValueError("System not reachable; pole placement invalid")
    p = np.real(np.poly(poles))
    n = np.size(p)
    pmat = p[n - 1] * np.linalg.matrix_power(A, 0)
    for i in np.arange(1, n):
        pmat = pmat + p[n - i - 1] * np.linalg.matrix_power(A, i)
    return np.linalg.solve(ct, pmat)[-1, :]
