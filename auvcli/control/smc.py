"""Sliding-mode controller of a single-input plane (paper eqs. 11-29: the yaw plane).

:func:`design` is the one design function: from a single-input n-state plane model (a
:class:`~auvcli.linearize.LinearModel`; the yaw plane v, r, psi with the rudder in the paper)
and a :class:`~auvcli.control.spec.DesignSpec` (n desired poles with one at zero, the eta
rule, phi):

1. K by Ackermann's formula (:func:`auvcli.control.placement.acker`, bit for bit
   ``control.acker``), A_c = A - b K (eqs. 23-24);
2. S, the eigenvector of A_c^T for lambda = 0, unit length with S_1 > 0 (eq. 25), so that
   S^T A_c = 0 and sigma = S^T x_err obeys sigma_dot = S^T b (u + K x) (eq. 20);
3. the law (eqs. 26-28, f_hat = 0, x_d_dot = 0)::

       delta_r = -K x_err + g * sat(S^T x_err / phi),   g = -eta / (S^T b)

   with sat = sign (eq. 26) or tanh (eq. 27).

Only the design needs python-control; :meth:`SlidingModeLaw.rudder` is plain NumPy over
any batch shape.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from auvcli.control import passenger
from auvcli.control.spec import DesignSpec, validate_poles
from auvcli.errors import InfeasibleError, UsageError
from auvcli.linearize import LinearModel

SWITCHING = ("tanh", "sign")
#: |S^T b| below this (relative to |S| |b|) is treated as zero (no sliding mode possible).
SB_RTOL = 1e-9


#: The fields of :class:`SlidingModeLaw` with one row per law (the rest is shared by the batch).
ROW_FIELDS = ("speed", "A", "b", "K", "Ac", "S", "S_dot_b", "eta", "phi", "switching_gain")


@dataclasses.dataclass(frozen=True)
class SlidingModeLaw:
    """Sliding-mode laws of one plane for a batch of operating points (leading axis N; n states).

    Attributes
    ----------
    speed : ndarray, (N,)
        Design speed u0, m/s.
    poles : ndarray, (n,)
        Requested closed-loop poles (one at 0), 1/s.
    A, b : ndarray, (N, n, n) and (N, n)
        The design model.
    K : ndarray, (N, n)
        State-feedback gain (Ackermann), input rad per unit state.
    Ac : ndarray, (N, n, n)
        A - b K.
    S : ndarray, (N, n)
        Sliding surface (unit, S[0] > 0).
    S_dot_b : ndarray, (N,)
        S^T b.
    eta : ndarray, (N,)
        Reaching-law gain eta > 0 (eq. 16).
    phi : ndarray, (N,)
        Boundary-layer thickness of the tanh law.
    switching_gain : ndarray, (N,)
        g = -eta / (S^T b) (> 0 for this vehicle).
    states : tuple of str
        State names of the plane model (("v", "r", "psi") for the yaw plane).
    plane : str
        Control plane (``"yaw"``).
    input_name : str
        The plane's input (``"rudder"``).
    passengers : tuple of str
        States the tracked one does not see, designed around (K and S 0 there, their modes left as they are;
        :mod:`auvcli.control.passenger`); empty when every state was designed on.
    """

    speed: np.ndarray
    poles: np.ndarray
    A: np.ndarray
    b: np.ndarray
    K: np.ndarray
    Ac: np.ndarray
    S: np.ndarray
    S_dot_b: np.ndarray
    eta: np.ndarray
    phi: np.ndarray
    switching_gain: np.ndarray
    states: tuple[str, ...] = ("v", "r", "psi")
    plane: str = "yaw"
    input_name: str = "rudder"
    passengers: tuple[str, ...] = ()

    def __len__(self) -> int:
        return len(self.speed)

    def sigma(self, x_err: np.ndarray) -> np.ndarray:
        """Sliding variable sigma = S^T x_err; ``x_err`` shape (..., N, n) -> (..., N)."""
        return np.einsum("...i,...i->...", x_err, self.S)

    def rudder(self, x_err: np.ndarray, switching: str = "tanh") -> np.ndarray:
        """Rudder command (rad, unsaturated) for error states ``x_err`` of shape (..., N, n)."""
        s = self.sigma(x_err)
        sw = np.tanh(s / self.phi) if switching == "tanh" else np.sign(s)
        return -np.einsum("...i,...i->...", x_err, self.K) + self.switching_gain * sw

    def index(self, i: int) -> SlidingModeLaw:
        """Law ``i`` alone (batch of one)."""
        return self.rows(slice(i, i + 1))

    def rows(self, sl: slice) -> SlidingModeLaw:
        """The laws of rows ``sl`` (the poles, names and passengers kept)."""
        return dataclasses.replace(self, **{k: getattr(self, k)[sl] for k in ROW_FIELDS})

    def closed_loop_eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A_c, sorted by real part (descending), shape (N, n)."""
        ev = np.linalg.eigvals(self.Ac)
        return np.array([sorted(e, key=lambda z: (-z.real, z.imag)) for e in ev])

    def eq22_holds(self, delta_f_bound: float) -> np.ndarray:
        """Eq. 22: eta > ||S|| ||Delta f|| for the declared bound (per law)."""
        return self.eta > np.linalg.norm(self.S, axis=-1) * delta_f_bound

    def law_text(self, i: int = 0, switching: str = "tanh") -> str:
        """The law in the paper's eq. 28 form."""
        K, S = self.K[i], self.S[i]
        f = "tanh" if switching == "tanh" else "sign"
        arg = f"[{_row(S)}]x" + (f" / {self.phi[i]:g}" if f == "tanh" else "")
        g = round(float(self.switching_gain[i]), 4) + 0.0
        return f"u_{self.input_name} = -[{_row(K)}]x {'-' if g < 0 else '+'} {abs(g):.4f} * {f}({arg})"

    def passenger_text(self, i: int = 0) -> str:
        """One line on the passenger states of law ``i`` (empty when there are none)."""
        if not self.passengers:
            return ""
        j = [self.states.index(s) for s in self.passengers]
        modes = ", ".join(f"{complex(z).real:.3g}" for z in np.linalg.eigvals(self.A[i][np.ix_(j, j)]))
        return (f"passenger {', '.join(self.passengers)} (the tracked state does not see it): K, S = 0 there, "
                f"its mode {modes} 1/s kept in place of the fastest pole asked")

    def record(self, i: int = 0) -> dict:
        """JSON-ready dict of law ``i``."""
        extra = {"passengers": list(self.passengers)} if self.passengers else {}
        return {
            "speed_mps": float(self.speed[i]), "poles": self.poles.tolist(), **extra,
            "states": list(self.states), "A": self.A[i].tolist(), "b": self.b[i].tolist(),
            "K": self.K[i].tolist(), "Ac": self.Ac[i].tolist(), "S": self.S[i].tolist(),
            "S_dot_b": float(self.S_dot_b[i]), "switching_gain": float(self.switching_gain[i]),
            "eta": float(self.eta[i]), "phi": float(self.phi[i]),
            "closed_loop_eigenvalues": [
                [float(z.real), float(z.imag)] for z in self.closed_loop_eigenvalues()[i]],
        }


def _row(v: np.ndarray) -> str:
    return " ".join(f"{round(float(x), 4) + 0.0:.4f}" for x in v)  # a value that rounds to zero: 0.0000, unsigned


def design(linear_model: LinearModel, spec: DesignSpec) -> SlidingModeLaw:
    """THE sliding-mode design: laws for every speed of a single-input n-state plane model.

    For each operating point (batch axis N of the model): K by Ackermann's formula
    (:func:`auvcli.control.placement.acker`) placing ``spec.poles``, A_c = A - b K, S the left null vector of A_c
    (unit length, sign fixed by S[0] > 0, or S[1] > 0 when S[0] = 0), and the switching gain
    g = -eta / (S^T b) with eta from ``spec.eta`` at the model's speeds. Nothing assumes the
    yaw plane: the states and the input name come from the model. States the tracked one (psi, z,
    ``int_*``) does not see, with stable modes, are passengers (:mod:`auvcli.control.passenger`): the
    design is made on the others with the fastest requested poles dropped, and K, S are 0 at the passengers.

    Parameters
    ----------
    linear_model : LinearModel
        A (N, n, n), B (N, n, 1): one input; ``states`` and ``inputs`` name the signals,
        ``speed`` (N,) the design speeds.
    spec : DesignSpec
        Poles (n, one at 0), eta rule, phi.

    Returns
    -------
    SlidingModeLaw

    Raises
    ------
    UsageError
        The model has more than one input, or the poles do not fit its size.
    InfeasibleError
        (exit 3) If (A, b) is not reachable or S^T b is (numerically) zero at some speed.
    """
    A = np.asarray(linear_model.A, float)
    B = np.asarray(linear_model.B, float)
    if A.ndim != 3 or B.ndim != 3 or B.shape[-1] != 1:
        raise UsageError(f"design: need a single-input plane model (A (N, n, n), B (N, n, 1)), "
                         f"got A {A.shape}, B {B.shape} (inputs {list(linear_model.inputs)})")
    sp = np.asarray(linear_model.speed, float)
    n = A.shape[-1]
    p = validate_poles(spec.poles, n)
    eta = np.broadcast_to(np.asarray(spec.eta(sp), float), sp.shape).copy()
    states, b = tuple(linear_model.states), B[..., 0]
    cut = passenger.split(A, passenger.tracked_of(states))
    kept = None if cut is None else passenger.placed_poles(p, len(cut.passengers))
    if kept is None:  # every state designed on (the NPS AUV II): the design as it always was
        return _place(A, b, p, eta, np.full(sp.shape, float(spec.phi)), sp, states, str(linear_model.inputs[0]),
                      spec.plane)
    f = list(cut.feed)
    red = _place(A[:, f][:, :, f], b[:, f], kept, eta, np.full(sp.shape, float(spec.phi)), sp,
                 tuple(states[i] for i in f), str(linear_model.inputs[0]), spec.plane)
    K, S = passenger.embed(red.K, f, n), passenger.embed(red.S, f, n)
    return SlidingModeLaw(sp, p, A, b, K, A - b[:, :, None] * K[:, None, :], S, red.S_dot_b, red.eta, red.phi,
                          red.switching_gain, states, spec.plane, red.input_name,
                          tuple(states[i] for i in cut.passengers))


def _place(A: np.ndarray, b: np.ndarray, p: np.ndarray, eta_a: np.ndarray, phi_a: np.ndarray,
           sp: np.ndarray, states: tuple[str, ...], input_name: str, plane: str) -> SlidingModeLaw:
    """Ackermann K, null-vector S and gain g per operating point (the body of :func:`design`)."""
    if np.any(~np.isfinite(eta_a)) or np.any(eta_a <= 0):
        raise UsageError(f"eta: must be > 0, got {eta_a.tolist()}")
    if np.any(~np.isfinite(phi_a)) or np.any(phi_a <= 0):
        raise UsageError(f"phi: must be > 0, got {phi_a.tolist()}")
    N, n = b.shape
    K = np.empty((N, n))
    S = np.empty((N, n))
    from auvcli.control.placement import acker  # python-control's arithmetic without its ~2 s import

    for i in range(N):  # one small pole placement per operating point (not a hot path)
        try:
            with np.errstate(all="ignore"):  # huge poles overflow: checked just below, no warning lines
                K[i] = acker(A[i], b[i], p) + 0.0
        except ValueError as exc:
            raise InfeasibleError(f"pole placement at {sp[i]:g} m/s impossible: {exc}") from None
        if not np.all(np.isfinite(K[i])):
            raise UsageError(f"poles: {p.tolist()} give a non-finite gain K at {sp[i]:g} m/s (beyond floating "
                             "point); choose poles of a smaller magnitude")
        S[i] = _surface(A[i] - np.outer(b[i], K[i]))
    Ac = A - b[:, :, None] * K[:, None, :]
    Sb = np.einsum("ni,ni->n", S, b)
    tiny = np.abs(Sb) <= SB_RTOL * np.linalg.norm(b, axis=1)
    if np.any(tiny):
        i = int(np.flatnonzero(tiny)[0])
        raise InfeasibleError(f"S^T b = {Sb[i]:.3e} is zero at {sp[i]:g} m/s: no sliding mode possible")
    g = -eta_a / Sb
    return SlidingModeLaw(sp, p, A, b, K, Ac, S, Sb, eta_a, phi_a, g, states, plane, input_name)


def _null_space(M: np.ndarray, rcond: float) -> np.ndarray:
    """Orthonormal basis (columns) of the null space of ``M``: ``scipy.linalg.null_space(M, rcond)``
    computed as it does (one gesdd SVD: the same bits) without loading SciPy (~0.1 s of ``simulate``)."""
    _, sv, vh = np.linalg.svd(M)
    return vh[int(np.sum(sv > np.amax(sv, initial=0.0) * rcond)):].T


def _surface(Ac: np.ndarray) -> np.ndarray:
    """Unit left null vector of ``Ac`` (S^T A_c = 0), S[0] > 0 (S[1] > 0 when S[0] = 0)."""
    ns = _null_space(Ac.T, 1e-9)
    if ns.shape[1] != 1:
        w, V = np.linalg.eig(Ac.T)
        ns = np.real(V[:, [int(np.argmin(np.abs(w)))]])
    s = ns[:, 0] / np.linalg.norm(ns[:, 0])
    return s if s[0] > 0 or (s[0] == 0 and s[1] > 0) else -s


def stack_laws(laws: Sequence[SlidingModeLaw]) -> SlidingModeLaw:
    """One law with the rows of ``laws`` (same plane and size; the poles, names and passengers of the first).

    Parameters
    ----------
    laws : sequence of SlidingModeLaw

    Returns
    -------
    SlidingModeLaw
    """
    return dataclasses.replace(laws[0], **{k: np.concatenate([getattr(w, k) for w in laws]) for k in ROW_FIELDS})
