"""The sensing map (examples/sensing.py) on a small scale: its grid, the Rust master's metrics
for it against the master's own CSV, and one seed of 40 s runs over the whole grid through a dask
LocalCluster. The full map (540 runs of 300 s, docs/sensing.md) is not run here.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from campaign import cosim, dist  # noqa: F401 (fixtures)
from conftest import REPO

sys.path.insert(0, str(REPO / "examples"))
import sensing  # noqa: E402

robustness = sensing.robustness


def test_the_grid_is_three_rates_noises_and_latencies_on_both_manoeuvres_and_both_laws():
    todo = sensing.tasks(sensing.SEEDS, None)
    assert len(todo) == 540 == 4 * 27 * 5
    assert {t["case"] for t in todo} == {"figure", "figure_rate_limited", "segments", "segments_rate_limited"}
    one = next(t for t in todo if (t["case"], t["rate"], t["sigma"], t["latency"], t["seed"]) == ("segments_rate_limited", 2.0, 0.25, 1.0, 3))
    args = one["args"]
    assert args[args.index("--scenario") + 1] == "practical_manoeuvre_acoustic_rate_limited"
    sets = {args[i + 1] for i, a in enumerate(args) if a == "--set"}
    assert {"target.fix_period=0.5", "target.fix_sigma=0.25", "target.fix_latency=1.0", "target.fix_seed=3",
            "target.fix_dropout=0.0", "controller.fix_sigma=0.25"} == sets
    assert {"--rms-distance", "--max-abs-after"} <= set(args)


def test_the_estimate_and_yaw_metrics_are_those_of_the_recorded_run(cosim, dist, tmp_path):
    csv = tmp_path / "run.csv"
    out = subprocess.run([str(cosim), "--dist", str(dist), "--quiet", "--scenario", "practical_acoustic", "--stop", "60",
                          "--metrics", "--rms-window", "20,60", "--rms-distance", "x_t,y_t", "--rms-distance", "x_ref,y_ref",
                          "--max-abs-after", "r,30", "--csv", str(csv)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    m = json.loads(out.stdout)
    data = np.genfromtxt(csv, delimiter=",", names=True)
    t = data["time"]
    w = (t >= 20.0) & (t <= 60.0)
    for x, y in (("x_t", "y_t"), ("x_ref", "y_ref")):
        e = np.hypot(data[x] - data["x_r"], data[y] - data["y_r"])
        assert m["rms_distance"][f"{x},{y}"] == pytest.approx(np.sqrt(np.mean(e[w] ** 2)), rel=1e-12)
    assert m["max_abs_after"]["r,30"] == np.abs(data["r"][t >= 30.0]).max()
    # A column the run does not record is an error, not a number.
    bad = subprocess.run([str(cosim), "--dist", str(dist), "--quiet", "--scenario", "practical", "--stop", "1", "--metrics",
                          "--rms-window", "0,1", "--rms-distance", "x_hat,y_hat"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "no column x_hat" in bad.stderr


def test_one_seed_of_short_runs_over_the_whole_grid(cosim, dist, tmp_path):
    client = robustness.start_client(None, n_workers=2)
    try:
        runs = sensing.run_map(client, cosim, dist, [1], stop=60.0, progress=False)
    finally:
        robustness.stop_client(client)
    assert len(runs) == 108 and not any(r["diverged"] for r in runs)
    agg = sensing.aggregate(runs)
    assert len(agg) == 108
    # Noisier fixes give a worse estimate.
    fig = {k[1:]: c for k, c in agg.items() if k[0] == "figure"}
    assert fig[(1.0, 1.0, 0.5)]["estimate_mean"] > fig[(1.0, 0.25, 0.5)]["estimate_mean"]
    table = sensing.table(agg, "figure")
    assert table.count("\n") == 2 + 27 - 1 and "(the scenario's)" in table
    line = sensing.summary_line(runs, agg, 1.0, "2 workers")
    assert line.startswith("sensing: 108 runs of the Rust master, 0 diverged")
    assert all(f"; {key}: follower RMS" in line for key, _, _ in sensing.CASES)
    paths = sensing.plot(agg, tmp_path)
    assert [p.name for p in paths] == [f"sensing_{key}.png" for key, _, _ in sensing.CASES]
    assert all(p.stat().st_size > 0 for p in paths)


def test_the_docs_hold_the_generated_map():
    text = sensing.DOC.read_text(encoding="utf-8")
    block = text[text.index(sensing.MARKERS[0]):text.index(sensing.MARKERS[1])]
    assert block.count("\n| ") == 4 * (1 + 27), "per case the table's header and its 27 cells"
    for key, _, _ in sensing.CASES:
        assert f"figures/sensing_{key}.png" in block
        assert (REPO / "docs" / "figures" / f"sensing_{key}.png").is_file()


def test_the_estimate_study_reproduces_the_documented_figures(dist):
    """`acoustic_study estimate` (the submarine, the estimator and the reference alone) gives the
    figures docs/uuv-controller.md quotes: the estimate 0.49 m and the reference 0.59 m RMS off the
    figure over 100-300 s, seeds 1-5 (4 and 5 losing fixes)."""
    subprocess.run(["cargo", "build", "-q", "--release", "--example", "acoustic_study"], cwd=REPO, check=True, timeout=1800)
    out = subprocess.run([str(REPO / "target" / "release" / "examples" / "acoustic_study"), "estimate", "--seeds", "1,2,3,4,5", "--lossy", "4,5"],
                         cwd=REPO, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    last = out.stdout.strip().splitlines()[-1]
    assert last.startswith("mean/worst: estimate "), last
    estimate, reference = (float(part.split()[-2].split("/")[0]) for part in last.removeprefix("mean/worst: ").split(", "))
    doc = (REPO / "docs" / "uuv-controller.md").read_text()
    assert f"{reference:.2f} m RMS off the\nfigure (the estimate {estimate:.2f} m" in doc, (estimate, reference)
