"""The paper's closed loop, MotherSubmarine -> UuvController -> UuvPlant, through fmpy.

The master is examples/uuv_loop.py (algorithm in docs/closed-loop.md), the scenarios are
examples/scenarios.json: 300 s at a communication step of 0.01 s, each run about 2 s.
Bounds picked from measured runs say where they come from; "measured" means the UuvController
build with GUID {d128944b-99e2-9172-45f2-82cfa7ceda8f} (docs/results.md has the full table).
"""

import functools
import pathlib
import sys

import numpy as np
import pytest

from conftest import fmu_file

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "examples"))
import uuv_loop  # noqa: E402

TRANSIENT = 50.0  # s: the start (virtual point at rest, 20 m initial error) is over by then
WINDOW = (100.0, 300.0)  # s: the RMS window of docs/results.md


@pytest.fixture(scope="module")
def loop(dist_dir):
    """run(name) -> the recorded signals of that scenario, each scenario simulated once."""
    for name in ("MotherSubmarine", "UuvPlant", "UuvController"):
        fmu_file(dist_dir, name)
    scenarios = uuv_loop.load_scenarios()

    @functools.lru_cache(maxsize=None)
    def run(name):
        return uuv_loop.run(scenarios[name], dist_dir)

    return run


def after(res, t0, *signals):
    keep = res["time"] >= t0
    return [s[keep] for s in signals]


def rms_in_window(res, d):
    t = res["time"]
    w = (t >= WINDOW[0]) & (t <= WINDOW[1])
    return float(np.sqrt(np.mean(d[w] ** 2)))


def test_grid_and_no_step_of_lag(loop, dist_dir):
    res = loop("smoke")
    k = np.arange(len(res["time"]))
    assert len(k) == 3001
    np.testing.assert_array_equal(res["time"], k * 0.01)  # t_k = k h, not accumulated
    # Row k's errors are computed from row k's vehicle state and row k's guidance state: a
    # controller fed the previous row's state would be off by about u h = 2 cm here.
    c, s = np.cos(res["psi"]), np.sin(res["psi"])
    dx, dy = res["x"] - res["x_v"], res["y"] - res["y_v"]
    np.testing.assert_allclose(res["x_e"], c * dx + s * dy, atol=1e-9)
    np.testing.assert_allclose(res["y_e"], -s * dx + c * dy, atol=1e-9)
    np.testing.assert_allclose(res["u_e"], res["u"] - res["u_d"], atol=1e-9)
    np.testing.assert_allclose(res["r_e"], res["r"] - res["r_d"], atol=1e-9)
    # Row 0 is the controller's answer to the initial state (the guidance starts on the target).
    assert res["x_v"][0] == res["x_r"][0] and res["y_v"][0] == res["y_r"][0]
    assert res["x_e"][0] == pytest.approx(20.0)


def test_the_paper_scenario_does_not_blow_up(loop):
    res = loop("paper")
    for name, values in res.items():
        assert np.all(np.isfinite(values)), name
    # Measured peaks: |u| 2.8 m/s, |v| 1.0 m/s, |r| 0.9 rad/s, |tau_u| 1.1e3 N, |tau_r| 1.7e3 N.m
    # (all at the start); the bounds are about twice that, far below any blow-up.
    assert np.max(np.abs(res["u"])) < 6.0
    assert np.max(np.abs(res["v"])) < 2.0
    assert np.max(np.abs(res["r"])) < 2.0
    assert np.max(np.abs(res["tau_u"])) < 4000.0
    assert np.max(np.abs(res["tau_r"])) < 4000.0


def test_the_errors_stay_bounded_after_the_transient(loop):
    res = loop("paper")
    d_r, d_v, _ = uuv_loop.distances(res)
    d_r, d_v, y_e = after(res, TRANSIENT, d_r, d_v, res["y_e"])
    # Measured after 50 s: UUV-submarine <= 3.2 m, UUV-guidance <= 1.7 m, |y_e| <= 0.54 m (the
    # vehicle goes stern first at this step size). The Rust unit test of the same scenario with
    # plant and controller integrated jointly (bow first) has 6.1 m and 5.2 m over its last
    # 100 s (docs/paper-reconstruction.md, section 9). The bounds cover both with some margin:
    # they say "bounded", not "as accurate as measured".
    assert d_r.max() < 8.0
    assert d_v.max() < 7.0
    assert np.abs(y_e).max() < 2.0


def test_the_rbf_network_reduces_the_error(loop):
    with_rbf = rms_in_window(loop("paper"), uuv_loop.distances(loop("paper"))[0])
    without = rms_in_window(loop("rbf_off"), uuv_loop.distances(loop("rbf_off"))[0])
    # Measured: 1.93 m with the network, 3.31 m without (RMS of the UUV-submarine distance).
    assert with_rbf < without, f"RMS distance 100-300 s: {with_rbf:.3f} m with RBF, {without:.3f} m without"


def test_with_the_exact_model_only_the_guidance_lag_remains(loop):
    res = loop("exact_model_no_disturbance")
    d_r, d_v, d_g = uuv_loop.distances(res)
    # The guidance trails the submarine by up to 1.66 m (docs/paper-reconstruction.md, section 2:
    # about 0.6 s of the target's speed); measured 1.67 m.
    assert after(res, 20.0, d_g)[0].max() < 1.75
    # The UUV sits on the virtual point: the Rust unit test of this scenario (joint
    # integration) has |x_e|, |y_e| < 1.1e-3 m over its last 100 s. The co-simulation adds an
    # error of the order of the communication step; 0.1 m leaves room for it.
    dv_rms = rms_in_window(res, d_v)
    dv_max = after(res, 100.0, d_v)[0].max()
    assert dv_rms < 0.1 and dv_max < 0.2, (
        f"UUV-guidance distance over 100-300 s: RMS {dv_rms:.3f} m, max {dv_max:.3f} m "
        f"(stern first for {100 * np.mean(after(res, 20.0, res['u'])[0] < 0):.0f} % of the time after 20 s)")
    # So what remains of the distance to the submarine is the guidance's own lag.
    d_r_rms, d_g_rms = rms_in_window(res, d_r), rms_in_window(res, d_g)
    assert abs(d_r_rms - d_g_rms) < 0.1 * d_g_rms, (
        f"RMS 100-300 s: UUV-submarine {d_r_rms:.3f} m, guidance-submarine {d_g_rms:.3f} m")
