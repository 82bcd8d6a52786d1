"""Second, independent computations behind the paper checks' verdicts.

A check may blame the paper (*published-inconsistency*) only when the number it reproduces
has been computed two independent ways that agree with each other and both disagree with the
printed number (:func:`auvcli.paper.checks.record.verdict`). This module holds the second ways; none
of them calls the code path it checks:

- :func:`gain_by_charpoly` and :func:`gain_by_place_poles`: the state-feedback K that places
  given poles, by solving the characteristic-polynomial coefficient equations directly (the
  coefficients of det(sI - A + b K) are affine in K) and by ``scipy.signal.place_poles``;
  the design uses Ackermann's formula (:func:`auvcli.control.placement.acker`, python-control's
  arithmetic). The report uses the first and :func:`closed_loop_poles` (the defining property,
  eig(A - b K), by LAPACK); place_poles is the unit tests' third algorithm;
- :func:`left_null_by_eig`: the left null vector of A_c as the eigenvector of A_c^T for the
  eigenvalue nearest 0; the design uses the null space by an SVD (``scipy.linalg.null_space``'s computation);
- :func:`euler_rate_from_rotation` and :func:`euler_rate_trajectory_error`: the Euler-rate map
  T(phi, theta) from its defining identity R^T dR/dt = [omega]x with central differences of the
  rotation matrix, and along a trajectory (integrating Theta_dot = T(Theta) omega for a constant
  body rate must reproduce R(Theta_0) expm(t [omega]x)); the model uses the closed form of
  :mod:`auvcli.vehicle.kinematics`. The rotation matrix is built here from its three
  elementary rotations, not taken from the package.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def gain_by_charpoly(A: np.ndarray, b: np.ndarray, poles) -> np.ndarray:
    """K with eig(A - b K) = ``poles``, from the characteristic-polynomial coefficients.

    det(sI - A + b K) = det(sI - A) (1 + K (sI - A)^-1 b) is affine in K, so column j of the
    coefficient map is poly(A - b e_j) - poly(A); solve for the coefficients of prod(s - p).

    Parameters
    ----------
    A : ndarray, (n, n)
    b : ndarray, (n,)
    poles : sequence of n floats

    Returns
    -------
    ndarray, (n,)
    """
    A = np.asarray(A, float)
    b = np.asarray(b, float).ravel()
    n = A.shape[0]
    c0 = np.poly(A)[1:]
    cols = [np.poly(A - np.outer(b, e))[1:] - c0 for e in np.eye(n)]
    target = np.real(np.poly(np.asarray(poles, float)))[1:]
    return np.linalg.solve(np.array(cols).T, target - c0)


def gain_by_place_poles(A: np.ndarray, b: np.ndarray, poles) -> np.ndarray:
    """K with eig(A - b K) = ``poles`` by ``scipy.signal.place_poles`` (single input).

    Parameters
    ----------
    A : ndarray, (n, n)
    b : ndarray, (n,)
    poles : sequence of n floats

    Returns
    -------
    ndarray, (n,)
    """
    import scipy.signal  # here: loading it costs ~1 s, and the checks run after the design and the runs

    res = scipy.signal.place_poles(np.asarray(A, float), np.asarray(b, float).reshape(-1, 1),
                                   np.asarray(poles, float))
    return np.asarray(res.gain_matrix, float).ravel()


def closed_loop_poles(A: np.ndarray, b: np.ndarray, K) -> np.ndarray:
    """Eigenvalues of A - b K (LAPACK via ``numpy.linalg.eigvals``), real parts sorted descending
    when all are real, else sorted by (real, imag) descending.

    Parameters
    ----------
    A : ndarray, (n, n)
    b : ndarray, (n,)
    K : sequence of n floats

    Returns
    -------
    ndarray, (n,)
    """
    w = np.linalg.eigvals(np.asarray(A, float) - np.outer(np.asarray(b, float).ravel(), np.asarray(K, float)))
    if np.all(np.abs(w.imag) <= 1e-12 * max(1.0, float(np.max(np.abs(w))))):
        return np.sort(w.real)[::-1]
    return w[np.lexsort((-w.imag, -w.real))]


def left_null_by_eig(Ac: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit eigenvector s of A_c^T for its eigenvalue nearest 0 (sign: s_1 > 0), and that eigenvalue's |.|.

    Parameters
    ----------
    Ac : ndarray, (n, n)

    Returns
    -------
    (ndarray (n,), float)
    """
    w, V = np.linalg.eig(np.asarray(Ac, float).T)
    k = int(np.argmin(np.abs(w)))
    s = np.real(V[:, k])
    s = s / np.linalg.norm(s)
    if s[0] < 0 or (s[0] == 0 and s[1] < 0):
        s = -s
    return s, float(abs(w[k]))


def left_null_by_svd(A: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit right-singular vector of A^T for its smallest singular value (s_1 > 0), and that value.

    Parameters
    ----------
    A : ndarray, (n, n)

    Returns
    -------
    (ndarray (n,), float)
    """
    _, sv, Vt = np.linalg.svd(np.asarray(A, float).T)
    s = Vt[-1]
    s = s if s[0] > 0 else -s
    return s, float(sv[-1])


def rotation_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rz(psi) Ry(theta) Rx(phi) from the elementary rotations (body -> NED).

    Parameters
    ----------
    phi, theta, psi : float
        Euler angles, rad.

    Returns
    -------
    ndarray, (3, 3)
    """
    c, s = np.cos, np.sin
    Rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    Ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    Rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _vee(S: np.ndarray) -> np.ndarray:
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2.0


def body_rate_map_fd(phi: float, theta: float, psi: float = 0.3, h: float = 1e-6) -> np.ndarray:
    """J with omega = J Theta_dot, column k = vee(R^T dR/dTheta_k) by central differences.

    Parameters
    ----------
    phi, theta, psi : float
        Euler angles, rad.
    h : float
        Difference step, rad.

    Returns
    -------
    ndarray, (3, 3)
    """
    ang = np.array([phi, theta, psi], float)
    R = rotation_zyx(*ang)
    cols = []
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        dR = (rotation_zyx(*(ang + e)) - rotation_zyx(*(ang - e))) / (2 * h)
        cols.append(_vee(R.T @ dR))
    return np.array(cols).T


def euler_rate_from_rotation(phi: float, theta: float, psi: float = 0.3) -> np.ndarray:
    """T = J^-1 (Theta_dot = T omega) from :func:`body_rate_map_fd` (accurate to ~1e-9).

    Parameters
    ----------
    phi, theta, psi : float
        Euler angles, rad (T does not depend on psi).

    Returns
    -------
    ndarray, (3, 3)
    """
    return np.linalg.inv(body_rate_map_fd(phi, theta, psi))


def _expm_skew(v: np.ndarray) -> np.ndarray:
    """expm([v]x) of a rotation vector ``v`` (rad) by Rodrigues' formula: with the angle b = |v| and the
    unit axis l = v / b, I + sin(b) [l]x + (1 - cos(b)) [l]x^2 (the rotation by b about l)."""
    b = float(np.linalg.norm(v))
    if b == 0.0:
        return np.eye(3)
    x, y, z = v / b
    L = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(b) * L + (1.0 - np.cos(b)) * (L @ L)


def euler_rate_trajectory_error(T_of: Callable[[np.ndarray, np.ndarray], np.ndarray],
                                angles0=(0.4, -0.3, 0.2), omega=(0.3, -0.2, 0.5),
                                duration: float = 2.0, steps: int = 100) -> float:
    """max |R(Theta(t)) - R(Theta_0) expm(t [omega]x)| when Theta_dot = T(Theta) omega is integrated (RK4).

    For a constant body rate omega the attitude is exactly R(Theta_0) expm(t [omega]x); a wrong
    T (a sign, a row) drives the integrated Euler angles away from it.

    Parameters
    ----------
    T_of : callable
        ``T_of(phi, theta)`` -> (3, 3) Euler-rate map under test.
    angles0 : 3 floats
        Initial (phi, theta, psi), rad.
    omega : 3 floats
        Body rates (p, q, r), rad/s.
    duration : float
        s.
    steps : int
        RK4 steps.

    Returns
    -------
    float
    """
    w = np.asarray(omega, float)

    def f(a):
        return np.asarray(T_of(np.array(a[0]), np.array(a[1])), float) @ w

    a = np.asarray(angles0, float)
    h = duration / steps
    Eh = _expm_skew(h * w)  # exact attitude: R(t + h) = R(t) expm(h [omega]x)
    R = rotation_zyx(*a)
    err = 0.0
    for _ in range(steps):
        k1 = f(a)
        k2 = f(a + 0.5 * h * k1)
        k3 = f(a + 0.5 * h * k2)
        k4 = f(a + h * k3)
        a = a + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        R = R @ Eh
        err = max(err, float(np.abs(rotation_zyx(*a) - R).max()))
    return err
