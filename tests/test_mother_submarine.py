"""MotherSubmarine through fmpy: the analytic trajectory of eq. (41), parameters, instances."""

import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Error

from conftest import fmu_file, logging_callbacks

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

    def __init__(self, path, tmp, name, params=None, start=0.0, integers=None):
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        unzipdir = extract(path, unzipdir=str(tmp / name))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.callbacks, self.log = logging_callbacks()
        self.fmu.instantiate(callbacks=self.callbacks)
        self.fmu.setupExperiment(startTime=start)
        for k, v in (params or {}).items():
            self.fmu.setReal([self.vr[k]], [v])
        for k, v in (integers or {}).items():
            self.fmu.setInteger([self.vr[k]], [v])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.t = start

    def fixes(self):
        """x_fix, y_fix, t_fix and the Integer n_fix."""
        return (*self.get("x_fix", "y_fix", "t_fix"), self.fmu.getInteger([self.vr["n_fix"]])[0])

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
    with pytest.raises(FMICallException) as refused:
        s.fmu.setReal([s.vr["A_x"]], [float("nan")])
    assert refused.value.status == fmi2Error
    assert s.log[-1][:2] == (fmi2Error, "logStatusError") and "A_x = NaN refused: not a finite number" in s.log[-1][2], s.log[-1]
    with pytest.raises(FMICallException) as refused:
        s.fmu.setReal([s.vr["h_max"]], [0.5])  # fixed after initialisation
    assert refused.value.status == fmi2Error and "h_max" in s.log[-1][2] and "cannot be set" in s.log[-1][2], s.log[-1]
    with pytest.raises(FMICallException) as refused:
        s.fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=1.0)  # wrong time
    assert refused.value.status == fmi2Error and "does not match the FMU's time" in s.log[-1][2], s.log[-1]
    assert s.get("x", "y", "psi") == before
    s.step(1.0)
    x, y, _, _, _ = analytic(np.array([2.0]))
    assert s.get("x", "y") == pytest.approx([x[0], y[0]], abs=1e-12)
    s.close()


# ---------------------------------------------------------------------------------------------
# Acoustic fixes: x_fix, y_fix, t_fix, n_fix (docs/mother-submarine.md)


def newest_fix_index(t, period=1.0, latency=0.5):
    """The index of the newest fix delivered by time t (-1 before the first), from the schedule."""
    return np.floor((np.asarray(t) - latency) / period + 1e-9).astype(int)


def test_fixes_arrive_on_schedule_with_the_stated_noise(fmu):
    res = simulate_fmu(fmu, stop_time=300.0, output_interval=0.01)
    t = res["time"]
    k = newest_fix_index(t)
    assert np.array_equal(res["n_fix"], np.maximum(k + 1, 0))
    assert np.array_equal(res["t_fix"], np.where(k >= 0, k * 1.0, -1.0))
    assert np.all(res["x_fix"][k < 0] == 0.0)
    # Age of the fix in hand: between the latency and latency + period.
    age = (t - res["t_fix"])[k >= 0]
    assert age.min() >= 0.5 - 1e-9 and age.max() < 1.5
    # The error of each distinct fix against eq. (41) at its measurement time.
    first = np.unique(res["n_fix"][k >= 0], return_index=True)[1]
    idx = np.flatnonzero(k >= 0)[first]
    t_k = res["t_fix"][idx]
    x, y, _, _, _ = analytic(t_k)
    ex, ey = res["x_fix"][idx] - x, res["y_fix"][idx] - y
    n = len(t_k)
    print(f"{n} fixes: error mean {ex.mean():.3f} {ey.mean():.3f} m, std {ex.std():.3f} {ey.std():.3f} m "
          f"(sigma 0.5), correlation {np.corrcoef(ex, ey)[0, 1]:.3f}")
    assert n == 300
    # Five standard errors: 0.5/sqrt(300) = 0.029 for a mean, 0.5/sqrt(600) = 0.020 for a std.
    assert abs(ex.mean()) < 0.15 and abs(ey.mean()) < 0.15
    assert abs(ex.std() - 0.5) < 0.1 and abs(ey.std() - 0.5) < 0.1
    assert abs(np.corrcoef(ex, ey)[0, 1]) < 5 / np.sqrt(n)
    # The true outputs are untouched by the fixes.
    x, y, _, _, _ = analytic(t)
    assert np.max(np.abs(res["x"] - x)) < 1e-9 and np.max(np.abs(res["y"] - y)) < 1e-9


def test_fix_seed_and_n_fix_are_integers_end_to_end(fmu, tmp_path):
    md = read_model_description(fmu)
    types = {v.name: v.type for v in md.modelVariables}
    assert types["fix_seed"] == "Integer" and types["n_fix"] == "Integer"
    a = Slave(fmu, tmp_path, "seed1", integers={"fix_seed": 1})
    b = Slave(fmu, tmp_path, "seed7", integers={"fix_seed": 7})
    assert a.fmu.getInteger([a.vr["fix_seed"]]) == [1] and b.fmu.getInteger([b.vr["fix_seed"]]) == [7]
    for _ in range(100):
        a.step(0.1)
        b.step(0.1)
    fa, fb = a.fixes(), b.fixes()
    assert fa[2:] == fb[2:] == (9.0, 10)  # same schedule: fix 9 (measured at 9 s) is the 10th
    assert fa[0] != fb[0] and fa[1] != fb[1]  # another seed, another noise
    a.close()
    b.close()


def test_fixes_do_not_depend_on_the_step_nor_on_a_restored_state(fmu, tmp_path):
    params = {"fix_period": 0.3, "fix_latency": 0.45, "fix_dropout": 0.25, "fix_sigma": 2.0}
    fine = Slave(fmu, tmp_path, "fine", params, integers={"fix_seed": -3})
    coarse = Slave(fmu, tmp_path, "coarse", params, integers={"fix_seed": -3})
    for _ in range(3000):
        fine.step(0.01)
    for _ in range(12):
        coarse.step(2.5)
    assert fine.fixes() == coarse.fixes()
    assert fine.fixes()[3] > 50
    state = fine.fmu.getFMUstate()
    t_saved = fine.t
    for _ in range(500):
        fine.step(0.01)
    after = fine.fixes()
    fine.fmu.setFMUstate(state)
    fine.t = t_saved
    assert fine.fixes() != after
    fine.step(5.0)
    assert fine.fixes() == after
    fine.fmu.freeFMUstate(state)
    fine.close()
    coarse.close()


def test_dropout_loses_fixes(fmu):
    res = simulate_fmu(fmu, stop_time=300.5, output_interval=0.5, start_values={"fix_dropout": 0.4})
    n = int(res["n_fix"][-1])
    # 301 fixes made by 300.5 s, each kept with probability 0.6: 180.6 expected, sd 8.5.
    assert 180.6 - 5 * 8.5 < n < 180.6 + 5 * 8.5, n
    t_fix = res["t_fix"][res["n_fix"] > 0]
    assert np.all(t_fix == np.round(t_fix)) and np.all(np.diff(t_fix) >= 0)
    assert np.max(np.diff(np.unique(t_fix))) > 1.0  # some fix was lost
    none = simulate_fmu(fmu, stop_time=10.0, output_interval=0.5, start_values={"fix_dropout": 1.0})
    assert np.all(none["n_fix"] == 0) and np.all(none["t_fix"] == -1.0)


@pytest.mark.parametrize("name, value", [("fix_period", 0.0), ("fix_sigma", -0.1), ("fix_latency", -1.0),
                                         ("fix_dropout", 1.5)])
def test_fix_parameters_out_of_range_are_refused(fmu, tmp_path, name, value):
    md = read_model_description(fmu)
    unzipdir = extract(fmu, unzipdir=str(tmp_path / f"raw_{name}"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="MotherSubmarine", instanceName="r")
    slave.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with pytest.raises(FMICallException) as refused:
        slave.setReal([vr[name]], [value])
    assert refused.value.status == fmi2Error
    slave.freeInstance()


OUTPUTS = ("x", "y", "psi", "U", "r", "x_fix", "y_fix", "t_fix")


def test_steps_not_read_are_worked_out_at_the_read_bit_for_bit(fmu, tmp_path):
    # A step leaves its work to the first read after it: reading after every step or after
    # every 250th, or through a serialised state taken between reads, gives the same bits.
    params = {"fix_dropout": 0.2, "fix_latency": 0.7}
    every = Slave(fmu, tmp_path, "every", params)
    sparse = Slave(fmu, tmp_path, "sparse", params)
    moved = None
    for n in range(1, 3001):
        every.step(0.01)
        read = every.get(*OUTPUTS)
        sparse.step(0.01)
        if moved is not None:
            moved.step(0.01)
        if n == 1234:
            # Serialised with 234 steps not worked out; another instance takes it up.
            moved = Slave(fmu, tmp_path, "moved", params)
            taken = sparse.fmu.getFMUstate()
            moved.fmu.setFMUstate(moved.fmu.deSerializeFMUstate(sparse.fmu.serializeFMUstate(taken)))
            sparse.fmu.freeFMUstate(taken)
            moved.t = sparse.t
        if n % 250 == 0:
            assert np.array_equal(np.array(sparse.get(*OUTPUTS)), np.array(read)), f"t = {n * 0.01}"
    assert np.array_equal(np.array(moved.get(*OUTPUTS)), np.array(read))
    assert every.fixes() == sparse.fixes() == moved.fixes()
    for s in (every, sparse, moved):
        s.close()


def test_a_parameter_set_between_steps_takes_effect_from_there(fmu, tmp_path):
    # The steps before the set are those of the old amplitude, whether read or not.
    s = Slave(fmu, tmp_path, "set")
    for _ in range(10):
        s.step(0.1)
    s.fmu.setReal([s.vr["A_x"]], [10.0])
    assert s.get("x")[0] == pytest.approx(analytic(np.array([1.0]))[0][0], abs=1e-12)
    s.step(0.1)
    assert s.get("x")[0] == pytest.approx(analytic(np.array([1.1]), a_x=10.0)[0][0], abs=1e-12)
    s.close()
