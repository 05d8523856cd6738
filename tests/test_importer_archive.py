"""The Rust master's extraction folders (src/importer/cleanup.rs) and archive checks
(src/zip.rs), end to end on examples/cosim.rs in a private TMPDIR: no `uuv-fmi-*` folder is
left behind when the master ends normally, when it refuses a hostile archive, when SIGINT,
SIGTERM or SIGHUP interrupt it (it then ends by that signal), or, for a master killed with
SIGKILL, once the next master has run.

The master is test_rust_master's: the release build of the example.
"""

import os
import pathlib
import shutil
import signal
import subprocess
import time
import zipfile

import pytest

from conftest import fmu_file
from test_rust_master import cosim  # noqa: F401  (the session fixture)

# The paper loop's FMUs, the ones the master loads by default.
UNITS = ("MotherSubmarine", "UuvPlant", "UuvController")


@pytest.fixture
def tmpdir_env(tmp_path):
    """(a private, empty TMPDIR, the environment that sets it)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    return tmp, {**os.environ, "TMPDIR": str(tmp)}


def folders(tmp: pathlib.Path) -> list:
    return sorted(p.name for p in tmp.glob("uuv-fmi-*"))


def default_signals():
    """In the child, before exec: SIGINT, SIGTERM, SIGHUP at their default action (a job started
    in the background of a script has SIGINT ignored, and an ignored signal stays ignored)."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


def start_long_run(cosim, dist, env):
    """A master on a run far longer than the test (metrics only: no rows kept)."""
    return subprocess.Popen([str(cosim), "--dist", str(dist), "--stop", "100000", "--envelope-bin", "100000", "--metrics"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=default_signals)


def wait_extracted(proc, tmp, timeout=120.0):
    """Waits until the three FMUs are extracted (each folder holds its binary) and the master
    has had a moment to start its loop."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if proc.poll() is not None:
            pytest.fail(f"the master ended early ({proc.returncode}): {proc.stderr.read().decode()[-2000:]}")
        done = [d for d in tmp.glob("uuv-fmi-*") if any((d / "binaries" / "linux64").glob("*.so"))]
        if len(done) == len(UNITS):
            time.sleep(0.5)
            return
        time.sleep(0.05)
    proc.kill()
    pytest.fail(f"no three extracted folders after {timeout} s: {folders(tmp)}")


@pytest.fixture
def dist(dist_dir):
    for name in UNITS:
        fmu_file(dist_dir, name)
    return dist_dir


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP], ids=lambda s: s.name)
def test_an_interrupted_master_removes_its_folders(cosim, dist, tmpdir_env, sig):  # noqa: F811
    tmp, env = tmpdir_env
    proc = start_long_run(cosim, dist, env)
    wait_extracted(proc, tmp)
    assert len(folders(tmp)) == len(UNITS)
    proc.send_signal(sig)
    try:
        proc.wait(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == -sig, f"the master ends by the signal: {proc.returncode}, {proc.stderr.read().decode()[-2000:]}"
    assert folders(tmp) == []


def test_a_normal_run_removes_its_folders(cosim, dist, tmpdir_env):  # noqa: F811
    tmp, env = tmpdir_env
    out = subprocess.run([str(cosim), "--dist", str(dist), "--stop", "1", "--quiet"], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert folders(tmp) == []


def test_the_folders_of_a_killed_master_go_with_the_next_run(cosim, dist, tmpdir_env):  # noqa: F811
    tmp, env = tmpdir_env
    proc = start_long_run(cosim, dist, env)
    wait_extracted(proc, tmp)
    proc.kill()
    proc.wait(timeout=30)
    assert len(folders(tmp)) == len(UNITS), "SIGKILL cannot be handled: the folders stay"
    out = subprocess.run([str(cosim), "--dist", str(dist), "--stop", "1", "--quiet"], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert folders(tmp) == [], "the next master removed the folders of the process that is gone"


def test_a_hostile_archive_is_refused_and_leaves_nothing(cosim, dist, tmpdir_env, tmp_path):  # noqa: F811
    """MotherSubmarine.fmu with a second modelDescription.xml (zipfile writes it, with a
    warning): fmpy reads the last one, the master refuses both."""
    tmp, env = tmpdir_env
    hostile = tmp_path / "dist"
    hostile.mkdir()
    for name in UNITS[1:]:
        shutil.copy(dist / f"{name}.fmu", hostile)
    with zipfile.ZipFile(dist / "MotherSubmarine.fmu") as good, zipfile.ZipFile(hostile / "MotherSubmarine.fmu", "w") as z:
        for info in good.infolist():
            z.writestr(info, good.read(info))
        with pytest.warns(UserWarning, match="Duplicate name"):
            z.writestr("modelDescription.xml", good.read("modelDescription.xml").replace(b"MotherSubmarine", b"Other"))
    out = subprocess.run([str(cosim), "--dist", str(hostile), "--stop", "1", "--quiet"], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 1
    assert "MotherSubmarine.fmu: entries \"modelDescription.xml\" and \"modelDescription.xml\" are the same path" in out.stderr, out.stderr
    assert folders(tmp) == []
