"""The Rust master (examples/cosim.rs) against the fmpy master (examples/uuv_loop.py).

Both load the same FMU binaries and make the same FMI calls in the same order with the same
arguments (docs/closed-loop.md), so every recorded signal must be equal to the bit, not merely
close. f1 and f2 are not compared: uuv_loop computes them in NumPy after the run, the Rust
master does not record them.
"""

import csv
import dataclasses
import json
import os
import pathlib
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile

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
        (["--stop", "1.005"], "stop time 1.005 s: not a whole multiple of the step 0.01 s"),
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


# A run's arguments, hostile or wrong: one line naming the problem and what is valid, exit code 1
# (the master's code for every error), never a panic, a hang or a huge allocation.

BAD_GRIDS = [
    (["--stop", "1e308"], (1e308, 0.01)),
    (["--stop", "1e15"], (1e15, 0.01)),
    (["--stop", "1e7"], (1e7, 0.01)),
    (["--metrics", "--stop", "1e300", "--step", "1"], (1e300, 1.0)),
    (["--step", "0"], (300.0, 0.0)),
    (["--step", "-0.01"], (300.0, -0.01)),
    (["--scenario", "paper", "--step", "0.007"], (300.0, 0.007)),
    (["--stop", "nan"], (float("nan"), 0.01)),
]


def run_quickly(cosim, *args, **kw):
    """The master on arguments that it must refuse or run within a minute."""
    return subprocess.run([str(cosim), *args], capture_output=True, text=True, timeout=60, **kw)


@pytest.mark.parametrize("args, grid", BAD_GRIDS)
def test_a_bad_grid_is_the_one_line_error_of_both_masters(cosim, dist_dir, args, grid):
    with pytest.raises(ValueError) as fmpy:
        uuv_loop.grid_steps(*grid)
    out = run_quickly(cosim, "--dist", str(dist_dir), "--quiet", *args)
    assert (out.returncode, out.stdout, out.stderr) == (1, "", f"cosim: {fmpy.value}\n")


def test_a_bad_line_of_a_batch_is_its_failed_line_and_the_batch_goes_on(cosim, dist_dir):
    lines = [[], ["--stop", "1e308"], ["--diverge-at", "NaN"], ["--stop", "1e15"], ["--step", "0"], []]
    out = run_quickly(cosim, "--dist", str(dist_dir), "--quiet", "--metrics", "--stop", "1", "--rms-window", "0,1", "--batch", "-",
                      input="".join(json.dumps(line) + "\n" for line in lines))
    assert out.returncode == 1 and "panicked" not in out.stderr, out.stderr
    runs = [json.loads(line) for line in out.stdout.splitlines()]
    assert len(runs) == len(lines), out.stdout
    first, last = ({k: v for k, v in r.items() if k != "loop_ms"} for r in (runs[0], runs[-1]))
    assert first["diverged"] is False and first == last, "the runs after the bad lines are the first one"
    with pytest.raises(ValueError) as step:
        uuv_loop.grid_steps(1.0, 0.0)
    errors = [f"stop time 1e308 s at step 0.01 s: more than the {uuv_loop.MAX_STEPS} steps a run may have",
              "--diverge-at NaN: must be finite and positive",
              f"stop time 1000000000000000.0 s at step 0.01 s: more than the {uuv_loop.MAX_STEPS} steps a run may have",
              str(step.value)]
    assert runs[1:-1] == [{"failed": True, "run": i, "error": e} for i, e in enumerate(errors, start=2)]


def test_numeric_options_are_finite_and_the_summary_says_nan_nowhere(cosim, dist_dir):
    # The summary of a run that ends before its window says so; --metrics refuses that window.
    out = run_quickly(cosim, "--dist", str(dist_dir), "--quiet", "--stop", "1")
    assert out.returncode == 0, out.stderr
    assert "NaN" not in out.stdout and out.stdout.rstrip().endswith("RMS distance 100-300 s: none, the window holds no communication point")
    refused = [
        (["--metrics", "--stop", "1"], "--rms-window 100,300 holds no communication point (the run: 0 to 1.0 s)"),
        (["--diverge-at", "NaN"], "--diverge-at NaN: must be finite and positive"),
        (["--metrics", "--envelope-bin", "1e-300"], "--envelope-bin 1e-300: 300.0 s in bins of 1e-300 s is more than the 10000000 bins an envelope may have"),
        (["--metrics", "--max-abs-after", "r,400"], "--max-abs-after r,400.0: T must be within the run, 0 to 300.0 s"),
        (["--stop", "1", "--set", "plant.m=nan"], 'UuvPlant.m is Real, and "nan" is not one'),
    ]
    for args, message in refused:
        out = run_quickly(cosim, "--dist", str(dist_dir), "--quiet", *args)
        assert (out.returncode, out.stdout) == (1, ""), (args, out.stdout, out.stderr)
        assert out.stderr == f"cosim: {message}\n", (args, out.stderr)


def repacked(src, dst, edit):
    """The FMU `src` as `dst`, its modelDescription.xml edited by `edit` (an ElementTree root)."""
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(dst, "w") as out:
        for info in z.infolist():
            data = z.read(info.filename)
            if info.filename == "modelDescription.xml":
                root = ET.fromstring(data)
                edit(root)
                data = ET.tostring(root, encoding="utf-8", xml_declaration=True)
            out.writestr(info, data)
    return dst


def variable(root, name):
    return next(v for v in root.iter("ScalarVariable") if v.get("name") == name)


def my_hull(dist_dir, tmp_path, x="north", causality=None, integer=False):
    """UuvPlant as a hull of one's own, MyHull, whose x is called `x`: a parameter if
    `causality` says so, an Integer if `integer`."""
    def edit(root):
        root.set("modelName", "MyHull")
        v = variable(root, "x")
        v.set("name", x)
        if causality:
            v.attrib.update(causality=causality, variability="fixed", initial="exact")
            v[0].set("start", "0")
        if integer:
            v[0].tag = "Integer"
            v[0].attrib.pop("unit", None)
    path = tmp_path / f"MyHull_{len(list(tmp_path.glob('*.fmu')))}.fmu"
    return repacked(fmu_file(dist_dir, "UuvPlant"), path, edit)


def test_the_master_refuses_the_hulls_fmu_build_refuses(cosim, dist_dir, tmp_path):
    fine = my_hull(dist_dir, tmp_path)
    cases = [
        (my_hull(dist_dir, tmp_path, causality="parameter"), ["north=x"], "MyHull.north -> UuvController.x must go from an output to an input"),
        (my_hull(dist_dir, tmp_path, integer=True), ["north=x"], "MyHull.north -> UuvController.x connects a Integer to a Real"),
        (fine, ["north=x", "NOSUCH=x2"], 'MyHull has no variable "NOSUCH" (--connect NOSUCH=x2)'),
        (fine, ["north=x", "psi=NOSUCH"], '--connect psi=NOSUCH: UuvPlant has no variable "NOSUCH" for the hull\'s "psi" to stand for'),
        (fine, ["north=x", "y=x"], '--connect north=x and --connect y=x: two of MyHull\'s variables for UuvPlant\'s "x"'),
        (fine, ["north=x", "north=y"], '--connect north=x and --connect north=y: MyHull\'s "north" for two of UuvPlant\'s variables'),
        (fine, ["north=x", "u=y"], '--connect u=y: MyHull\'s "u" for UuvPlant\'s "y" and, left out of the map, for its "u" too; '
                                   'map u as well (--connect THEIRS=u)'),
        (fine, ["north=x", "new\nline=y"], 'MyHull has no variable "new\\nline" (--connect new\\nline=y)'),
    ]
    for hull, pairs, message in cases:
        connect = [a for pair in pairs for a in ("--connect", pair)]
        out = run_quickly(cosim, "--dist", str(dist_dir), "--quiet", "--stop", "1", "--plant", str(hull), *connect)
        assert (out.returncode, out.stdout) == (1, ""), (pairs, out.stdout, out.stderr)
        assert out.stderr == f"cosim: {message}\n", (pairs, out.stderr)


def test_a_hull_name_with_an_equals_sign_is_split_at_the_last_one(cosim, dist_dir, tmp_path):
    hull = my_hull(dist_dir, tmp_path, x="pos=north")
    metrics = ["--quiet", "--metrics", "--stop", "1", "--rms-window", "0,1"]
    ours = run_quickly(cosim, "--dist", str(dist_dir), *metrics)
    theirs = run_quickly(cosim, "--dist", str(dist_dir), *metrics, "--plant", str(hull), "--connect", "pos=north=x")
    assert ours.returncode == 0 and theirs.returncode == 0, theirs.stderr
    same = [{k: v for k, v in json.loads(out.stdout).items() if k != "loop_ms"} for out in (ours, theirs)]
    assert same[0] == same[1]
    assert uuv_loop.Hull.parse(hull, ["pos=north=x"]).names == {"x": "pos=north"}


def test_csv_header_quotes_a_name_as_rfc_4180_has_it(cosim, dist_dir, tmp_path):
    odd = 'x_e, "body"\nframe'
    dist = tmp_path / "dist"
    dist.mkdir()
    for model in ("MotherSubmarine", "UuvPlant"):
        (dist / f"{model}.fmu").symlink_to(fmu_file(dist_dir, model).resolve())
    repacked(fmu_file(dist_dir, "UuvController"), dist / "UuvController.fmu", lambda root: variable(root, "x_e").set("name", odd))
    out = run_quickly(cosim, "--dist", str(dist), "--quiet", "--stop", "1", "--csv", str(tmp_path / "run.csv"))
    assert out.returncode == 0, out.stderr
    with open(tmp_path / "run.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert odd in rows[0] and {len(r) for r in rows} == {len(rows[0])} and len(rows) == 1 + 101
    assert rows[0][:3] == ["time", "x_r", "y_r"] and not list(tmp_path.glob("*.partial"))


@pytest.mark.parametrize("step, message", [
    (0, "step 0.0 s: must be finite and positive"),
    (-0.01, "step -0.01 s: must be finite and positive"),
    (0.007, "stop time 300.0 s: not a whole multiple of the step 0.007 s"),
    (float("inf"), "step inf s: must be finite and positive"),
    (1e-300, "stop time 300.0 s at step 1e-300 s: more than the 10000000 steps a run may have"),
])
def test_uuv_loop_refuses_a_bad_grid_before_it_loads_an_fmu(tmp_path, step, message):
    sc = uuv_loop.load_scenarios()["paper"]
    with pytest.raises(ValueError) as e:
        uuv_loop.run(dataclasses.replace(sc, step=step), dist=tmp_path / "nowhere")
    assert str(e.value) == message
    # The scenario file and the command line, the same.
    data = json.loads((REPO / "examples" / "scenarios.json").read_text())
    data["scenarios"]["paper"]["step"] = step
    bad = tmp_path / "scenarios.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ValueError) as e:
        uuv_loop.load_scenarios(bad)
    assert str(e.value) == f"{bad}: scenario 'paper': {message}"
    out = subprocess.run([sys.executable, str(REPO / "examples" / "uuv_loop.py"), "paper", "--scenarios", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and out.stderr.endswith(f"error: {bad}: scenario 'paper': {message}\n"), out.stderr
    assert "Traceback" not in out.stderr
