"""UuvPlant.fmu driven from fmpy, against an independent Python model of eq. (1)-(2), (42)-(43).

The reference is written out from eq. (2) as printed in the paper (not from the Rust code), with
the inputs held over each communication interval and each interval integrated by scipy's
solve_ivp on its own.
"""

import math
import pathlib
import shutil
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Discard, fmi2Error, fmi2LastSuccessfulTime
from scipy.integrate import solve_ivp

from conftest import fmu_file

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "examples"))
import uuv_loop  # noqa: E402

# Table 1 with the added masses in the SNAME convention (see docs/uuv-plant.md).
TABLE_1 = dict(m=185.0, I_z=50.0, X_udot=-30.0, Y_vdot=-80.0, N_rdot=-30.0,
               X_u=70.0, X_uu=100.0, Y_v=100.0, Y_vv=200.0, N_r=50.0, N_rr=100.0)
PAPER_START = [20.0, 0.0, 0.0, 0.1, 0.1, 0.1]  # x, y, psi, u, v, r

STATE = ["x", "y", "psi", "u", "v", "r"]
TAU_D = ["tau_d1", "tau_d2", "tau_d3"]


def f_c(t):
    """Eq. (42), earth frame."""
    return np.array([
        10.0 + 1.8 * math.sin(0.07 * t) + 1.2 * math.sin(0.05 * t) + 1.2 * math.sin(0.09 * t),
        5.0 + 0.4 * math.sin(0.01 * t) + 0.2 * math.cos(0.06 * t),
        0.0,
    ])


def tau_d(t, psi, fc_gain, f_earth):
    """Eq. (43): J^T(psi) applied to the earth-frame disturbance."""
    fx, fy, mz = fc_gain * f_c(t) + np.asarray(f_earth)
    c, s = math.cos(psi), math.sin(psi)
    return np.array([c * fx + s * fy, -s * fx + c * fy, mz])


def cross_flow(k, length, v, r):
    """MSS crossFlowDrag.m: 21 strips at x = -L/2 ... L/2, each L/20 wide, meeting the flow
    v + x r across them; returns the sway force and the yaw moment."""
    x = np.linspace(-length / 2, length / 2, 21)
    w = v + x * r
    drag = -k * np.abs(w) * w * (length / 20)
    return float(drag.sum()), float((x * drag).sum())


def reference_rhs(scale, tau_u, tau_r, fc_gain, f_earth, hull=TABLE_1, k_CA=1.0, Y_taur=0.0, CF_k=0.0, CF_L=0.0):
    """Eq. (2), with C(nu) = C_RB(nu) + k_CA C_A(nu) (the paper: k_CA = 1, so the Coriolis
    masses are m11, m22), a sway force Y_taur tau_r beside the yaw moment and the cross-flow
    drag of a hull CF_L long (the paper: neither)."""
    p = {k: scale * v for k, v in hull.items()}
    cf_k = scale * CF_k
    m11, m22, m33 = p["m"] - p["X_udot"], p["m"] - p["Y_vdot"], p["I_z"] - p["N_rdot"]
    c11, c22 = p["m"] - k_CA * p["X_udot"], p["m"] - k_CA * p["Y_vdot"]

    def rhs(t, s):
        x, y, psi, u, v, r = s
        d11 = p["X_u"] + p["X_uu"] * abs(u)
        d22 = p["Y_v"] + p["Y_vv"] * abs(v)
        d33 = p["N_r"] + p["N_rr"] * abs(r)
        td1, td2, td3 = tau_d(t, psi, fc_gain, f_earth)
        y_cf, n_cf = cross_flow(cf_k, CF_L, v, r) if cf_k else (0.0, 0.0)
        return [
            math.cos(psi) * u - math.sin(psi) * v,
            math.sin(psi) * u + math.cos(psi) * v,
            r,
            c22 / m11 * v * r - d11 / m11 * u + tau_u / m11 + td1 / m11,
            -c11 / m22 * u * r - d22 / m22 * v + (Y_taur * tau_r + y_cf) / m22 + td2 / m22,
            (c11 - c22) / m33 * u * v - d33 / m33 * r + (tau_r + n_cf) / m33 + td3 / m33,
        ]

    return rhs


class Plant:
    """One UuvPlant instance, stepped by hand."""

    def __init__(self, fmu_path, unzipdir, name="plant", **parameters):
        self.md = read_model_description(fmu_path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for key, value in parameters.items():
            if isinstance(value, bool):
                self.fmu.setBoolean([self.vr[key]], [value])
            else:
                self.set(**{key: value})
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def set(self, **values):
        self.fmu.setReal([self.vr[k] for k in values], list(values.values()))

    def get(self, names):
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture(scope="module")
def fmu(dist_dir, tmp_path_factory):
    path = fmu_file(dist_dir, "UuvPlant")
    unzipdir = extract(str(path), unzipdir=str(tmp_path_factory.mktemp("UuvPlant")))
    yield str(path), unzipdir
    shutil.rmtree(unzipdir, ignore_errors=True)


def manoeuvre(t):
    """Time-varying inputs, sampled at the start of each communication step."""
    return dict(
        tau_u=400.0 + 300.0 * math.sin(0.1 * t),
        tau_r=60.0 * math.sin(0.2 * t),
        F_x=5.0 * math.cos(0.3 * t),
        F_y=-3.0,
        M_z=2.0 * math.sin(0.05 * t),
    )


def test_model_description_defaults_are_table_1_and_the_paper_start(fmu):
    md = read_model_description(fmu[0])
    start = {v.name: v.start for v in md.modelVariables}
    for name, value in TABLE_1.items():
        assert float(start[name]) == value, name
    assert [float(start[n + "0"]) for n in STATE] == PAPER_START
    outputs = [u for u in md.outputs]
    assert all(u.dependencies == [] for u in outputs), "no output has direct feed-through"


def against_solve_ivp(plant, inputs_at, h, n, scale=1.0, fc_gain=1.0, **hull):
    """Steps `plant` n times by h with inputs_at(t) and, beside it, solve_ivp on each interval;
    returns the largest difference of every output and the reference's states."""
    s = np.array(PAPER_START)
    worst = dict.fromkeys(STATE + TAU_D, 0.0)
    states = []
    for k in range(n):
        t = k * h
        inputs = inputs_at(t)
        plant.set(**inputs)
        plant.step(h)
        f_earth = [inputs["F_x"], inputs["F_y"], inputs["M_z"]]
        rhs = reference_rhs(scale, inputs["tau_u"], inputs["tau_r"], fc_gain, f_earth, **hull)
        sol = solve_ivp(rhs, (t, t + h), s, method="DOP853", rtol=1e-10, atol=1e-12)
        assert sol.success, sol.message
        s = sol.y[:, -1]
        states.append(s)
        got = plant.get(STATE + TAU_D)
        want = np.concatenate([s, tau_d(t + h, s[2], fc_gain, f_earth)])
        for name, g, w in zip(STATE + TAU_D, got, want):
            worst[name] = max(worst[name], abs(g - w))
    plant.close()
    return worst, np.array(states)


def test_fmu_matches_solve_ivp_through_a_manoeuvre(fmu):
    scale = 1.1
    worst, states = against_solve_ivp(Plant(*fmu, scale=scale), manoeuvre, 0.1, 1000, scale=scale)
    s = states[-1]
    print("max |FMU - solve_ivp| over 100 s:", {k: f"{v:.1e}" for k, v in worst.items()})
    assert max(worst["x"], worst["y"]) < 1e-6
    assert max(worst[n] for n in ["psi", "u", "v", "r"]) < 1e-6
    assert max(worst[n] for n in TAU_D) < 1e-6
    # The manoeuvre really manoeuvres: the vehicle has turned and moved.
    assert abs(s[2]) > 1.0 and math.hypot(s[0] - 20.0, s[1]) > 5.0


@pytest.mark.parametrize("h_max", [None, 0.01], ids=["default_h_max", "h_max_0.01"])
def test_result_does_not_depend_on_the_communication_step(fmu, h_max):
    # With the default h_max = 0.001 s both runs take the same internal steps; with 0.01 s
    # the 0.1 s run takes 10 internal steps per communication step, the other one.
    inputs = dict(tau_u=600.0, tau_r=40.0, F_x=2.0, F_y=-1.0, M_z=0.5)
    parameters = {} if h_max is None else dict(h_max=h_max)
    ends = []
    for h, n in [(0.1, 1000), (0.001, 100_000)]:
        plant = Plant(*fmu, name=f"h{h}", **parameters)
        plant.set(**inputs)
        for _ in range(n):
            plant.step(h)
        ends.append(plant.get(["x", "y"]))
        plant.close()
    gap = float(np.hypot(*(ends[0] - ends[1])))
    print(f"h_max {h_max or 'default'}: comm step 0.1 s vs 0.001 s over 100 s: {gap:.1e} m")
    assert gap < 1e-6


def test_nan_input_is_refused_and_the_instance_keeps_working(fmu):
    plant = Plant(*fmu)
    plant.set(tau_u=500.0)
    plant.step(0.1)
    with pytest.raises(FMICallException) as refused:
        plant.set(tau_u=float("nan"))
    assert refused.value.status == fmi2Error
    assert plant.get(["tau_u"])[0] == 500.0
    for _ in range(10):
        plant.step(0.1)
    out = plant.get(STATE + TAU_D)
    assert np.all(np.isfinite(out)) and out[3] > 0.1
    plant.close()


def test_fmu_state_round_trip_repeats_the_steps(fmu):
    plant = Plant(*fmu)
    for k in range(20):
        plant.set(**manoeuvre(k * 0.1))
        plant.step(0.1)
    saved = plant.fmu.serializeFMUstate(plant.fmu.getFMUstate())
    t_saved = plant.t
    for k in range(20, 40):
        plant.set(**manoeuvre(k * 0.1))
        plant.step(0.1)
    first = plant.get(STATE + TAU_D)
    plant.fmu.setFMUstate(plant.fmu.deSerializeFMUstate(saved))
    plant.t = t_saved
    for k in range(20, 40):
        plant.set(**manoeuvre(k * 0.1))
        plant.step(0.1)
    assert np.array_equal(plant.get(STATE + TAU_D), first)
    plant.close()


def test_default_internal_step_is_within_1e_9_m_of_a_tight_reference(fmu):
    # The paper's plant (every parameter 10 % up), disturbance on, for 300 s; the reference is
    # solve_ivp at rtol 1e-13, so the gap is the FMU's own integration error.
    h, n, scale = 0.1, 3000, 1.1
    plant = Plant(*fmu, scale=scale)
    s = np.array(PAPER_START)
    worst = 0.0
    for k in range(n):
        t = k * h
        inputs = dict(tau_u=400.0 + 300.0 * math.sin(0.1 * t), tau_r=60.0 * math.sin(0.2 * t))
        plant.set(**inputs)
        plant.step(h)
        rhs = reference_rhs(scale, inputs["tau_u"], inputs["tau_r"], 1.0, [0.0, 0.0, 0.0])
        s = solve_ivp(rhs, (t, t + h), s, method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
        worst = max(worst, float(np.hypot(*(plant.get(["x", "y"]) - s[:2]))))
    plant.close()
    print(f"default h_max, 300 s, max position error vs solve_ivp(rtol 1e-13): {worst:.1e} m")
    assert worst < 1e-9


def test_a_blow_up_is_a_discard_with_finite_outputs_and_can_be_rolled_back(fmu):
    # RK4 on 1 s internal steps is far outside its stability region at the paper's largest
    # thrust: the state diverges and the step must end with fmi2Discard, never with NaN.
    plant = Plant(*fmu, h_max=1.0)
    before = plant.fmu.getFMUstate()
    plant.set(tau_u=8000.0)
    with pytest.raises(FMICallException) as discarded:
        plant.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=40.0)
    assert discarded.value.status == fmi2Discard
    last_good = plant.fmu.getRealStatus(fmi2LastSuccessfulTime)
    assert 0.0 <= last_good < 40.0
    assert np.all(np.isfinite(plant.get(STATE + TAU_D)))
    plant.fmu.setFMUstate(before)
    plant.set(tau_u=500.0)
    plant.step(1.0)
    assert np.all(np.isfinite(plant.get(STATE))) and plant.get(["u"])[0] > 0.1
    plant.fmu.freeFMUstate(before)
    plant.close()


# ---------------------------------------------------------------------------------------------
# The second hull: Fossen's REMUS 100 (MSS remus100.m), as the scenario "remus100" sets it


def remus100_plant():
    """The plant overrides of examples/scenarios.json's remus100: the Table 1 names, the rest."""
    plant = dict(uuv_loop.load_scenarios()["remus100"].plant)
    hull = {k: plant.pop(k) for k in TABLE_1}
    return hull, plant


def test_remus100_scenario_is_fossens_hull_and_the_paper_start():
    hull, rest = remus100_plant()
    # Recomputed from remus100.m's figures in src/hull.rs (remus100_figures_give_these_coefficients).
    assert hull == dict(m=31.0, I_z=4.024, X_udot=-0.8389, Y_vdot=-29.44, N_rdot=-3.426,
                        X_u=0.0, X_uu=6.109, Y_v=0.0, Y_vv=0.0, N_r=7.45, N_rr=0.0)
    assert (rest["k_CA"], rest["Y_taur"], rest["CF_k"], rest["CF_L"]) == (0.0, -1.25, 116.74, 1.6)
    assert (rest["scale"], rest["fc_on"]) == (1.0, True)
    # The cross-flow strips give the quadratic sway and yaw drag of MSS: 196.1 kg/m, 28.93 kg m2.
    assert -cross_flow(116.74, 1.6, 0.5, 0.0)[0] / 0.25 == pytest.approx(196.1, rel=1e-3)
    assert -cross_flow(116.74, 1.6, 0.0, 0.5)[1] / 0.25 == pytest.approx(28.93, rel=1e-3)
    assert [rest[n + "0"] for n in STATE] == PAPER_START
    # The disturbance is scaled by the surge-mass ratio (docs/uuv-plant.md).
    m11 = hull["m"] - hull["X_udot"]
    assert rest["fc_gain"] == pytest.approx(m11 / 215.0, abs=0.005)


def test_paper_defaults_of_the_new_parameters(fmu):
    md = read_model_description(fmu[0])
    start = {v.name: float(v.start) for v in md.modelVariables if v.type == "Real" and v.start is not None}
    assert (start["k_CA"], start["Y_taur"], start["CF_k"], start["CF_L"]) == (1.0, 0.0, 0.0, 0.0)
    # Setting them to their defaults changes nothing, to the bit.
    runs = []
    for extra in ({}, dict(k_CA=1.0, Y_taur=0.0, CF_k=0.0, CF_L=0.0)):
        plant = Plant(*fmu, name=f"defaults{len(runs)}", scale=1.1, **extra)
        for k in range(300):
            plant.set(**manoeuvre(k * 0.1))
            plant.step(0.1)
        runs.append(plant.get(STATE + TAU_D))
        plant.close()
    assert np.array_equal(runs[0], runs[1])


def remus_manoeuvre(t):
    """Inputs sized for a 31 kg vehicle: 10-30 N of thrust, +-2 N.m of yaw moment."""
    return dict(tau_u=20.0 + 10.0 * math.sin(0.1 * t), tau_r=2.0 * math.sin(0.2 * t),
                F_x=0.5 * math.cos(0.3 * t), F_y=-0.3, M_z=0.1 * math.sin(0.05 * t))


def test_remus100_matches_solve_ivp_through_a_manoeuvre(fmu):
    hull, rest = remus100_plant()
    plant = Plant(*fmu, name="remus", **hull, **rest)
    extra = {k: rest[k] for k in ["k_CA", "Y_taur", "CF_k", "CF_L"]}
    worst, states = against_solve_ivp(plant, remus_manoeuvre, 0.1, 1000, fc_gain=rest["fc_gain"], hull=hull, **extra)
    print("REMUS 100, max |FMU - solve_ivp| over 100 s:", {k: f"{v:.1e}" for k, v in worst.items()})
    assert max(worst.values()) < 1e-6
    # It manoeuvres: the heading swings over more than a radian, the vehicle covers ground.
    psi, s = states[:, 2], states[-1]
    assert psi.max() - psi.min() > 1.0 and math.hypot(s[0] - 20.0, s[1]) > 50.0


def test_remus100_terminal_speed_and_steady_turn(fmu):
    hull, rest = remus100_plant()
    # From rest in sway and yaw: with no linear damping (X_u = Y_v = 0) a sway speed would decay
    # only as 1/t under the quadratic drag alone.
    rest = dict(rest, fc_on=False, v0=0.0, r0=0.0)
    # 38.2 N is the quadratic drag at 2.5 m/s, REMUS 100's top speed (X_u = 0).
    plant = Plant(*fmu, name="remus_straight", **hull, **rest)
    plant.set(tau_u=hull["X_uu"] * 2.5**2)
    for _ in range(400):
        plant.step(1.0)
    u, v, r = plant.get(["u", "v", "r"])
    plant.close()
    assert abs(u - 2.5) < 1e-6 and abs(v) < 1e-6 and abs(r) < 1e-6
    # A steady turn, where (k_CA = 0, X_u = Y_v = 0) surge, sway and yaw balance, written out:
    # m v r - X_u|u| |u| u + tau_u = 0, -m u r + Y_cf + Y_taur tau_r = 0, -N_r r + N_cf + tau_r = 0.
    tau_u, tau_r = 20.0, 2.0
    plant = Plant(*fmu, name="remus_turn", **hull, **rest)
    plant.set(tau_u=tau_u, tau_r=tau_r)
    for _ in range(300):
        plant.step(1.0)
    u, v, r = plant.get(["u", "v", "r"])
    plant.close()
    m = hull["m"]
    y_cf, n_cf = cross_flow(rest["CF_k"], rest["CF_L"], v, r)
    assert m * v * r - hull["X_uu"] * abs(u) * u + tau_u == pytest.approx(0.0, abs=1e-8)
    assert -m * u * r + y_cf + rest["Y_taur"] * tau_r == pytest.approx(0.0, abs=1e-8)
    assert -hull["N_r"] * r + n_cf + tau_r == pytest.approx(0.0, abs=1e-8)
    print(f"REMUS 100 steady turn: u {u:.4f} m/s, v {v:.4f} m/s, r {r:.4f} rad/s, radius {math.hypot(u, v) / r:.2f} m")
    assert 3 * 1.6 < math.hypot(u, v) / r < 50.0  # a few hull lengths to a few tens of metres
