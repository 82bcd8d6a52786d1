"""The mutation suites' marker: ``slow`` (the source mutants; opt in with AUVCLI_SOURCE_MUTANTS=1)."""


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: minutes per test (source mutants with a fresh numba cache each)")
