"""Acceptance fixtures: everything from the shipped config file ``configs/paper.toml`` (not hard-coded values).

The vehicle, rho, ``[design]`` inputs and ``[simulation]`` manoeuvre are read from the file the
package ships; the tests then compare against the paper's printed numbers (``published.csv``).
"""

from __future__ import annotations

import pytest

from auvcli.config.scenario import load_config
from auvcli.resources import configs_dir


@pytest.fixture(scope="session")
def shipped_config_path():
    """The shipped ``configs/paper.toml``."""
    return configs_dir() / "paper.toml"


@pytest.fixture(scope="session")
def shipped_config(shipped_config_path):
    """The shipped config, loaded."""
    return load_config(shipped_config_path)


@pytest.fixture(scope="session")
def shipped_reproduction(shipped_config):
    """Trim, linearisation, design and the eq. 22 manoeuvre from the shipped config (computed once)."""
    from auvcli.config.sections.design import design_spec
    from auvcli.paper.checks.reproduction import reproduce

    return reproduce(shipped_config.vehicle.load(), spec=design_spec(shipped_config),
                     simulation=shipped_config.section("simulation"))


@pytest.fixture(scope="session")
def shipped_checks(shipped_reproduction):
    """All checks of ``auvcli check`` on the shipped config."""
    from auvcli.paper.checks import paper_checks

    return paper_checks(shipped_reproduction)


@pytest.fixture(scope="session")
def trim_paper(shipped_reproduction):
    """Trim at both paper speeds for the shipped config's vehicle and rho (overrides the suite's fixture)."""
    return shipped_reproduction.trim


@pytest.fixture(scope="session")
def yaw_numeric(shipped_reproduction):
    """Yaw-plane numeric model (eq. 10) of the shipped config (overrides the suite's fixture)."""
    return shipped_reproduction.numeric


@pytest.fixture(scope="session")
def yaw_analytic(shipped_reproduction):
    """Analytic yaw model (eqs. 7-9) of the shipped config (overrides the suite's fixture)."""
    return shipped_reproduction.analytic
