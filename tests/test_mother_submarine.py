"""MotherSubmarine through fmpy: the analytic trajectory of eq. (41), parameters, instances."""

import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

from conftest import fmu_file

A_X, W_X, A_Y, W_Y = 100.0, 0.02, 50.0, 0.04


def analytic(t, a_x=A_X, w_x=W_X, a_y=A_Y, w_y=W_Y, phi_x=0.0, phi_y=0.0, x_0=0.0, y_0=0.0):
    """Eq. (41) with offsets and phases, its course angle (unwrapped) and derivatives."""
    x = x_0 + a_x * np.sin(w_x * t + phi_x)
    y = y_0 + a_y * np.sin(w_y * t + phi_y)
    xd = a_x * w_x * np.cos(w_x * t + phi_x)
    yd = a_y * w_y * np.cos(w_y * t + phi_y)
    xdd = -a_x * w_x**2 * np.sin(w_x * t + phi_x)
    ydd = -a_y * w_y**2 * np.sin(w_y * t + phi_y)
    psi = np.unwrap(np.arctan2(yd, xd))
    speed = np.hypot(xd, yd)
    r = (xd * ydd - yd * xdd) / speed**2
    return x, y, psi, speed, r


@pytest.fixture
def fmu(dist_dir):
    return str(fmu_file(dist_dir, "MotherSubmarine"))


def test_simulate_fmu_matches_eq_41(fmu):
    res = simulate_fmu(fmu, stop_time=300.0, output_interval=0.01)
    t = res["time"]
    assert t[-1] == pytest.approx(300.0, abs=1e-9)
    x, y, psi, speed, r = analytic(t)
    for name, ref in [("x", x), ("y", y), ("psi", psi), ("U", speed), ("r", r)]:
        assert np.max(np.abs(res[name] - ref)) < 1e-9, name


def test_heading_is_continuous(fmu):
    # A circle run for several turns: the heading grows through +-pi without a jump.
    params = {"A_x": 20.0, "w_x": 0.5, "phi_x": np.pi / 2, "A_y": 20.0, "w_y": 0.5}
    res = simulate_fmu(fmu, stop_time=100.0, output_interval=0.1, start_values=params)
    psi = res["psi"]
    assert np.max(np.abs(np.diff(psi))) < 0.051
    assert psi[-1] - psi[0] == pytest.approx(50.0, abs=1e-6)  # 0.5 rad/s for 100 s


def test_parameters_set_before_initialisation_take_effect(fmu):
    params = {"A_x": 80.0, "w_x": 0.03, "phi_x": 0.3, "x_0": 5.0, "A_y": 40.0, "w_y": 0.05, "phi_y": -0.2, "y_0": -7.0}
    res = simulate_fmu(fmu, stop_time=100.0, output_interval=0.05, start_values=params)
    t = res["time"]
    x, y, psi, speed, r = analytic(t, **{k.replace("A_", "a_"): v for k, v in params.items()})
    assert np.max(np.abs(res["x"] - x)) < 1e-9
    assert np.max(np.abs(res["y"] - y)) < 1e-9
    assert np.max(np.abs(res["psi"] - psi)) < 1e-9


class Slave:
    """An FMU2Slave written out by hand: instantiate, set, initialise, step, read."""

    def __init__(self, path, tmp, name, params=None, start=0.0):
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        unzipdir = extract(path, unzipdir=str(tmp / name))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=start)
        for k, v in (params or {}).items():
            self.fmu.setReal([self.vr[k]], [v])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.t = start

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def test_hand_written_slave_loop(fmu, tmp_path):
    s = Slave(fmu, tmp_path, "loop")
    x0, y0, psi0, _, _ = analytic(np.array([0.0]))
    assert s.get("x", "y", "psi") == pytest.approx([x0[0], y0[0], psi0[0]], abs=1e-12)
    rows = []
    for n in range(1, 3001):
        s.fmu.doStep(currentCommunicationPoint=(n - 1) * 0.1, communicationStepSize=0.1)
        rows.append([n * 0.1, *s.get("x", "y", "psi")])
    s.close()
    rows = np.array(rows)
    x, y, psi, _, _ = analytic(rows[:, 0])
    assert np.max(np.abs(rows[:, 1] - x)) < 1e-9
    assert np.max(np.abs(rows[:, 2] - y)) < 1e-9
    assert np.max(np.abs(rows[:, 3] - psi)) < 1e-9


def test_two_instances_with_different_parameters_do_not_interfere(fmu, tmp_path):
    # Both instances load the same shared library: any global state would show here.
    a = Slave(fmu, tmp_path, "a")
    b = Slave(fmu, tmp_path, "b", params={"A_x": 10.0, "w_y": 0.1})
    for _ in range(1000):
        a.step(0.05)
        b.step(0.05)
        b.step(0.05)
    ta, tb = 50.0, 100.0
    xa, ya, _, _, _ = analytic(np.array([ta]))
    xb, yb, _, _, _ = analytic(np.array([tb]), a_x=10.0, w_y=0.1)
    assert a.get("x", "y") == pytest.approx([xa[0], ya[0]], abs=1e-9)
    assert b.get("x", "y") == pytest.approx([xb[0], yb[0]], abs=1e-9)
    a.close()
    b.close()


def test_a_refused_value_raises_and_loses_nothing(fmu, tmp_path):
    s = Slave(fmu, tmp_path, "refuse")
    s.step(1.0)
    before = s.get("x", "y", "psi")
    with pytest.raises(Exception):
        s.fmu.setReal([s.vr["A_x"]], [float("nan")])
    with pytest.raises(Exception):
        s.fmu.setReal([s.vr["h_max"]], [0.5])  # fixed after initialisation
    with pytest.raises(Exception):
        s.fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=1.0)  # wrong time
    assert s.get("x", "y", "psi") == before
    s.step(1.0)
    x, y, _, _, _ = analytic(np.array([2.0]))
    assert s.get("x", "y") == pytest.approx([x[0], y[0]], abs=1e-12)
    s.close()
