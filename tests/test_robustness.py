"""The robustness campaign (examples/robustness.py) on a small scale: 20 draws of 100 s through a
dask LocalCluster, the Rust master's metrics against its own CSV, divergence as a verdict, and
its batch mode (several draws in one process) against one process per draw.

The full campaign (1000 draws of 300 s, docs/robustness.md) is not run here; this runs the same
code on a short scenario: the RMS window is [stop/3, stop] = [33.3, 100] s.
"""

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from campaign import cosim, dist  # noqa: F401 (fixtures)
from conftest import REPO

sys.path.insert(0, str(REPO / "examples"))
import robustness  # noqa: E402

DRAWS = 20
STOP = 100.0
TABLE_1 = ["m", "I_z", "X_udot", "Y_vdot", "N_rdot", "X_u", "X_uu", "Y_v", "Y_vv", "N_r", "N_rr"]


# What the practical preset must meet on the small campaign (no divergence, median RMS <= 0.05 m,
# p95 <= 0.5 m, |tau_r| at its limit < 1 % of the time after 30 s in every draw), here on the
# short run's window [stop/3, stop].
PRACTICAL_BOUNDS = {"diverged": 0, "median": 0.05, "p95": 0.5, "at_limit_max": 0.01}
# The loop's wall time: the one field of a metrics line that differs between two runs of a draw.
LOOP_MS = re.compile(r'"loop_ms":[-+.e0-9]+,')


@pytest.fixture(scope="module")
def client():
    c = robustness.start_client(None, n_workers=2)
    yield c
    robustness.stop_client(c)


@pytest.fixture(scope="module")
def small(client, cosim, dist):
    # Every preset: one whose controller lacks a parameter it sets is an error, not a skip.
    return robustness.campaign(client, cosim, dist, list(robustness.PRESETS), DRAWS, stop=STOP)


def test_uncertain_parameters_are_the_plants_masses_and_dampings(dist):
    md = robustness.model_description(dist, "UuvPlant")
    params = dict(robustness.uncertain_parameters(md))
    assert set(TABLE_1) <= set(params), "every Table 1 mass, inertia and damping is drawn"
    for name in ("scale", "h_max", "x0", "u0", "r0", "psi0", "fc_gain", "tau_u", "tau_r", "F_x", "M_z"):
        assert name not in params
    start = {v.name: float(v.start) for v in md.modelVariables if v.type == "Real" and v.start is not None}
    assert all(params[n] == start[n] for n in params)
    assert params["m"] == 185.0 and params["X_udot"] == -30.0


def test_draws_are_seeded_and_prefix_stable():
    a = robustness.draw_factors(DRAWS, TABLE_1)
    assert a.shape == (DRAWS, 11) and a.min() >= 0.7 and a.max() <= 1.3
    assert np.array_equal(a, robustness.draw_factors(DRAWS, TABLE_1, robustness.SEED))
    assert np.array_equal(a, robustness.draw_factors(1000, TABLE_1)[:DRAWS]), "a small campaign is the start of the full one"
    assert not np.array_equal(a, robustness.draw_factors(DRAWS, TABLE_1, robustness.SEED + 1))
    more = robustness.draw_factors(DRAWS, TABLE_1[:5] + ["a_new_term"] + TABLE_1[5:])
    assert np.array_equal(np.delete(more, 5, axis=1), a), "a new parameter leaves the others' draws as they were"
    big = robustness.draw_factors(1000, TABLE_1)
    assert abs(big.mean() - 1.0) < 0.01 and big.min() < 0.71 and big.max() > 1.29
    assert np.abs(np.corrcoef(big, rowvar=False) - np.eye(11)).max() < 0.15, "the columns are independent streams"


def test_small_campaign_completes_with_the_same_draws_for_every_preset(small):
    assert "paper" in small["presets"]
    assert len(small["factors"]) == DRAWS
    for name, preset in small["presets"].items():
        assert len(preset["runs"]) == DRAWS, name
        for run in preset["runs"]:
            if run["diverged"]:
                assert run["reason"] and "rms" not in run, "a diverged run is a verdict, not a number"
            else:
                assert np.isfinite([run["rms"], run["max_tau_u"], run["max_tau_r"]]).all()
                assert run["rms_window"] == [STOP / 3, STOP]
                assert 0.0 <= run["at_limit_after_30"] <= 1.0
                assert len(run["envelope"]["tau_r"]) == STOP
        s = robustness.summary(preset)
        print(f"\n{name}: {s}")
    print(robustness.table(small))


def test_same_seed_same_metrics(small, client, cosim, dist):
    again = robustness.campaign(client, cosim, dist, list(small["presets"]), DRAWS, stop=STOP)
    assert again["factors"] == small["factors"]
    for name in small["presets"]:
        for a, b in zip(small["presets"][name]["runs"], again["presets"][name]["runs"]):
            timing = ("loop_ms", "cpu_s")
            a, b = ({k: v for k, v in r.items() if k not in timing} for r in (a, b))
            assert a == b, name


def test_uploaded_master_gives_the_same_runs(small, client, cosim, dist):
    robustness.upload(client, cosim, dist)
    up = robustness.campaign(client, cosim, dist, ["paper"], 3, stop=STOP, uploaded=True)
    for a, b in zip(small["presets"]["paper"]["runs"][:3], up["presets"]["paper"]["runs"]):
        assert a["rms"] == b["rms"] and a["envelope"] == b["envelope"]


def test_practical_preset_meets_its_bounds(small):
    s = robustness.summary(small["presets"]["practical"])
    bounds = PRACTICAL_BOUNDS
    assert s["diverged"] <= bounds["diverged"], s
    assert s["median"] <= bounds["median"], s
    assert s["p95"] <= bounds["p95"], s
    assert s["at_limit_max"] < bounds["at_limit_max"], s


def run_master(cosim, dist, *args):
    return subprocess.run([str(cosim), "--dist", str(dist), "--quiet", *args], capture_output=True, text=True, timeout=300)


def test_metrics_are_those_of_the_recorded_run(cosim, dist, tmp_path):
    """--metrics and --csv of one run: the JSON line is what the recorded signals give."""
    params = robustness.uncertain_parameters(robustness.model_description(dist, "UuvPlant"))
    scenario = robustness.uuv_loop.load_scenarios()[robustness.SCENARIO]
    args = robustness.base_args(scenario, "paper", dict(scenario.controller), STOP, robustness.PLANT_H_MAX, 100.0)
    args += robustness.draw_args(params, robustness.draw_factors(1, [n for n, _ in params])[0])
    csv = tmp_path / "run.csv"
    out = run_master(cosim, dist, *args, "--csv", str(csv))
    assert out.returncode == 0, out.stderr
    m = json.loads(out.stdout)
    # Without --csv the run records and reads only what the metrics use: the same line.
    alone = run_master(cosim, dist, *args)
    assert LOOP_MS.sub("", alone.stdout) == LOOP_MS.sub("", out.stdout)
    data = np.genfromtxt(csv, delimiter=",", names=True)
    t, d = data["time"], np.hypot(data["x"] - data["x_r"], data["y"] - data["y_r"])
    tau_u, tau_r = np.abs(data["tau_u"]), np.abs(data["tau_r"])
    w = (t >= STOP / 3) & (t <= STOP)
    assert m["rms"] == pytest.approx(np.sqrt(np.mean(d[w] ** 2)), rel=1e-12)
    assert m["final_distance"] == d[-1] and m["max_distance"] == d.max()
    assert (m["max_tau_u"], m["max_tau_r"]) == (tau_u.max(), tau_r.max())
    assert (m["max_tau_u_after_5"], m["max_tau_r_after_5"]) == (tau_u[t >= 5].max(), tau_r[t >= 5].max())
    late = t >= 30
    assert m["at_limit_after_30"] == pytest.approx(np.mean(tau_r[late] >= 100.0), rel=1e-12)
    assert 0 < m["at_limit_after_30"] < 1, "the threshold of this check cuts the signal"
    bins = np.minimum((t / 1.0).astype(int), int(STOP) - 1)
    assert m["envelope"]["tau_r"] == [tau_r[bins == i].max() for i in range(int(STOP))]
    assert m["envelope"]["distance"] == [d[bins == i].max() for i in range(int(STOP))]


def preset_runs(dist, name, n):
    """The master's common options of a preset and the first n draws' own arguments, as the campaign gives them."""
    params = robustness.uncertain_parameters(robustness.model_description(dist, "UuvPlant"))
    scenario = robustness.uuv_loop.load_scenarios()[robustness.SCENARIO]
    loop, settings = robustness.preset_loop(name, scenario)
    controller_md = robustness.model_description(dist, robustness.controller_of(loop))
    threshold = robustness.tau_r_threshold(settings, controller_md)
    common = robustness.base_args(scenario, loop, settings, STOP, robustness.PLANT_H_MAX, threshold)
    return common, [robustness.draw_args(params, row) for row in robustness.draw_factors(n, [p for p, _ in params])]


def run_batch_process(cosim, dist, common, draws):
    lines = "".join(json.dumps(d) + "\n" for d in draws)
    return subprocess.run([str(cosim), "--dist", str(dist), *common, "--batch", "-"], input=lines, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("preset", list(robustness.PRESETS))
def test_a_batch_prints_the_lines_of_one_process_per_draw(cosim, dist, preset):
    """Draws through one batch process (the FMUs loaded once, instantiated per run) give, byte for
    byte, the lines of the same draws each run in a process of its own; a diverged draw too."""
    common, draws = preset_runs(dist, preset, 4)
    draws.insert(2, draws[0] + ["--set", "plant.fc_gain=1e5"])  # lost on the way: a verdict
    out = run_batch_process(cosim, dist, common, draws)
    assert out.returncode == 0, out.stderr
    alone = []
    for d in draws:
        one = run_master(cosim, dist, *common, *d)
        assert one.returncode == 0, one.stderr
        alone.append(LOOP_MS.sub("", one.stdout.strip()))
    assert [LOOP_MS.sub("", line) for line in out.stdout.splitlines()] == alone
    assert json.loads(alone[2])["diverged"] is True and not json.loads(alone[1])["diverged"]


def test_a_failed_run_of_a_batch_is_its_line_and_fails_the_task(cosim, dist):
    """A run that fails before its loop prints a failure line in its place, the others run, the
    batch exits 1; the campaign's task raises, naming the draw."""
    common, draws = preset_runs(dist, "paper", 2)
    bad = [draws[0], ["--set", "plant.m=-1"], draws[1]]
    out = run_batch_process(cosim, dist, common, bad)
    assert out.returncode == 1
    lines = [json.loads(line) for line in out.stdout.splitlines()]
    assert len(lines) == 3 and not lines[0]["diverged"] and not lines[2]["diverged"]
    assert lines[1]["failed"] is True and lines[1]["run"] == 2 and "m = -1 refused: below its minimum" in lines[1]["error"], lines[1]
    assert "cosim: run 2: UuvPlant: fmi2SetReal(m) at t = 0 s" in out.stderr
    with pytest.raises(RuntimeError, match=r"draw 8 \(--set plant.m=-1\): UuvPlant: fmi2SetReal\(m\)"):
        robustness.run_batch(str(cosim), str(dist), common, 7, bad)
    runs = robustness.run_batch(str(cosim), str(dist), common, 0, draws)
    assert [r["rms"] for r in runs] == [lines[0]["rms"], lines[2]["rms"]]
    assert all(r["cpu_s"] == runs[0]["cpu_s"] > 0 for r in runs), "each run's share of the process's CPU"


def test_chunks_cover_the_draws_in_order_and_shrink_at_the_end():
    for n, workers in [(1000, 2), (20, 2), (3, 2), (7, 16), (1, 1)]:
        parts = robustness.chunks(n, workers)
        assert [a for a, _ in parts] == [0] + [b for _, b in parts[:-1]] and parts[-1][1] == n, (n, workers)
        sizes = [b - a for a, b in parts]
        assert max(sizes) <= robustness.CHUNK and sizes == sorted(sizes, reverse=True), sizes
    sizes = [b - a for a, b in robustness.chunks(1000, 2)]
    assert sizes[0] == robustness.CHUNK and sizes[-3:] == [2, 2, 2] and sum(sizes) == 1000
    assert robustness.chunks(0, 2) == []


def test_divergence_is_a_verdict(cosim, dist):
    # The distance starts at 20 m: a limit of 10 m stops the run at once.
    out = run_master(cosim, dist, "--scenario", "paper", "--stop", "10", "--metrics", "--diverge-at", "10")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == {"diverged": True, "t": 0.0,
                                      "reason": "the UUV-submarine distance 20 m exceeds --diverge-at 10 m at t = 0 s"}
    # A current 10^5 times the paper's pushes the vehicle away: lost on the way, not at the start.
    out = run_master(cosim, dist, "--scenario", "paper", "--stop", "100", "--metrics", "--diverge-at", "50", "--set", "plant.fc_gain=1e5")
    assert out.returncode == 0, out.stderr
    m = json.loads(out.stdout)
    assert m["diverged"] is True and 0 < m["t"] < 100 and "exceeds --diverge-at 50 m" in m["reason"], m
    # 10^8 times the paper's blows the plant up: UuvPlant discards its first step.
    out = run_master(cosim, dist, "--scenario", "paper", "--stop", "100", "--metrics", "--set", "plant.fc_gain=1e8")
    assert out.returncode == 0, out.stderr
    m = json.loads(out.stdout)
    assert m["diverged"] is True and "UuvPlant: fmi2DoStep" in m["reason"] and "fmi2Discard" in m["reason"], m
    # Without --metrics the same run is an error, as before.
    out = run_master(cosim, dist, "--scenario", "paper", "--stop", "100", "--set", "plant.fc_gain=1e8")
    assert out.returncode == 1 and "UuvPlant: fmi2DoStep" in out.stderr
    # A bad option is still an error, not a verdict.
    out = run_master(cosim, dist, "--metrics", "--stop", "1", "--set", "plant.m=-1")
    assert out.returncode == 1


def test_summary_counts_a_diverged_run_as_infinitely_bad():
    ok = {"diverged": False, "rms": 0.1, "max_tau_u": 1.0, "max_tau_r": 2.0, "max_tau_u_after_5": 1.0,
          "max_tau_r_after_5": 2.0, "at_limit_after_30": 0.0}
    runs = [dict(ok, rms=0.01 * (i + 1)) for i in range(19)] + [{"diverged": True, "t": 3.0, "reason": "x"}]
    s = robustness.summary({"runs": runs, "tau_r_threshold": 2100.0, "wall": 1.0})
    assert s["diverged"] == 1 and s["max"] == np.inf and s["p95"] == 0.19 and s["median"] == 0.10
    assert not robustness.meets_targets(s)["no divergence"]
