"""The Rust master (examples/cosim.rs) against the fmpy master (examples/uuv_loop.py).

Both load the same FMU binaries and make the same FMI calls in the same order with the same
arguments (docs/closed-loop.md), so every recorded signal must be equal to the bit, not merely
close. f1 and f2 are not compared: uuv_loop computes them in NumPy after the run, the Rust
master does not record them.
"""

import csv
import json
import os
import pathlib
import re
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import REPO, fmu_file

sys.path.insert(0, str(REPO / "examples"))
import uuv_loop  # noqa: E402


@pytest.fixture(scope="session")
def cosim() -> pathlib.Path:
    """The release build of the example, built once per session (cargo says where it is)."""
    cargo = os.environ.get("CARGO", "cargo")
    out = subprocess.run([cargo, "build", "--release", "--example", "cosim", "--message-format=json"],
                         cwd=REPO, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.fail(f"cargo build --release --example cosim failed:\n{out.stderr[-4000:]}")
    for line in out.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg["target"]["name"] == "cosim" and msg.get("executable"):
            return pathlib.Path(msg["executable"])
    pytest.fail("cargo built no executable for the example cosim")


def run_cosim(cosim, dist, *args):
    """Runs the master; returns (completed process, wall time of the whole process in s)."""
    t0 = time.perf_counter()
    out = subprocess.run([str(cosim), "--dist", str(dist), *args], capture_output=True, text=True, timeout=600)
    return out, time.perf_counter() - t0


def read_csv(path):
    """{column: array}; Python's float() reads Rust's shortest round-trip repr exactly."""
    with open(path, newline="") as f:
        rows = csv.reader(f)
        names = next(rows)
        data = np.array([[float(x) for x in row] for row in rows])
    return {name: data[:, j] for j, name in enumerate(names)}


def assert_same_to_the_bit(rust, fmpy):
    expected = [n for n in fmpy if n not in ("f1", "f2")]
    assert list(rust) == expected, "the Rust master's columns are uuv_loop.run's, in its order"
    for name in expected:
        a, b = rust[name], fmpy[name]
        assert a.shape == b.shape, name
        if not np.array_equal(a.view(np.uint64), b.view(np.uint64)):
            k = int(np.flatnonzero(a.view(np.uint64) != b.view(np.uint64))[0])
            pytest.fail(f"{name} differs first at row {k} (t = {fmpy['time'][k]}): {a[k]!r} != {b[k]!r}")


@pytest.mark.parametrize("scenario, args", [
    ("paper", ["--scenario", "paper"]),
    ("rbf_off", ["--scenario", "paper", "--set", "controller.rbf_on=false"]),
    ("practical", ["--scenario", "practical"]),
    ("practical_acoustic", ["--scenario", "practical_acoustic"]),
])
def test_same_signals_as_fmpy_to_the_bit(cosim, dist_dir, tmp_path, scenario, args):
    sc = uuv_loop.load_scenarios()[scenario]
    for role in uuv_loop.ROLES:
        fmu_file(dist_dir, sc.loop.units[role])
    assert (sc.stop_time, sc.step) == (300.0, 0.01), "the master's default grid is this scenario's"
    path = tmp_path / f"{scenario}.csv"
    out, wall = run_cosim(cosim, dist_dir, *args, "--csv", str(path), "--quiet", "--profile")
    assert out.returncode == 0, out.stderr
    summary = out.stdout.strip()
    loop_ms = float(re.search(r"in ([0-9.]+) ms wall \(loop only\)", summary).group(1))
    print(f"\n{scenario}: Rust master {loop_ms:.1f} ms for the loop, {wall:.2f} s for the whole process\n{summary}")

    t0 = time.perf_counter()
    fmpy = uuv_loop.run(sc, dist_dir)
    print(f"{scenario}: fmpy master {time.perf_counter() - t0:.2f} s")
    rust = read_csv(path)
    assert_same_to_the_bit(rust, fmpy)
    # The summary's numbers are the recorded ones.
    d = np.hypot(fmpy["x"] - fmpy["x_r"], fmpy["y"] - fmpy["y_r"])
    assert f"final distance {d[-1]:.4f} m" in summary


def test_errors_are_messages_with_exit_code_1(cosim, dist_dir, tmp_path):
    cases = [
        (["--set", "plant.no_such_name=1"], 'UuvPlant (UuvPlant) has no variable "no_such_name" (--set or --scenario)'),
        (["--set", "plant.fc_on=1"], 'UuvPlant.fc_on is Boolean, and "1" is not one'),
        (["--set", "controller.target_hold=0.5"], "UuvController.target_hold is Integer"),
        (["--set", "rudder.x=1"], "the unit is one of target, plant, controller"),
        (["--stop", "1.005"], "is not a positive multiple of --step"),
        (["--scenario", "nope"], 'examples/scenarios.json has no scenario "nope"'),
        (["--loop", "nope"], '--loop "nope": examples/scenarios.json has no such loop'),
        (["--connect", "north=x"], "--connect names the variables of a --plant of one's own"),
        # Refused by the FMU: its message comes along.
        (["--set", "plant.scale=-1"], "UuvPlant: fmi2SetReal(scale) at t = 0 s: UuvPlant (UuvPlant#1): fmi2SetReal returned fmi2Error"),
        (["--dist", str(tmp_path)], "MotherSubmarine.fmu is missing"),
    ]
    for args, message in cases:
        out, _ = run_cosim(cosim, dist_dir, "--quiet", "--stop", "1", *args)
        assert out.returncode == 1, (args, out.stdout, out.stderr)
        assert message in out.stderr, (args, out.stderr)
        assert "panicked" not in out.stderr
    out, _ = run_cosim(cosim, dist_dir, "--quiet", "--stop", "1", "--set", "plant.scale=-1")
    assert "below its minimum" in out.stderr
