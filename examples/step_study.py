"""How the co-simulated closed loop depends on the communication step (docs/results.md).

1. The scenarios `paper` and `exact_model_no_disturbance` of examples/scenarios.json, re-run
   at communication steps of 10, 5, 2 and 1 ms (everything else unchanged).
   `paper_held` is `paper` with the target position held over each step (target_hold = 0).
2. The controller alone, open loop, with target_hold 0 and 1: the target of eq. (41) through MotherSubmarine, the vehicle
   held still at (30 m, 10 m, 0.3 rad) with nu = 0. The controller's analytic u_d' and r_d' are
   compared with the actual rate of change of its own u_d and r_d along the run (central
   differences of the recorded samples, 20-60 s). With a continuous input the two agree to
   O(h^2); the difference is what the zero-order hold of the inputs does to the rate estimates.

Prints both tables in Markdown. About a minute of wall time.

Usage: python examples/step_study.py [--dist DIR]
"""

import argparse
import dataclasses
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import uuv_loop  # noqa: E402

STEPS = [0.01, 0.005, 0.002, 0.001]


def closed_loop_table(dist):
    scenarios = uuv_loop.load_scenarios()
    lines = [
        "| scenario | step (s) | UUV-guidance RMS 100-300 s (m) | UUV-submarine RMS 100-300 s (m) "
        "| u < 0 after 20 s | std of r 100-300 s (rad/s) | \\|r_d\\| = r_max after 20 s | tau_u after 20 s (N) "
        "| tau_r after 20 s (N.m) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name in ("paper", "paper_held", "exact_model_no_disturbance"):
        for step in STEPS:
            res = uuv_loop.run(dataclasses.replace(scenarios[name], step=step), dist)
            m = uuv_loop.metrics(res)
            t = res["time"]
            late, win = t >= 20.0, (t >= 100.0) & (t <= 300.0)
            clamp = np.mean(np.abs(res["r_d"][late]) >= 0.5 - 1e-9)  # r_max: the default 0.5 rad/s
            lines.append(
                f"| {name} | {step:g} | {m['dv_rms_100_300']:.3f} | {m['d_rms_100_300']:.3f} "
                f"| {100 * m['backwards_fraction_after_20']:.0f} % | {res['r'][win].std():.3f} | {100 * clamp:.0f} % "
                f"| {m['tau_u_min_after_20']:.0f} ... {m['tau_u_max_after_20']:.0f} "
                f"| {m['tau_r_min_after_20']:.0f} ... {m['tau_r_max_after_20']:.0f} |")
            print(f"  {name} at {step:g} s done", file=sys.stderr, flush=True)
    return "\n".join(lines)


def open_loop(dist, h, target_hold, stop=60.0, vehicle=(30.0, 10.0, 0.3)):
    ctrl = uuv_loop._Unit(pathlib.Path(dist) / "UuvController.fmu", "UuvController")
    target = uuv_loop._Unit(pathlib.Path(dist) / "MotherSubmarine.fmu", "MotherSubmarine")
    names = ["u_d", "u_d_dot", "r_d", "r_d_dot"]
    try:
        for unit in (ctrl, target):
            unit.instantiate(0.0)
        ctrl.set_start_values({"target_hold": target_hold})
        read_target = target.reader(["x", "y", "psi"])
        write = ctrl.writer(uuv_loop.CONTROLLER_INPUTS)
        read = ctrl.reader(names)
        write(np.concatenate([read_target(), vehicle, [0.0, 0.0, 0.0]]))
        for unit in (ctrl, target):
            unit.exit_initialization()
        n = round(stop / h)
        rows = np.empty((n + 1, len(names)))
        for k in range(n + 1):
            t = k * h
            write(np.concatenate([read_target(), vehicle, [0.0, 0.0, 0.0]]))
            rows[k] = read()
            if k < n:
                for unit in (ctrl, target):
                    unit.t = t
                    unit.call("fmi2DoStep", unit.fmu.fmi2DoStep, unit.fmu.component, t, h, 1)
    finally:
        for unit in (ctrl, target):
            unit.close()
    t = np.arange(n + 1) * h
    res = {name: rows[:, j] for j, name in enumerate(names)}
    keep = t >= 20.0
    out = {}
    for name in ("u_d", "r_d"):
        err = (res[f"{name}_dot"] - np.gradient(res[name], h))[keep]
        out[name] = (float(err.mean()), float(np.sqrt(np.mean(err**2))))
    return out


def open_loop_table(dist):
    lines = [
        "| target_hold | step h (s) | u_d' analytic - actual: mean (m/s^2) | RMS | mean / h "
        "| r_d' analytic - actual: mean (rad/s^2) | RMS |",
        "|---|---|---|---|---|---|---|",
    ]
    for hold in (0, 1):
        for h in STEPS:
            o = open_loop(dist, h, hold)
            lines.append(f"| {hold} | {h:g} | {o['u_d'][0]:+.4f} | {o['u_d'][1]:.4f} | {o['u_d'][0] / h:+.2f} "
                         f"| {o['r_d'][0]:+.4f} | {o['r_d'][1]:.4f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dist", type=pathlib.Path, default=uuv_loop.DEFAULT_DIST)
    args = ap.parse_args(argv)
    guid = uuv_loop._unpacked(args.dist / "UuvController.fmu")[0].guid
    print(f"UuvController {guid}\n")
    print(closed_loop_table(args.dist))
    print()
    print(open_loop_table(args.dist))
    return 0


if __name__ == "__main__":
    sys.exit(main())
