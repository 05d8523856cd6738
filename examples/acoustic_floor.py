"""The cost of taking acoustic fixes' jumps in with a bounded yaw rate, as a floor under the follower's
RMS for an estimate that is the conditional mean (docs/uuv-controller.md, "No floor": the practical
law's estimator is not, the cross term of the split below is negative in the closed loop, and the
follower is measured below this bound).

For an estimate p^ that is the conditional mean of the target's position p given the fixes, and any
follower position p_v that depends on the fixes only (a causal follower),

    E|p_v - p|^2 = E|p^ - p|^2 + E|p_v - p^|^2,

so the follower pays the estimate's own mean square error plus its distance from the estimate. At each
fix the estimate jumps; across the course the follower can take the jump in only by turning, and it
turns through the sway: the linearised lateral motion of the hull about a straight run at speed U is

    psi' = r,   beta' = -(m11 / m22) r - (d22 / m22) beta,   y' = U (psi + beta)

(beta = v / U; the sway equation of eq. (2), m22 v' = -m11 u r - d22 v, with d22 the slope of the sway
damping at the working point). The least cost of one jump dp across the course, for |r| <= R, is

    J(dp) = min over r(t) of int_0^inf y(t)^2 dt,   y(0) = -dp, psi(0) = beta(0) = 0,

a bounded least-squares problem once r is held over short steps (scipy's lsq_linear). With one fix per
second and the jumps independent, E J(dp) per fix is the extra mean square error per second. Under the
conditional-mean assumption this is a floor, not an estimate: it gives every jump the whole yaw budget R (in the figure of eq. (41) the target's
own turn takes up to 0.12 rad/s of 0.2), ignores the along-track part and the velocity jumps, and lets
the follower start each jump on the estimate at rest.

Usage: python examples/acoustic_floor.py [--sigma 0.25] [--estimate 0.494]   (about 6 min on one core)
"""

from __future__ import annotations

import argparse

import numpy as np
from numpy.polynomial.hermite_e import hermegauss
from scipy.optimize import lsq_linear

# Table 1 with the study's plant scale 1.1 (the ratio m11 / m22 does not depend on it).
M11, M22 = 1.1 * 215.0, 1.1 * 265.0
Y_V, Y_VV = 1.1 * 100.0, 1.1 * 200.0
V_WORK = 0.2  # m/s: the sway speed at which the damping's slope Y_v + 2 Y_v|v| |v| is taken


def jump_cost(dp: float, r_max: float, speed: float, h: float = 0.05, horizon: float = 25.0) -> float:
    """J(dp): the least int y^2 dt after a cross-track jump dp with |r| <= r_max (m^2 s)."""
    a, b = (Y_V + 2.0 * Y_VV * V_WORK) / M22, M11 / M22
    n = int(round(horizon / h))
    # y at the end of each step for r = 1 during the first step only, exactly (the linear system's
    # step response over the step, then its free motion).
    t = h * np.arange(1, n + 1)

    def step(t):  # y(t) for r = 1 from 0 on: psi = t, beta = -(b / a)(1 - e^{-a t})
        return speed * (t * t / 2.0 - (b / a) * (t - (1.0 - np.exp(-a * t)) / a))

    pulse = step(t) - step(np.maximum(t - h, 0.0)) * (t > h)
    G = np.zeros((n, n))
    for k in range(n):
        G[k:, k] = pulse[: n - k]
    res = lsq_linear(G, np.full(n, dp), bounds=(-r_max, r_max))
    y = -dp + G @ res.x
    return h * float(np.sum(y * y)) + h * dp * dp / 2.0


def expected_cost(sigma: float, r_max: float, speed: float) -> float:
    """E J(dp) for dp ~ N(0, sigma^2), J interpolated over |dp|."""
    grid = np.linspace(0.0, 5.0 * sigma, 11)
    costs = np.array([0.0] + [jump_cost(x, r_max, speed) for x in grid[1:]])
    nodes, weights = hermegauss(40)
    return float(np.sum(weights / weights.sum() * np.interp(np.abs(nodes * sigma), grid, costs)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sigma", type=float, default=0.25, help="RMS of the cross-track jumps per fix (m)")
    ap.add_argument("--estimate", type=float, default=0.494, help="RMS error of the estimate itself (m)")
    args = ap.parse_args()
    print("| U (m/s) | yaw budget R (rad/s) | E J per fix (m^2 s) | floor on the follower's RMS (m) |")
    print("|---|---|---|---|")
    for speed in (1.3, 2.0, 2.8):
        for r_max in (0.08, 0.12, 0.2):
            ej = expected_cost(args.sigma, r_max, speed)
            print(f"| {speed} | {r_max} | {ej:.4f} | {np.sqrt(args.estimate ** 2 + ej):.3f} |")


if __name__ == "__main__":
    main()
