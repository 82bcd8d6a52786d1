"""Provenance records (auvcli.provenance). Expected values are *analytic* (the record's contract)."""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess

import pytest

import auvcli
from auvcli import provenance as prov
from auvcli.config.scenario import load_config
from auvcli.output.serialize import dumps_json


@pytest.fixture(scope="module")
def cfg():
    return load_config(None)


def test_split_and_keys(cfg):
    rec = prov.provenance(cfg, seed=5, command=["auvcli", "sweep"])
    assert list(rec) == ["deterministic", "volatile"]
    assert list(rec["deterministic"]) == ["config", "versions", "git", "seed"]
    assert set(rec["volatile"]) == {"date", "hostname", "platform", "command"}
    assert set(rec["deterministic"]["git"]) == {"revision", "dirty"}, "git revision is deterministic (issue 7)"
    assert rec["deterministic"]["seed"] == 5
    assert rec["volatile"]["command"] == ["auvcli", "sweep"]
    dumps_json(rec)  # must be JSON-serialisable with allow_nan=False


def test_deterministic_part_is_stable(cfg):
    a = dumps_json(prov.deterministic_provenance(cfg, seed=1))
    b = dumps_json(prov.deterministic_provenance(load_config(None), seed=1))
    assert a == b, "same config and seed must give the same bytes"
    for volatile_word in ("date", "hostname", platform.node()):
        assert f'"{volatile_word}"' not in a, f"volatile field {volatile_word!r} leaked into the deterministic part"


def test_config_hashes_and_content(cfg):
    c = prov.deterministic_provenance(cfg)["config"]
    assert c["sha256"] == hashlib.sha256(cfg.path.read_bytes()).hexdigest()
    assert c["vehicle"]["sha256"] == hashlib.sha256(cfg.vehicle.file.read_bytes()).hexdigest()
    assert c["vehicle"]["water_density_kg_m3"] == cfg.vehicle.water_density
    assert c["scenario"] == json.loads(json.dumps(cfg.raw)), "the parsed TOML as written"
    assert set(c["sections"]) == set(cfg.sections), "every section, defaults applied"


def test_config_change_changes_hash(tmp_path, cfg):
    p = tmp_path / "s.toml"
    p.write_text('[vehicle]\nfile = "vehicles/nps_auv_ii.toml"\nwater_density_kg_m3 = 1025.0\n')
    c = prov.resolved_config(load_config(p))
    assert c["sha256"] != prov.resolved_config(cfg)["sha256"]
    assert c["vehicle"]["water_density_kg_m3"] == 1025.0
    assert c["vehicle"]["sha256"] == prov.resolved_config(cfg)["vehicle"]["sha256"], "same vehicle file"


def test_versions():
    v = prov.package_versions()
    assert v["python"] == platform.python_version()
    assert v["auvcli"] == auvcli.__version__
    for name in prov.PACKAGES:
        assert name in v
    import numpy

    assert v["numpy"] == numpy.__version__


def test_versions_equal_the_distributions_metadata():
    """*analytic*: an imported module's ``__version__`` and its distribution's metadata are the same version."""
    from importlib import metadata

    import matplotlib  # noqa: F401 - imported, so that its __version__ is the one read

    for name, v in prov.package_versions().items():
        if name != "python":
            try:
                assert v == metadata.version(name), name
            except metadata.PackageNotFoundError:
                assert v is None or name == "auvcli", name


def test_platform_text_is_platform_platform():
    """*analytic*: the same string as :func:`platform.platform` (GNU ``uname -p``: ``unknown`` or the machine)."""
    assert prov._platform_text() == platform.platform()


def test_git_dirty_flag_matches_git_status():
    """*analytic*: ``dirty`` is whether ``git status --porcelain`` lists a tracked file."""
    g = prov.git_revision()
    if g["revision"] is None:
        pytest.skip("not running from a git checkout")
    out = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                         cwd=prov.Path(prov.__file__).parent.parent, capture_output=True, text=True, timeout=5).stdout
    assert g["dirty"] == bool(out.strip())


def _copy_info(folder):
    """``_git_info`` of a copy of the provenance module at ``folder/auvcli/provenance.py`` (copied if missing)."""
    import importlib.util
    import shutil

    target = folder / "auvcli" / "provenance.py"
    if not target.exists():
        target.parent.mkdir(parents=True)
        shutil.copy(prov.__file__, target)
    spec = importlib.util.spec_from_file_location("_prov_copy", target)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod._git_info()


def test_git_revision_only_of_the_packages_own_checkout(tmp_path):
    """*analytic*: a copy in another repository's sub-folder has no revision; at a checkout's top, its HEAD and
    whether a tracked file changed."""
    def git(*args):
        return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path,
                              capture_output=True, text=True, timeout=10, check=True).stdout

    try:
        git("init", "-q")
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("git not available")
    (tmp_path / "a.txt").write_text("a\n")
    git("add", "a.txt")
    git("commit", "-q", "-m", "x")
    head = git("rev-parse", "HEAD").strip()
    assert _copy_info(tmp_path / "sub") == (None, None), "an installed copy inside some other repository"
    assert _copy_info(tmp_path) == (head, False), "untracked files do not make it dirty"
    (tmp_path / "a.txt").write_text("b\n")
    assert _copy_info(tmp_path) == (head, True), "a changed tracked file does"


def test_git_revision_matches_checkout_or_none():
    g = prov.git_revision()
    assert set(g) == {"revision", "dirty"}
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=prov.Path(prov.__file__).parent.parent,
                              capture_output=True, text=True, timeout=5).stdout.strip()
    except OSError:
        head = ""
    if g["revision"] is None:
        assert g["dirty"] is None
    else:
        assert g["revision"] == head and len(head) == 40 and isinstance(g["dirty"], bool)


def test_git_failure_never_raises(monkeypatch):
    prov._git_info.cache_clear()

    def broken(*a, **k):
        raise FileNotFoundError("git")

    monkeypatch.setattr(prov.subprocess, "run", broken)
    try:
        assert prov.git_revision() == {"revision": None, "dirty": None}
    finally:
        prov._git_info.cache_clear()


def test_none_config_and_plain_conversion():
    import numpy as np

    rec = prov.deterministic_provenance(None, seed=None)
    assert rec["config"] is None and rec["seed"] is None
    assert prov._plain({"a": (1, np.float64(2.0)), "b": np.array([1, 2]), "c": float("nan")}) == {
        "a": [1, 2.0], "b": [1, 2], "c": None}


def test_extra_is_recorded_as_plain_data(cfg):
    import numpy as np

    rec = prov.deterministic_provenance(cfg, seed=2, extra={"speeds_mps": np.array([0.5, 1.0]), "backend": "numpy"})
    assert list(rec) == ["config", "versions", "git", "seed", "extra"]
    assert rec["extra"] == {"speeds_mps": [0.5, 1.0], "backend": "numpy"}
    assert "extra" not in prov.deterministic_provenance(cfg), "no extra key unless given"


def test_outputdir_write_provenance_byte_identical_and_volatile_in_marker(tmp_path, cfg):
    """analytic (issue 7): provenance.json is the same bytes for the same inputs and holds config,
    versions, git revision and seed; date, host and command line go to the marker file only."""
    from auvcli.output.folder import OutputDir
    from auvcli.output.ownership import MARKER

    texts, markers = [], []
    for name in ("a", "b"):
        with OutputDir(tmp_path / name, command="sweep") as od:
            rec = od.write_provenance(cfg, seed=7, command=["auvcli", "sweep", "--out", name], extra={"k": 1})
        texts.append((tmp_path / name / "provenance.json").read_bytes())
        markers.append(json.loads((tmp_path / name / MARKER).read_text()))
    assert texts[0] == texts[1], "provenance.json must be byte-identical for the same inputs"
    written = json.loads(texts[0])
    assert written == rec, "write_provenance returns what it wrote"
    assert written["seed"] == 7 and written["extra"] == {"k": 1}
    assert written["git"] == prov.git_revision() and written["versions"] == prov.package_versions()
    assert written["config"]["sha256"] == hashlib.sha256(cfg.path.read_bytes()).hexdigest()
    for volatile_word in ('"date"', '"hostname"', '"command"', f'"{platform.node()}"'):
        assert volatile_word not in texts[0].decode(), f"{volatile_word} leaked into provenance.json"
    run = markers[1]["run"]
    assert run["command"] == ["auvcli", "sweep", "--out", "b"] and run["date"] and "hostname" in run, run
