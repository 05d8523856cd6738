"""The sensing grid (examples/sensing_grid.py): its cells, its loss criteria on made-up runs, the
reduced grid through a dask LocalCluster, and the runs where the follower used to lose the
submarine: a yaw departure at the rate-limited settings and the nominal link's turn rate. The
full grid (12,672 runs, docs/sensing.md) is not run here."""

import json
import subprocess
import sys

import pytest

from campaign import cosim, dist  # noqa: F401 (fixtures)
from conftest import REPO

sys.path.insert(0, str(REPO / "examples"))
import sensing_grid  # noqa: E402

robustness = sensing_grid.robustness


def test_the_full_grid_is_every_rate_noise_latency_and_loss_on_both_manoeuvres_and_both_settings():
    todo = sensing_grid.tasks(sensing_grid.grid(quick=False))
    cells = 4 * 4 * 4 * 3
    assert len(todo) == 2 * cells * 3 + 2 * cells * 3 * 10 == 12672
    one = next(t for t in todo if (t["case"], t["rate"], t["sigma"], t["latency"], t["loss"], t["seed"], t["manoeuvre_seed"])
               == ("segments_rate_limited", 0.2, 2.0, 1.0, 0.3, 2, 7))
    args = one["args"]
    assert args[args.index("--scenario") + 1] == "practical_manoeuvre_acoustic_rate_limited"
    sets = {args[i + 1] for i, a in enumerate(args) if a == "--set"}
    assert sets == {"target.fix_period=5.0", "target.fix_sigma=2.0", "target.fix_latency=1.0", "target.fix_dropout=0.3",
                    "target.fix_seed=2", "controller.fix_sigma=2.0", "target.manoeuvre_seed=7"}
    assert len(sensing_grid.tasks(sensing_grid.grid(quick=True))) == 48


def made_up(rms=0.6, estimate=0.5, spin=0.1, early=1.0, late=1.0, diverged=False):
    if diverged:
        return {"diverged": True, "t": 140.0, "reason": "distance above 50 m"}
    distance = [early] * 200 + [late] * 101
    return {"diverged": False, "rms": rms, "rms_distance": {"x_t,y_t": estimate}, "max_abs_after": {"r,200": spin, "r,30": spin},
            "envelope": {"distance": distance}, "max_tau_r_after_5": 50.0}


@pytest.mark.parametrize("result, spin_at, why", [
    (made_up(), 0.4, None),
    (made_up(diverged=True), 0.4, "diverged"),
    (made_up(spin=0.5), 0.4, "spins"),
    (made_up(spin=0.5), 0.9, None),
    (made_up(rms=5.5, estimate=4.0), 0.9, "rms"),
    (made_up(rms=1.6, estimate=0.5), 0.9, "ratio"),
    (made_up(early=1.0, late=3.5), 0.9, "grows"),
    (made_up(early=1.0, late=2.5), 0.9, None),  # twice the early maximum, but under 3 m
])
def test_the_loss_criteria(result, spin_at, why):
    assert sensing_grid.verdict(result, spin_at) == why


def test_a_degraded_cell_is_held_to_its_estimator_and_a_usable_one_to_no_loss():
    def run(rate, sigma, lost, rms=3.0, estimate=1.5):
        return {"rate": rate, "sigma": sigma, "lost": lost, "rms": rms, "rms_estimate": estimate}
    assert not sensing_grid.holds(run(1.0, 1.0, "ratio"))
    assert sensing_grid.holds(run(0.2, 1.0, "ratio", rms=3.0, estimate=1.5))  # 2 x its estimator: degraded, held
    assert not sensing_grid.holds(run(0.2, 1.0, "ratio", rms=4.0, estimate=1.5))
    assert not sensing_grid.holds(run(1.0, 2.0, "spins"))


def test_the_reduced_grid_through_a_local_cluster(cosim, dist, tmp_path):
    client = robustness.start_client(None, n_workers=2)
    try:
        runs = sensing_grid.run_grid(client, cosim, dist, sensing_grid.grid(quick=True), progress=False)
    finally:
        robustness.stop_client(client)
    assert len(runs) == 48
    # The usable link: nothing diverges or spins in any case; with the defaults the follower keeps
    # the submarine in every run.
    assert not [r for r in runs if r["lost"] in ("diverged", "spins")]
    defaults = [r for r in runs if r["case"] in ("figure", "segments")]
    assert [r for r in defaults if r["lost"]] == []
    table = sensing_grid.table(runs)
    assert table.count("\n") == 1 + len(sensing_grid.CASES)
    line = sensing_grid.summary_line(runs, 1.0, "2 workers")
    assert line.startswith("sensing grid: 48 runs, ")
    assert sensing_grid.plot(runs, tmp_path).stat().st_size > 0


def metrics(cosim, dist, *args):
    out = subprocess.run([str(cosim), "--dist", str(dist), "--quiet", "--metrics", "--diverge-at", "50",
                          "--rms-distance", "x_t,y_t", "--max-abs-after", "r,30", *args], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_the_rate_limited_follower_no_longer_departs_in_yaw(cosim, dist):
    """2 s between fixes of 1 m, 0.5 s late, on the segments with tau_r_max 100 N.m: the follower
    fell behind, surged to 5 m/s, and the sway-yaw moment (m22 - m11) u v outgrew tau_r_max (15.0 m
    RMS, |r| 1.19 rad/s against r_d +0.14). The yaw authority bounds the speed and the turn it asks
    for. With the bounds and the pursuit weight off (the law as it was) the departure is back."""
    sets = ["--scenario", "practical_manoeuvre_acoustic_rate_limited", "--set", "target.fix_period=2.0", "--set", "target.fix_sigma=1.0",
            "--set", "target.fix_latency=0.5", "--set", "target.fix_seed=4", "--set", "controller.fix_sigma=1.0"]
    m = metrics(cosim, dist, *sets)
    assert not m["diverged"]
    assert m["max_abs_after"]["r,30"] < 0.25 and m["max_distance"] < 25.0
    assert m["rms"] < 2.5 * m["rms_distance"]["x_t,y_t"], m["rms"]
    off = metrics(cosim, dist, *sets, "--set", "controller.yaw_margin=1e9", "--set", "controller.u_catch=1e9",
                  "--set", "controller.sigma_pursuit=1e9")
    assert off["max_abs_after"]["r,30"] > 1.0 and off["rms"] > 10.0


def test_the_yaw_authority_alone_keeps_a_usable_link_from_spinning(cosim, dist):
    """1 Hz fixes of 1 m, 2 s late, 10 % lost, on the segments rate-limited: with the pursuit
    weight but the yaw authority off the yaw departs (|r| 0.9 rad/s, 3.2 x the estimator); with it,
    |r| stays at the bound and the follower within 2 x its estimator."""
    sets = ["--scenario", "practical_manoeuvre_acoustic_rate_limited", "--set", "target.fix_period=1.0", "--set", "target.fix_sigma=1.0",
            "--set", "target.fix_latency=2.0", "--set", "target.fix_dropout=0.1", "--set", "target.fix_seed=2",
            "--set", "controller.fix_sigma=1.0"]
    m = metrics(cosim, dist, *sets)
    assert m["max_abs_after"]["r,30"] < 0.2 and m["rms"] < 2.2 * m["rms_distance"]["x_t,y_t"], (m["rms"], m["max_abs_after"])
    off = metrics(cosim, dist, *sets, "--set", "controller.yaw_margin=1e9", "--set", "controller.u_catch=1e9")
    assert off["max_abs_after"]["r,30"] > 0.6 and off["rms"] > 3.0 * off["rms_distance"]["x_t,y_t"]


def test_the_pursuit_weight_brings_the_nominal_link_closer(cosim, dist):
    """At the scenarios' link (1 Hz, 0.5 m, 0.5 s, seed 1) the defaults follow the figure at 0.572 m;
    with the weight off (sigma_pursuit large: the integral, the heading gain and the sideslip
    compensation at full strength on the fixes' noise) 0.599 m."""
    m = metrics(cosim, dist, "--scenario", "practical_acoustic")
    off = metrics(cosim, dist, "--scenario", "practical_acoustic", "--set", "controller.sigma_pursuit=1e9")
    assert m["rms"] < 0.58 and off["rms"] > m["rms"] + 0.02, (m["rms"], off["rms"])
