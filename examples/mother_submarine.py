"""Simulates MotherSubmarine.fmu through fmpy for the paper's 300 s, checks it against eq. (41),
prints a short table and writes out/mother_submarine.csv and out/mother_submarine.png.

Usage: python examples/mother_submarine.py [--dist DIR] [--out DIR]
"""

import argparse
import pathlib
import sys

import numpy as np
from fmpy import simulate_fmu

REPO = pathlib.Path(__file__).resolve().parent.parent


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dist", type=pathlib.Path, default=REPO / "dist")
    ap.add_argument("--out", type=pathlib.Path, default=REPO / "out")
    ap.add_argument("--step", type=float, default=0.01, help="communication step, s")
    args = ap.parse_args()

    fmu = args.dist / "MotherSubmarine.fmu"
    res = simulate_fmu(str(fmu), stop_time=300.0, output_interval=args.step)
    t = res["time"]
    x_ref, y_ref = 100.0 * np.sin(0.02 * t), 50.0 * np.sin(0.04 * t)
    err = np.max(np.hypot(res["x"] - x_ref, res["y"] - y_ref))
    jumps = np.max(np.abs(np.diff(res["psi"])))

    print(f"MotherSubmarine, eq. (41), 0-300 s at h = {args.step} s, through fmpy")
    print(f"{'quantity':44s} {'value':>12s}")
    print(f"{'max |position - eq. (41)| (m)':44s} {err:12.3e}")
    print(f"{'heading range (rad)':44s} {res['psi'].min():+6.3f}..{res['psi'].max():+.3f}")
    print(f"{'largest heading change per step (rad)':44s} {jumps:12.3e}")
    print(f"{'true speed range (m/s), diagnostic':44s} {res['U'].min():6.3f}..{res['U'].max():.3f}")
    print(f"{'true yaw rate range (rad/s), diagnostic':44s} {res['r'].min():+6.3f}..{res['r'].max():+.3f}")

    args.out.mkdir(parents=True, exist_ok=True)
    csv = args.out / "mother_submarine.csv"
    names = ["time", "x", "y", "psi", "U", "r"]
    np.savetxt(csv, np.column_stack([res[n] for n in names]), delimiter=",", header=",".join(names), comments="")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    ax[0].plot(res["y"], res["x"])
    ax[0].set_xlabel("y (m)")
    ax[0].set_ylabel("x (m)")
    ax[0].set_title("Mother submarine, eq. (41)")
    ax[0].axis("equal")
    ax[1].plot(t, res["psi"], label="psi_r (rad)")
    ax[1].plot(t, res["U"], label="U (m/s, diagnostic)")
    ax[1].set_xlabel("t (s)")
    ax[1].legend()
    ax[1].grid(True)
    fig.tight_layout()
    png = args.out / "mother_submarine.png"
    fig.savefig(png, dpi=110)
    print(f"wrote {csv} and {png}")
    return 0 if err < 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
