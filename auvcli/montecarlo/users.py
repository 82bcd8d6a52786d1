"""Users' yaw laws in the yaw Monte Carlo (``auvcli montecarlo --laws FILE.py:Name``).

A user's yaw law (:mod:`auvcli.control.user_laws`) flies after the study's three laws on the same
samples, in the same engine calls (:func:`auvcli.montecarlo.run.fly_samples`): its runs are built as
``tanh`` runs of the nominal design (the same per-sample trim, current, initial heading error and
manoeuvre) whose rudder channel is the user's law (:func:`auvcli.simulate.blocks.user_law.with_user_law`,
compiled when numba compiles it). Its success is the study's heading rule. A user law pickles as its
file and Name, so the flight goes to Dask workers as the shipped one does.
"""

from __future__ import annotations

import numpy as np

from auvcli.errors import UsageError
from auvcli.simulate.blocks.user_law import backend_of, with_user_law
from auvcli.simulate.loop import ClosedLoop

#: Base switching function of a user law's runs (the channel under the law: its modes and eta).
BASE = "tanh"


def yaw_users(users: dict, option: str = "--laws") -> dict:
    """``users`` (Name -> UserLaw) when every law commands the rudder; a depth-plane law is one line."""
    for name, law in users.items():
        if name in ("sign", "tanh", "linear"):
            raise UsageError(f"{option}: {law.spec}: the name {name} is taken (a shipped law): rename the class or "
                             "function")
        if law.plane != "yaw":
            raise UsageError(f"{option}: {law.spec}: plane {law.plane!r} not allowed in the yaw Monte Carlo (it "
                             "flies the rudder alone): a yaw-plane law, or montecarlo --autopilot coupled")
    return users


def fly_users(loop: ClosedLoop, users: dict, law_of_run: np.ndarray, first: int) -> ClosedLoop:
    """``loop`` with user law ``k`` (in ``users``' order) flying the runs where ``law_of_run == first + k``."""
    for k, law in enumerate(users.values(), first):
        if np.any(law_of_run == k):
            loop, _ = with_user_law(loop, law, law_of_run == k)
    return loop


def user_loop(users: dict) -> dict:
    """The loop record of summary.json: each user's law and the loop that flies it (as the coupled study's)."""
    return {"user_laws": {n: {**u.record(), "backend": backend_of(u, 3)} for n, u in users.items()}}


def montecarlo_users(laws, autopilot: str, option: str = "--laws") -> dict:
    """The users' laws of ``montecarlo --laws`` / ``auvcli.montecarlo(laws=...)``: Name -> UserLaw.

    Only users' laws (``FILE.py:Name``, ``module:Name``): the shipped ones are always flown (yaw: sign,
    tanh, linear; coupled: ``[autopilot] switching``'s). The yaw Monte Carlo refuses a depth-plane law.

    Parameters
    ----------
    laws : str, sequence of str or None
        A comma list or a sequence of entries; None: none.
    autopilot : {"yaw", "coupled"}
    option : str
        How the option is named in messages.
    """
    if laws is None:
        return {}
    from auvcli.control.user_laws import FORM, split_laws

    def shipped(x: str) -> list:
        raise UsageError(f"{option}: value {x!r} not allowed: your own laws only, {FORM} (the shipped ones are "
                         + ("[autopilot] switching's)" if autopilot == "coupled" else "sign, tanh, linear, always "
                            "flown)"))

    users = split_laws(laws if isinstance(laws, str) else ",".join(laws), shipped, option)[1]
    return users if autopilot == "coupled" else yaw_users(users, option)
