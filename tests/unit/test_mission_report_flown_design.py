"""The follow page states the sliding-mode design that flew (trial: the REMUS 100 page printed the configured
depth poles while the paced ones flew)."""

from auvcli.report.flown_design import flown_design


def test_unpaced_design_prints_as_configured():
    # analytic: pace factor 1 (the NPS AUV II on the example mission) leaves the values, and the text, as configured
    d = {"smc": {"depth": {"poles": [0.0, -0.3, -0.35], "eta": 0.05}}}
    assert flown_design(d, "depth", (0.0, -0.3, -0.35), 0.05) == "poles [0.0, -0.3, -0.35], &eta; 0.05"


def test_paced_design_prints_the_flown_values_first():
    # regression (the REMUS 100 at 1.5 m/s, metrics.json designs.smc.depth): pace 2.764 scales poles and eta
    d = {"smc": {"depth": {"poles": [0.0, -0.8292139906021029, -0.96741632236912], "eta": 0.13820233176701715}}}
    text = flown_design(d, "depth", (0.0, -0.3, -0.35), 0.05)
    assert text.startswith("poles [0, -0.829, -0.967], &eta; 0.138 (paced")
    assert text.endswith("configured poles [0.0, -0.3, -0.35], &eta; 0.05)")
