"""The sensor stage (auvcli.simulate.blocks.sensors): statistics, hold, the measured current,
reproducibility, and that no controller or guidance reads the true state or current."""

from __future__ import annotations

import dataclasses
import math
import types

import numpy as np
import pytest

from auvcli.mission.run import follow_loops
from auvcli.mission.spec import AutopilotSpec, CurrentSpec, GaussMarkovSpec, GuidanceSpec, MissionSpec
from auvcli.simulate import adapter, fused
from auvcli.simulate.blocks import Recorder
from auvcli.simulate.blocks.kernels._jit import kernel
from auvcli.simulate.blocks.kernels.sensors import normals
from auvcli.simulate.blocks.sensors import DEFAULTS, STREAMS, Dvl, SensorsSpec, StateSensor, navigation_sensors
from auvcli.simulate.kernel import Kernel
from auvcli.simulate.loop import LoopContext, SimulationDiverged, run
from auvcli.vehicle.dynamics import STATE_NAMES

DEG = math.pi / 180.0
#: The sensors without the navigation filter (the raw measurements' statistics; the filter: test_nav_filter.py).
RAW = SensorsSpec(filter=False)


# --- probes: a reference that copies the state it is given, a channel that copies its current -------------------
@kernel
def _probe_state(slots, i, t, S, ln, V):
    for q in range(12):
        V[slots[q]] = S[ln, q]


@kernel
def _probe_current(slots, i, t, S, ln, V, io, CW):
    for q in range(3):
        V[slots[q]] = CW[ln, q]


@dataclasses.dataclass(frozen=True)
class StateProbe:
    """Writes references ``seen.<state>``: the state the references receive."""

    provides: tuple = tuple(f"seen.{s}" for s in STATE_NAMES)

    def kernel(self, kctx):
        return Kernel((np.array([kctx.write_ref(f"seen.{s}") for s in STATE_NAMES], np.int64),), _probe_state)


@dataclasses.dataclass(frozen=True)
class CurrentProbe:
    """Writes signals ``seen.c0..2``: the current the channels receive (commands nothing)."""

    name: str = "seen"
    slots: tuple = ()

    def kernel(self, kctx):
        return Kernel((np.array([kctx.write_signal(f"seen.c{q}") for q in range(3)], np.int64),), _probe_current)


@kernel
def _poison(slots, i, t, S, ln, CW, M, MC):
    for q in range(12):
        M[ln, q] = np.nan
    for q in range(3):
        MC[ln, q] = np.nan


@dataclasses.dataclass(frozen=True)
class Poison:
    """A sensor that makes every measured state column and the measured current NaN."""

    def kernel(self, kctx):
        return Kernel((0,), _poison)


# --- the sensor stage alone (the NumPy loop's adapter over the same kernels) --------------------------------------
def _stage(blocks, x, current, dt):
    B = len(x)
    ctx = LoopContext(B, dt, 10, STATE_NAMES, None)
    stage = types.SimpleNamespace(series=None, current=np.broadcast_to(current, (B, 3)).copy(), force=lambda t: None)
    board = adapter.Board(ctx, x, np.zeros((B, 3)), None, stage)
    return adapter.Sensors(blocks, board), board


def _fly_stage(blocks, x, current, dt, n):
    sens, board = _stage(blocks, x, current, dt)
    M = np.empty((n, *x.shape))
    MC = np.empty((n, len(x), 3))
    for k in range(n):
        M[k] = sens.measure(k, k * dt, x)
        MC[k] = board.MC
    return M, MC


def _x(B):
    x = np.zeros((B, 12))
    x[:, 0:3] = (1.5, 0.1, -0.05)
    x[:, 3:6] = (0.01, -0.02, 0.03)
    x[:, 6:9] = (100.0, -50.0, 20.0)
    x[:, 9:12] = (0.05, -0.1, 1.0)
    return x


def test_the_counter_based_normal_is_standard_and_a_pure_function():
    # analytic: N(0, 1): over 2e5 draws the mean is within 4 / sqrt(N) = 0.009 and the std within 1 %;
    # neighbouring channels are uncorrelated (|r| < 4 / sqrt(N)); the same (seed, channel, n) is the same bytes
    out = np.zeros((2, 200_000))
    normals(np.array([7, 7], np.int64), 3, 0, out[:1])
    normals(np.array([7], np.int64), 4, 0, out[1:])
    for row in out:
        assert abs(row.mean()) < 4 / math.sqrt(row.size)
        assert abs(row.std() - 1.0) < 0.01
    assert abs(np.corrcoef(out[0], out[1])[0, 1]) < 4 / math.sqrt(out.shape[1])
    again = np.zeros((1, 5))
    normals(np.array([7], np.int64), 3, 1000, again)
    assert again.tobytes() == out[0, 1000:1005].tobytes()


def test_state_sensor_noise_bias_and_hold_follow_the_spec():
    # analytic: M = x + b + sigma n_k, b ~ N(0, bias_std) per run, n_k ~ N(0, 1) per sample at j / rate, held
    # (zero-order) in between. 300 runs x 2 s at dt 0.01: AHRS at 100 Hz (every step, 200 samples), depth at
    # 10 Hz (21 distinct values per run: t = 0, 0.1, ..., 2.0). Tolerances: the std of a std estimate is
    # 1 / sqrt(2 N): 4 sigma = 2 % for the noise (N = 6e4), 17 % for the biases (N = 300).
    B, dt, n = 300, 0.01, 201
    spec = RAW
    blocks = navigation_sensors(spec, np.arange(B))
    x = _x(B)
    M, _ = _fly_stage(blocks, x, np.zeros(3), dt, n)
    err = M - x  # (n, B, 12)
    for col, noise, bias in ((9, spec.attitude_noise, spec.roll_pitch_bias),
                             (11, spec.attitude_noise, spec.heading_bias), (5, spec.rate_noise, spec.rate_bias)):
        b = err[:, :, col].mean(0)
        w = err[:, :, col] - b
        assert abs(w.std() / noise - 1) < 0.02, (col, w.std(), noise)
        spread = math.sqrt(bias ** 2 + noise ** 2 / n)  # the run's mean holds its bias and n samples' noise
        assert abs(b.std() / spread - 1) < 0.17, (col, b.std(), spread)
        assert abs(b.mean()) < 4 * spread / math.sqrt(B)
    z = M[:, :, 8]
    distinct = [len(np.unique(z[:, r])) for r in range(B)]
    assert distinct == [21] * B  # analytic: 10 Hz over [0, 2] s
    change = np.flatnonzero(np.diff(z[:, 0]) != 0) + 1  # samples where the held value changes
    assert np.allclose(change * dt, np.arange(1, 21) * 0.1)  # analytic: at t = j / 10 Hz
    b = z.mean(0) - x[:, 8]
    wz = z[::10] - x[:, 8] - b  # one value per held sample
    assert abs(wz.std() / spec.depth_noise - 1) < 0.05  # 4 / sqrt(2 * 6300) = 3.6 %


def test_dvl_bottom_track_and_the_measured_current_within_dvl_noise():
    # analytic: bottom track = (u, v, w) + noise; water track = (u, v, w) - R^T c + noise; the measured current
    # R_m (bottom - water) = c + R (n_b - n_w) (exact attitude here): per axis mean 0 within 4 sigma / sqrt(N)
    # and std sqrt(sb^2 + sw^2) within 4 %; bottom track std sb within 4 %.
    B, dt, n = 200, 0.2, 301  # 5 Hz: a new ping every step
    sb, sw = 0.003, 0.01
    seeds = np.arange(B) + 11
    dvl = Dvl((sb,) * 3 + (sw,) * 3, (0.0,) * 6, 5.0, seeds)
    x = _x(B)
    c = np.array([0.12, -0.2, 0.01])
    M, MC = _fly_stage((dvl,), x, c, dt, n)
    e = (MC - c).reshape(-1, 3)
    s = math.hypot(sb, sw)
    assert np.all(np.abs(e.mean(0)) < 4 * s / math.sqrt(len(e)))
    assert np.all(np.abs(e.std(0) / s - 1) < 0.04)
    eb = (M[:, :, 0:3] - x[:, 0:3]).reshape(-1, 3)
    assert np.all(np.abs(eb.std(0) / sb - 1) < 0.04)
    assert np.array_equal(M[:, :, 3:], np.broadcast_to(x[:, 3:], M[:, :, 3:].shape))  # the DVL writes u, v, w only


def _mission(seed=3, duration=40.0, current="gauss-markov"):
    ap = AutopilotSpec(dt=0.1, record_every=0.1)
    if current == "gauss-markov":
        cur = CurrentSpec("gauss-markov", GaussMarkovSpec(0.15, 300.0, 0.002, 0.1, 0.2),
                          GaussMarkovSpec(math.radians(60), 600.0, 0.005, 0.5, 1.5), GaussMarkovSpec(0.0), seed=seed)
    else:
        cur = CurrentSpec("constant", GaussMarkovSpec(0.2), GaussMarkovSpec(math.radians(90)), GaussMarkovSpec(0.0),
                          seed=seed)
    return MissionSpec(waypoints=((0., 0., 10.), (3000., 0., 12.)), acceptance_radius=10.0, speed=1.5,
                       duration_limit=duration, guidance=GuidanceSpec("alos", 20.0, 20.0, 1e-3, 1e-3), transient=0.0,
                       current=cur, autopilot=ap)


def _probed(params, missions, spec=DEFAULTS, laws=("smc",), extra=()):
    fl = follow_loops(params, missions, laws=laws, sensors=spec)
    out = {}
    for law, lp in fl.loops.items():
        out[law] = dataclasses.replace(lp, references=(StateProbe(), *lp.references),
                                       channels=(CurrentProbe(), *lp.channels),
                                       observers=(*lp.observers, Recorder(1, "recorder")),
                                       sensors=(*extra, *lp.sensors))
    return fl, out


@pytest.mark.slow
def test_both_loops_see_the_measured_signals_and_fly_the_same_bytes(params):
    # regression (the two loops run the same kernels): identical bytes; analytic: what the references see is
    # the measured state (x + noise: heading error std ~ the AHRS's 0.05 deg noise around a 1 deg-class bias)
    # and what the channels see is the measured current (within the DVL's noise of the true one)
    fl, loops = _probed(params, [_mission()], spec=RAW)
    a = run(loops["smc"], fl.x0, dt=fl.dt, n_steps=fl.n_steps)
    b = run(loops["smc"], fl.x0, dt=fl.dt, n_steps=fl.n_steps, compiled=False)
    assert a.backend == "numba-compiled-loop"
    ra, rb = a.outputs["recorder"], b.outputs["recorder"]
    for key in ("x", "seen.psi", "seen.c0", "seen.x"):
        assert ra[key].tobytes() == rb[key].tobytes(), key
    x = ra["x"][:, 0]
    dpsi = ra["seen.psi"][:, 0] - x[:, 11]
    assert 0 < np.abs(dpsi).max() < 5 * DEG
    assert abs((dpsi - dpsi.mean()).std() / DEFAULTS.attitude_noise - 1) < 0.15  # 400 samples
    true_c = fl.current.ned[:len(x), 0]  # the 1 s grid; compare on the grid's instants
    seen_c = ra["seen.c0"][::10, 0][:len(true_c)]
    assert np.abs(seen_c - true_c[:len(seen_c), 0]).max() < 5 * math.hypot(DEFAULTS.dvl_noise, DEFAULTS.dvl_water_noise)


@pytest.mark.slow
def test_the_same_run_alone_or_in_a_batch_of_8_sees_the_same_measurements(params):
    # regression: the noise is a function of (the run's seed, channel, sample), not of the run's place in the
    # batch, the lane or the thread. The sensor stage alone: the same bytes for run 5 alone and in a batch of 8;
    # the flown loop: the same bytes on 1 or 3 threads and on a repeat, and the same measurement errors
    # (seen - true, 1e-9: the batched trim differs from the single one by ~1e-22) alone and in the batch.
    x = _x(8)
    blocks8 = navigation_sensors(DEFAULTS, np.arange(8))
    blocks1 = navigation_sensors(DEFAULTS, [5])
    M8, C8 = _fly_stage(blocks8, x, np.array([0.1, 0.05, 0.0]), 0.05, 60)
    M1, C1 = _fly_stage(blocks1, x[5:6], np.array([0.1, 0.05, 0.0]), 0.05, 60)
    assert M1[:, 0].tobytes() == M8[:, 5].tobytes() and C1[:, 0].tobytes() == C8[:, 5].tobytes()
    one = _probed(params, [_mission(seed=5, duration=10.0)])
    eight = _probed(params, [_mission(seed=s, duration=10.0) for s in range(8)])
    from auvcli.simulate.compiled import run_compiled

    def fly(p, threads=1):
        return run_compiled(p[1]["smc"], p[0].x0, dt=p[0].dt, n_steps=p[0].n_steps, threads=threads).outputs["recorder"]

    ra, rb, rc, rd = fly(one), fly(eight), fly(eight, 3), fly(eight)
    cols = {"psi": 11, "z": 8, "u": 0, "x": 6}
    for key, col in cols.items():
        assert rc[f"seen.{key}"].tobytes() == rb[f"seen.{key}"].tobytes() == rd[f"seen.{key}"].tobytes(), key
        ea = ra[f"seen.{key}"][:, 0] - ra["x"][:, 0, col]
        eb = rb[f"seen.{key}"][:, 5] - rb["x"][:, 5, col]
        assert np.abs(ea - eb).max() < 1e-9, key
    assert not np.array_equal(rb["seen.psi"][:, 4] - rb["x"][:, 4, 11], rb["seen.psi"][:, 5] - rb["x"][:, 5, 11])


@pytest.mark.slow
def test_no_controller_or_guidance_reads_the_true_state_or_current(params):
    # analytic: a first sensor makes every measured column and the measured current NaN; the navigation
    # sensors then overwrite them. If any reference or channel read a column or a current the sensors do not
    # measure (or the true ones), the NaN would reach the fins and the plant (the loop raises). It flies, in
    # both loops, constant and wandering currents, both laws; without the navigation sensors it diverges.
    for current in ("gauss-markov", "constant"):
        fl, loops = _probed(params, [_mission(duration=20.0, current=current)], laws=("smc", "ismc", "sta", "pid"),
                            extra=(Poison(),))
        for law, lp in loops.items():
            for compiled in (True, False):
                r = run(lp, fl.x0, dt=fl.dt, n_steps=fl.n_steps, compiled=compiled)
                assert np.isfinite(r.x).all(), (current, law, compiled)
                assert np.isfinite(r.outputs["recorder"]["seen.c0"]).all()
    bare = dataclasses.replace(loops["smc"], sensors=(Poison(),))
    with pytest.raises(SimulationDiverged):
        run(bare, fl.x0, dt=fl.dt, n_steps=fl.n_steps)


def test_the_generated_loop_passes_the_measured_signals_and_is_unchanged_without_sensors(params):
    # analytic (the source): with sensors every reference call receives M and every channel M and MC; without,
    # the source is the one of a loop that never heard of sensors (the paper's outputs are the same bytes)
    fl = follow_loops(params, [_mission(duration=5.0)], laws=("smc",), sensors=DEFAULTS)
    plain = follow_loops(params, [_mission(duration=5.0)], laws=("smc",)).loops["smc"]

    def src(loop):
        packed = fused.pack(loop, fl.x0, fl.dt, fl.n_steps)
        kctx, plant, refs, chans, act, obs, sens = packed
        w = fused._where
        pv = plant.advance_data
        spec = {"plant": (w(plant.step), w(plant.advance), len(plant.data), len(pv)),
                "act": (w(act.step), w(act.advance), len(act.data), 0),
                "refs": [(w(k.step), len(k.data)) for k in refs], "chans": [(w(k.step), len(k.data)) for k in chans],
                "obs": [(w(k.step), len(k.data)) for k in obs]}
        if sens:
            spec["sens"] = [(w(k.step), len(k.data)) for k in sens]
        return fused.source(spec), len(refs), len(chans)

    text, nr, nc = src(fl.loops["smc"])
    calls = [ln.strip() for ln in text.splitlines() if ln.strip().startswith("_k")]
    assert sum(c.endswith("i, t, M, ln, V)") for c in calls) == nr
    assert sum(c.endswith("i, t, M, ln, V, io, MC)") for c in calls) == nc
    assert not any(c.endswith("i, t, S, ln, V)") or c.endswith("io, CW)") for c in calls)
    bare, _, _ = src(plain)
    assert "M" not in bare.split("def fly")[1].split("\n")[0] and ", M, MC = work" not in bare
    assert dataclasses.replace(fl.loops["smc"], sensors=()).sensors == ()


def test_a_water_relative_channel_reads_the_measured_current_with_sensors(params):
    # analytic: with a sensor stage the channel's record takes its current from CW (the measured one), also in
    # a constant current (where it would otherwise use the true constant it was packed with)
    from auvcli.simulate.blocks.kernels.control import FLAGS
    from auvcli.simulate.kernel import KernelContext

    fl = follow_loops(params, [_mission(duration=5.0, current="constant")], laws=("smc",))
    ych = fl.loops["smc"].channels[0]
    for measured in (False, True):
        kctx = KernelContext(1, fl.dt, fl.n_steps, STATE_NAMES, np.array([[0.0, 0.2, 0.0]]), fl.x0, np.zeros((1, 3)),
                             names=["psi_d", "z_d", "theta_d"], measured=measured)
        ip = ych.kernel(kctx).data[0]
        assert ip[FLAGS + 5] == int(measured)


def test_sensors_off_is_the_loop_of_before(params):
    # regression: enabled = false gives no sensor stage (the true signals, bit for bit the loop without sensors)
    assert navigation_sensors(SensorsSpec(enabled=False), [1]) == ()
    fl = follow_loops(params, [_mission(duration=5.0)], laws=("smc",), sensors=SensorsSpec(enabled=False))
    plain = follow_loops(params, [_mission(duration=5.0)], laws=("smc",))
    a = run(fl.loops["smc"], fl.x0, dt=fl.dt, n_steps=fl.n_steps)
    b = run(plain.loops["smc"], plain.x0, dt=plain.dt, n_steps=plain.n_steps)
    assert a.x.tobytes() == b.x.tobytes()
    assert STREAMS["ahrs"] != STREAMS["dvl"]
    assert StateSensor(("z",), (0.1,), (0.0,), 1.0, np.zeros(1, np.int64), 2).name == "sensor"


# --- the [sensors] section and the builders that read it ----------------------------------------------------------
def _config(tmp_path, body: str):
    from auvcli.resources import configs_dir

    vehicle = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
    p = tmp_path / "scenario.toml"
    p.write_text(f'[vehicle]\nfile = "{vehicle}"\nwater_density_kg_m3 = 1000.0\n\n{body}\n', encoding="utf-8")
    return p


def test_the_sensors_section_defaults_units_and_switch(tmp_path):
    # analytic: keys with units in their names, converted to SI; absent table = the published defaults
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.sensors import autopilot_with_sensors

    assert load_config(_config(tmp_path, "")).section("sensors") == DEFAULTS
    cfg = load_config(_config(tmp_path, "[sensors]\nheading_bias_deg = 2.0\ndvl_rate_hz = 7\nrate_noise_dps = 0.5\n"))
    s = cfg.section("sensors")
    assert s.heading_bias == pytest.approx(math.radians(2.0)) and s.dvl_rate == 7.0
    assert s.rate_noise == pytest.approx(math.radians(0.5)) and s.depth_noise == DEFAULTS.depth_noise
    assert autopilot_with_sensors(cfg).sensors == s and autopilot_with_sensors(cfg, True).sensors is None
    off = load_config(_config(tmp_path, "[sensors]\nenabled = false\n"))
    assert autopilot_with_sensors(off).sensors is None


@pytest.mark.parametrize(("body", "needles"), [
    ("[sensors]\nheading_noise = 1.0\n", ("sensors.heading_noise", "unknown")),
    ("[sensors]\ndvl_noise_mps = -0.1\n", ("sensors.dvl_noise_mps",)),
    ("[sensors]\nahrs_rate_hz = 0\n", ("sensors.ahrs_rate_hz",)),
    ('[sensors]\nenabled = "yes"\n', ("sensors.enabled",)),
])
def test_a_bad_sensors_key_is_one_line_naming_file_and_key(cli, one_line_error, tmp_path, body, needles):
    one_line_error(cli("follow", "--config", str(_config(tmp_path, body)), "--out", str(tmp_path / "o")), 2,
                   "scenario.toml", *needles)


@pytest.mark.slow
def test_the_coupled_autopilot_flies_its_sensors(params):
    # analytic: with LoopSetup.sensors the coupled loop has the four navigation sensors (one seed per run) and
    # flies; the linear yaw model keeps the true signals (its states are not the 12 the sensors measure)
    from auvcli.autopilot.build import coupled_channels  # noqa: F401 (the builder's module loads)
    from auvcli.autopilot.spec import ManoeuvreSpec
    from auvcli.autopilot.study import design_autopilot, run_study
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.design import design_spec
    from auvcli.config.sections.dive import dive_design_spec

    cfg = load_config(None)
    spec = dataclasses.replace(ManoeuvreSpec(speeds=(1.5,), duration=20.0, dt=0.1, switching=("tanh",)),
                               sensors=DEFAULTS)
    design = design_autopilot(params, spec.speeds, design_spec(cfg), lambda u: dive_design_spec(cfg, u))
    sensed = run_study(params, design, spec, variants=("combined",))
    ideal = run_study(params, design, dataclasses.replace(spec, sensors=None), variants=("combined",))
    assert np.isfinite(sensed.x).all()
    dz = np.abs(sensed.x[:, 0, 8] - ideal.x[:, 0, 8])
    assert 0 < dz.max() < 0.5  # the same manoeuvre, flown on measured depth (bias 0.03 m class)


@pytest.mark.slow
def test_the_mission_metrics_are_on_the_true_track_and_the_guidance_on_the_measured_one(params):
    # analytic: the guidance sees the measured position p_m = p + b (a constant per-run bias b, no jitter), so on
    # one leg its cross-track y_e(p_m) and the true one y_e(p) (TrueTrackErrors) differ by the constant
    # R_2 . b (the leg frame's second row); without sensors the two are the same numbers.
    from auvcli.mission.run import run_follow

    m = _mission(duration=30.0, current="constant")
    biased = dataclasses.replace(RAW, position_noise=0.0, position_bias=3.0)  # unfiltered: p_m - p is b exactly
    r = run_follow(params, [m], laws=("pid",), sensors=biased)
    d = r.refs["track.cross_track"][:, 0] - r.refs["los.cross_track"][:, 0]
    assert np.ptp(d) < 1e-9 and abs(d[0]) > 0.05, (np.ptp(d), d[0])
    plain = run_follow(params, [m], laws=("pid",))
    assert np.array_equal(plain.refs["track.cross_track"], plain.refs["los.cross_track"])
    assert np.array_equal(plain.refs["track.vertical_track"], plain.refs["los.vertical_track"])
    # the metrics are the true track's: here every sample is recorded (record_every = dt), no transient
    rms = lambda e: float(np.sqrt(np.mean(e ** 2)))  # noqa: E731
    assert r.metrics.cross_track_rms[0] == pytest.approx(rms(r.refs["track.cross_track"][:, 0]), rel=1e-9)
    assert r.metrics.cross_track_rms[0] != pytest.approx(rms(r.refs["los.cross_track"][:, 0]), rel=1e-3)
