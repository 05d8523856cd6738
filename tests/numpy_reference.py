"""A Python reference of the closed loop: mother submarine, UuvPlant and the paper's controller.

Written from docs/paper-reconstruction.md and docs/uuv-plant.md, not from the Rust code, as an
independent cross-check of the three FMUs driven by examples/uuv_loop.py. It follows the same
implementation choices (RateSource::Estimated rates, the r_d' filter, the v_min
regularisation, the r_max bound, the RBF basis and adaptation signs, the initial controller
state, the plant's disturbance and the -30/-80/-30 reading of Table 1) and the same master
algorithm and integrators:

- at t_k = k * step the controller sees the submarine's and the plant's outputs at t_k and
  answers tau at t_k (direct feed-through); the row is recorded; then all three advance to
  t_{k+1} with their inputs held (zero-order hold);
- the submarine is closed form, its heading unwrapped on the grid t0 + k h_max;
- the plant integrates eq. (1)-(2) with Butcher's sixth-order Runge-Kutta method on equal
  internal steps of at most h_max, the disturbance eq. (42)-(43) evaluated at each stage's time;
  a step in which u, v or r changes sign is cut at the crossing (up to three times);
- the controller integrates its ODE state [x_v, y_v, psi_g, e~1..3, theta_1 (n), theta_2 (n), z]
  with error-controlled classical RK4 of at most h_max (the embedded third-order estimate from
  the derivative at the new state, tolerance tol), cut where a switch of the law (the r_max
  bound, the v_min regularisations) changes sign, its inputs held.

Scalar arithmetic is plain Python floats and the math module (glibc's libm, the same that Rust's
f64 methods call); numpy only holds the results. `simulate(scenario)` takes the duck-typed
Scenario of examples/uuv_loop.py (name, stop_time, step, target, plant, controller) and returns
the same keys as uuv_loop.run. See docs/closed-loop-reference.md.
"""

import math

import numpy as np

TWO_PI = 2.0 * math.pi

# Table 1 in the SNAME convention: X_udot, Y_vdot, N_rdot are -30, -80, -30 (docs/uuv-plant.md).
TABLE_1 = dict(m=185.0, I_z=50.0, X_udot=-30.0, Y_vdot=-80.0, N_rdot=-30.0,
               X_u=70.0, X_uu=100.0, Y_v=100.0, Y_vv=200.0, N_r=50.0, N_rr=100.0)

SUBMARINE_DEFAULTS = dict(A_x=100.0, w_x=0.02, phi_x=0.0, x_0=0.0,
                          A_y=50.0, w_y=0.04, phi_y=0.0, y_0=0.0, h_max=0.1)

PLANT_DEFAULTS = dict(TABLE_1, scale=1.0, x0=20.0, y0=0.0, psi0=0.0, u0=0.1, v0=0.1, r0=0.1,
                      h_max=0.01, fc_on=True, fc_gain=1.0, F_x=0.0, F_y=0.0, M_z=0.0)

# The paper's gains (simulation section) and this project's three additions t_f, v_min, r_max
# (docs/paper-reconstruction.md, sections 5-6); the nominal model is Table 1; the RBF network is
# n = 5 neurons, neuron i centred at [c_i, c_i, c_i, c_i] with width b_i (paper: c_i = 1, b_i = 10).
NEURONS = 5
CONTROLLER_DEFAULTS = dict(
    alpha=0.01, l1=3.0, l2=3.0, l3=0.5, k1=5.0, k2=10.0, k3=0.5,
    k4=0.1, k5=0.1, k6=300.0, k7=4.0, k8=200.0, k9=0.02, k10=0.1, gamma=50.0,
    t_f=0.05, v_min=0.1, r_max=0.5, h_max=0.01, tol=1e-6, rbf_on=True, guidance_start=0, target_hold=1,
    **{f"c_{i}": 1.0 for i in range(1, NEURONS + 1)},
    **{f"b_{i}": 10.0 for i in range(1, NEURONS + 1)},
    **TABLE_1,
)

# Below this speed the submarine's course is undefined and its heading is held.
U_MIN = 1e-12

SUBMARINE_KEYS = ["x_r", "y_r", "psi_r", "U_r", "r_r"]
PLANT_KEYS = ["x", "y", "psi", "u", "v", "r", "tau_d1", "tau_d2", "tau_d3"]
CONTROLLER_KEYS = ["tau_u", "tau_r", "x_v", "y_v", "psi_v", "v_p", "x_e", "y_e", "psi_e", "u_e",
                   "alpha_ve", "r_e", "u_d", "r_d", "u_d_dot", "r_d_dot", "f_hat_1", "f_hat_2",
                   "theta_1_norm", "theta_2_norm"]
KEYS = ["time"] + SUBMARINE_KEYS + PLANT_KEYS + CONTROLLER_KEYS


def ssa(angle):
    """The smallest signed angle, in [-pi, pi)."""
    return (angle + math.pi) % TWO_PI - math.pi


def substeps(h, h_max):
    """The number and length of equal internal steps of at most h_max covering h (a step a hair
    longer than a multiple of h_max does not cost an extra internal step)."""
    n = max(math.ceil(h / h_max), 1)
    if n > 1 and h / (n - 1) - h_max <= 1e-12 * h_max:
        n -= 1
    return n, h / n


def merged(defaults, overrides, who):
    """The defaults with a scenario's start values; an unknown name is an error, not ignored."""
    unknown = sorted(set(overrides) - set(defaults))
    if unknown:
        raise KeyError(f"{who}: the reference does not know {unknown}; it knows {sorted(defaults)}")
    p = dict(defaults)
    p.update(overrides)
    return p


# ---------------------------------------------------------------------------------------------
# The mother submarine, eq. (41)

def submarine_kinematics(p, t):
    """x_r, y_r and their first two derivatives at t (eq. (41) with offsets and phases)."""
    ax, wx, ay, wy = p["A_x"], p["w_x"], p["A_y"], p["w_y"]
    px, py = wx * t + p["phi_x"], wy * t + p["phi_y"]
    sx, cx, sy, cy = math.sin(px), math.cos(px), math.sin(py), math.cos(py)
    return (p["x_0"] + ax * sx, p["y_0"] + ay * sy, ax * wx * cx, ay * wy * cy,
            -ax * wx * wx * sx, -ay * wy * wy * sy)


class Submarine:
    """Eq. (41); the heading is the course atan2(y_r', x_r'), unwrapped on the grid t0 + k h_max:
    tracked from one grid point to the next (the branch nearest the last), and at any other time
    the branch nearest to that of the grid's last point before it."""

    def __init__(self, p, t0):
        self.p = p
        _, _, xd, yd, _, _ = submarine_kinematics(p, t0)
        self.psi = math.atan2(yd, xd) if math.hypot(xd, yd) >= U_MIN else 0.0
        self.t0, self.k, self.grid_psi = t0, 0, self.psi
        self.t = t0

    def _towards(self, t, previous):
        _, _, xd, yd, _, _ = submarine_kinematics(self.p, t)
        if math.hypot(xd, yd) < U_MIN:
            return previous
        a = math.atan2(yd, xd)
        return a + TWO_PI * round((previous - a) / TWO_PI)

    def step(self, t, h):
        end = t + h
        while (t_k := self.t0 + (self.k + 1) * self.p["h_max"]) <= end:
            self.grid_psi = self._towards(t_k, self.grid_psi)
            self.k += 1
        self.psi = self._towards(end, self.grid_psi)
        self.t = end

    def outputs(self):
        x, y, xd, yd, xdd, ydd = submarine_kinematics(self.p, self.t)
        u2 = xd * xd + yd * yd
        rate = 0.0 if math.sqrt(u2) < U_MIN else (xd * ydd - yd * xdd) / u2
        return x, y, self.psi, math.hypot(xd, yd), rate


# Butcher's seven-stage Runge-Kutta method of order six (J. Austral. Math. Soc. 4 (1964) 179-194).
RK6_C = (0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0, 0.5, 0.5, 1.0)
RK6_A = ((),
         (1.0 / 3.0,),
         (0.0, 2.0 / 3.0),
         (1.0 / 12.0, 1.0 / 3.0, -1.0 / 12.0),
         (-1.0 / 16.0, 9.0 / 8.0, -3.0 / 16.0, -3.0 / 8.0),
         (0.0, 9.0 / 8.0, -3.0 / 8.0, -3.0 / 4.0, 0.5),
         (9.0 / 44.0, -9.0 / 11.0, 63.0 / 44.0, 18.0 / 11.0, 0.0, -16.0 / 11.0))
RK6_B = (11.0 / 120.0, 0.0, 27.0 / 40.0, 27.0 / 40.0, -4.0 / 15.0, -4.0 / 15.0, 11.0 / 120.0)


# ---------------------------------------------------------------------------------------------
# The plant, eq. (1)-(2) with the disturbance of eq. (42)-(43)

def f_c(t):
    """Eq. (42): the earth-frame current force (N); it has no moment."""
    return (10.0 + 1.8 * math.sin(0.07 * t) + 1.2 * math.sin(0.05 * t) + 1.2 * math.sin(0.09 * t),
            5.0 + 0.4 * math.sin(0.01 * t) + 0.2 * math.cos(0.06 * t))


class Plant:
    """The UUV of eq. (2); every Table 1 entry times `scale` (the paper's actual plant: 1.1)."""

    def __init__(self, p, t0):
        k = p["scale"]
        self.m11 = k * p["m"] - k * p["X_udot"]
        self.m22 = k * p["m"] - k * p["Y_vdot"]
        self.m33 = k * p["I_z"] - k * p["N_rdot"]
        if min(self.m11, self.m22, self.m33) <= 0.0:
            raise ValueError(f"plant masses must be positive: {self.m11}, {self.m22}, {self.m33}")
        self.drag = [k * p[name] for name in ("X_u", "X_uu", "Y_v", "Y_vv", "N_r", "N_rr")]
        self.h_max = p["h_max"]
        self.g = p["fc_gain"] if p["fc_on"] else 0.0
        self.f_earth = (p["F_x"], p["F_y"], p["M_z"])
        self.s = [p["x0"], p["y0"], p["psi0"], p["u0"], p["v0"], p["r0"]]
        self.t = t0

    def tau_d(self, t, psi):
        """Eq. (43): tau_d = J^T(psi) (g f_c(t) + [F_x, F_y, M_z])."""
        fx, fy = f_c(t)
        ex = self.g * fx + self.f_earth[0]
        ey = self.g * fy + self.f_earth[1]
        c, s = math.cos(psi), math.sin(psi)
        return c * ex + s * ey, c * ey - s * ex, self.f_earth[2]

    def rhs(self, t, s, tau_u, tau_r):
        """Eq. (2) written out."""
        _, _, psi, u, v, r = s
        xu, xuu, yv, yvv, nr, nrr = self.drag
        m11, m22, m33 = self.m11, self.m22, self.m33
        d1, d2, d3 = self.tau_d(t, psi)
        c, sn = math.cos(psi), math.sin(psi)
        return (c * u - sn * v,
                sn * u + c * v,
                r,
                (m22 * v * r - (xu + xuu * abs(u)) * u + tau_u + d1) / m11,
                (-m11 * u * r - (yv + yvv * abs(v)) * v + d2) / m22,
                ((m11 - m22) * u * v - (nr + nrr * abs(r)) * r + tau_r + d3) / m33)

    def step(self, t, h, tau_u, tau_r):
        n, dt = substeps(h, self.h_max)
        s = self.s
        for i in range(n):
            s = self.split_step(t + i * dt, s, dt, tau_u, tau_r, 0)
        self.s = s
        self.t = t + h

    def split_step(self, t, s, dt, tau_u, tau_r, depth):
        """One step of Butcher's method; where u, v or r changes sign at a stage or by the end,
        the step again as two, cut at the secant estimate of the first crossing (the middle if
        the sign changed at a stage only), at most three cuts deep: |u|, |v|, |r| make the
        right-hand side only once differentiable there."""
        def signs(y):
            return [y[3] < 0.0, y[4] < 0.0, y[5] < 0.0]

        start = signs(s)
        k, changed = [], False
        for i in range(7):
            y = list(s)
            for j in range(i):
                if RK6_A[i][j] != 0.0:
                    y = [a + dt * RK6_A[i][j] * b for a, b in zip(y, k[j])]
            changed = changed or signs(y) != start
            k.append(self.rhs(t + RK6_C[i] * dt, y, tau_u, tau_r))
        nxt = list(s)
        for kj, b in zip(k, RK6_B):
            if b != 0.0:
                nxt = [a + dt * b * c for a, c in zip(nxt, kj)]
        at_end = [j for j in range(3) if signs(nxt)[j] != start[j]]
        if not (changed or at_end) or depth == 3:
            return nxt
        frac = 0.5
        if at_end:
            frac = min(1.0, *(s[3 + j] / (s[3 + j] - nxt[3 + j]) for j in at_end))
            frac = min(max(frac, 1e-3), 1.0 - 1e-3)
        first = frac * dt
        middle = self.split_step(t, s, first, tau_u, tau_r, depth + 1)
        return self.split_step(t + first, middle, dt - first, tau_u, tau_r, depth + 1)

    def outputs(self):
        return tuple(self.s) + self.tau_d(self.t, self.s[2])


# ---------------------------------------------------------------------------------------------
# The controller: guidance eq. (4)-(7), backstepping eq. (12)-(32), RBF eq. (33)-(34)

class Controller:
    """The paper's law with RateSource::Estimated rates. State layout (length 7 + 2 n):
    [x_v, y_v, psi_g, e~1, e~2, e~3, theta_1 (n), theta_2 (n), z]."""

    def __init__(self, p):
        self.p = p
        self.l = (p["l1"], p["l2"], p["l3"])
        self.k = (p["k1"], p["k2"], p["k3"])
        self.n = NEURONS
        self.centres = [p[f"c_{i}"] for i in range(1, NEURONS + 1)]
        self.widths = [p[f"b_{i}"] for i in range(1, NEURONS + 1)]
        self.rbf_on = bool(p["rbf_on"])
        # The nominal model m_ii^0, d_ii^0 of eq. (33)-(34).
        self.m11 = p["m"] - p["X_udot"]
        self.m22 = p["m"] - p["Y_vdot"]
        self.m33 = p["I_z"] - p["N_rdot"]

    def initial_state(self, eta_r, eta, nu):
        """eta_v(0) = eta_r(0) (guidance_start = 0; 1: eta_v(0) = eta(0), the vehicle's), e~(0) = 0
        (eq. (5)), theta^(0) = 0, and z(0) = r_d(0) so that the first r_d' estimate is zero."""
        start = {0: eta_r, 1: eta}[int(self.p["guidance_start"])]
        x = list(start) + [0.0] * (4 + 2 * self.n)
        x[-1] = self.law(eta_r, eta, nu, x, signals=True)[1]["r_d"]
        return x

    def law(self, eta_r, eta, nu, x, signals=False):
        """(state derivative, signals or None); the signals include tau_u and tau_r."""
        dot, sig, _ = self.law_and_switches(eta_r, eta, nu, x, signals)
        return dot, sig

    def law_and_switches(self, eta_r, eta, nu, x, signals=False):
        """`law`, and where the law is only continuous: |r_d| - r_max (before the bound),
        v_p - v_min and |v_p cos psi_e| - v_min change sign there."""
        p = self.p
        n = self.n
        alpha = p["alpha"]
        x_v, y_v, psi_g = x[0], x[1], x[2]
        et = x[3:6]

        # Guidance, eq. (4)-(6): e_v = eta_v - eta_r (heading wrapped), e_f = e_v + e~,
        # e~' = -beta_1 - K e_f, eta_v' = beta_1 + beta_2 - alpha e_f.
        e_v = (x_v - eta_r[0], y_v - eta_r[1], ssa(psi_g - eta_r[2]))
        eta_v_dot = [0.0] * 3
        et_dot = [0.0] * 3
        eta_v_ddot = [0.0] * 3
        for i in range(3):
            li, ki = self.l[i], self.k[i]
            th1, th2 = math.tanh(et[i] / li), math.tanh(et[i] / ki)
            e_f = e_v[i] + et[i]
            et_dot[i] = -li * th1 - ki * e_f
            eta_v_dot[i] = li * th1 + ki * th2 - alpha * e_f
            # eta_v'' = (beta_1' + beta_2') e~' - alpha (eta_v' + e~' - eta_r') with the target's
            # velocity eta_r' replaced by the guidance's own eta_v': -alpha e~' remains.
            eta_v_ddot[i] = ((1.0 - th1 * th1) + (1.0 - th2 * th2) - alpha) * et_dot[i]

        # The course of the virtual point, eq. (13)-(14); 1/v_p regularised below v_min.
        xvd, yvd = eta_v_dot[0], eta_v_dot[1]
        v_p = math.sqrt(xvd * xvd + yvd * yvd)
        psi_v = math.atan2(yvd, xvd)
        speed = max(v_p, p["v_min"])
        v_p_dot = (xvd * eta_v_ddot[0] + yvd * eta_v_ddot[1]) / speed
        psi_v_dot = (xvd * eta_v_ddot[1] - yvd * eta_v_ddot[0]) / (speed * speed)

        # Tracking errors, eq. (12) and (14).
        u, v, r = nu
        c, s = math.cos(eta[2]), math.sin(eta[2])
        dx, dy = eta[0] - x_v, eta[1] - y_v
        x_e = c * dx + s * dy
        y_e = c * dy - s * dx
        psi_e = ssa(eta[2] - psi_v)
        sin_e, cos_e = math.sin(psi_e), math.cos(psi_e)
        x_e_dot = u - v_p * cos_e + r * y_e
        y_e_dot = v + v_p * sin_e - r * x_e

        # Step 1, eq. (17)-(19).
        e2 = 1.0 + x_e * x_e + y_e * y_e
        big_e = math.sqrt(e2)
        alpha_v = v_p * sin_e
        u_d = v_p * cos_e - p["k4"] * x_e / big_e
        alpha_vd = -v - p["k5"] * y_e / big_e
        u_e = u - u_d
        alpha_ve = alpha_v - alpha_vd

        # The rates along eq. (14) with the measured nu; v' from the nominal sway equation.
        e3 = e2 * big_e
        d_xe_over_e = (x_e_dot * (1.0 + y_e * y_e) - x_e * y_e * y_e_dot) / e3
        d_ye_over_e = (y_e_dot * (1.0 + x_e * x_e) - x_e * y_e * x_e_dot) / e3
        u_d_dot = v_p_dot * cos_e - v_p * sin_e * (r - psi_v_dot) - p["k4"] * d_xe_over_e
        v_dot_nominal = (-self.m11 * u * r - (p["Y_v"] + p["Y_vv"] * abs(v)) * v) / self.m22
        alpha_vd_dot = -v_dot_nominal - p["k5"] * d_ye_over_e

        # Step 2, eq. (26)-(27): 1/D with D = v_p cos psi_e replaced by D / v_min^2 below v_min,
        # and |r_d| <= r_max.
        d = v_p * cos_e
        inv_d = 1.0 / d if abs(d) >= p["v_min"] else d / (p["v_min"] * p["v_min"])
        r_d = psi_v_dot + (alpha_vd_dot - v_p_dot * sin_e - p["k7"] * alpha_ve - y_e) * inv_d
        switches = (abs(r_d) - p["r_max"], v_p - p["v_min"], abs(d) - p["v_min"])
        r_d = min(max(r_d, -p["r_max"]), p["r_max"])
        r_e = r - r_d
        r_d_dot = (r_d - x[-1]) / p["t_f"]  # the first-order filter, z' = (r_d - z) / t_f

        # RBF, eq. (34): phi_j = exp(-|xi - c_j|^2 / b_j^2), xi = [x_e, u_e, alpha_ve, r_e].
        th_1, th_2 = x[6:6 + n], x[6 + n:6 + 2 * n]
        # With the RBF off the weights stay at their initial zero, so f^ = 0.
        phi = [math.exp(-sum((q - c) ** 2 for q in (x_e, u_e, alpha_ve, r_e)) / (b * b))
               for c, b in zip(self.centres, self.widths)]
        f_hat_1 = sum(w * f for w, f in zip(th_1, phi))
        f_hat_2 = sum(w * f for w, f in zip(th_2, phi))
        if self.rbf_on:
            gamma = p["gamma"]
            th_1_dot = [-gamma * (u_e * f + p["k9"] * w) for w, f in zip(th_1, phi)]
            th_2_dot = [-gamma * (r_e * f + p["k10"] * w) for w, f in zip(th_2, phi)]
        else:
            th_1_dot = th_2_dot = [0.0] * n

        dot = eta_v_dot + et_dot + th_1_dot + th_2_dot + [r_d_dot]
        if not signals:
            return dot, None, switches

        # The control law, eq. (34), with the nominal model.
        d11 = p["X_u"] + p["X_uu"] * abs(u)
        d33 = p["N_r"] + p["N_rr"] * abs(r)
        tau_u = -x_e - p["k6"] * u_e + self.m11 * u_d_dot - self.m22 * v * r + d11 * u + f_hat_1
        tau_r = (-p["k8"] * r_e - v_p * alpha_ve * cos_e + self.m33 * r_d_dot
                 - (self.m11 - self.m22) * u * v + d33 * r + f_hat_2)
        return dot, dict(
            tau_u=tau_u, tau_r=tau_r, x_v=x_v, y_v=y_v, psi_v=psi_v, v_p=v_p, x_e=x_e, y_e=y_e,
            psi_e=psi_e, u_e=u_e, alpha_ve=alpha_ve, r_e=r_e, u_d=u_d, r_d=r_d, u_d_dot=u_d_dot,
            r_d_dot=r_d_dot, f_hat_1=f_hat_1, f_hat_2=f_hat_2,
            theta_1_norm=math.sqrt(sum(w * w for w in th_1)),
            theta_2_norm=math.sqrt(sum(w * w for w in th_2))), switches

    def step(self, x, t, h, eta_r, eta, nu, k1=None):
        """Error-controlled RK4 over [t, t + h], the vehicle's inputs held; the target's position
        held (target_hold = 0) or moved on with the guidance's own velocity at t (target_hold =
        1, the FMU's default). `k1` may be the derivative at x already computed for the outputs.

        Each internal step's error is estimated by replacing RK4's k4 with the derivative at the
        new state, k5 (the next step's first stage): err_i = dt/6 (k4_i - k5_i), accepted where
        |err_i| <= tol (1 + max(|x_i|, |x_new_i|)) for all i or dt = h_max / 16; the next step
        0.9 (tol / err)^(1/4) times as long, within [0.2, 5] times and [h_max / 16, h_max], the
        rest of the communication step in two halves where one step would exceed it. A step in
        which a switch changes sign is taken again up to the secant estimate of its crossing
        (not below h_max / 1000), the step size after it as before."""
        p = self.p
        h_max, tol = p["h_max"], p["tol"]
        h_min, h_switch = h_max / 16.0, h_max * 1e-3
        first = self.law_and_switches(eta_r, eta, nu, x)
        if k1 is not None:
            first = (k1, None, first[2])
        rate = first[0][0:3] if int(p["target_hold"]) == 1 else [0.0, 0.0, 0.0]

        def law(tau, y):
            return self.law_and_switches([e + w * (tau - t) for e, w in zip(eta_r, rate)], eta, nu, y)

        def side(k):
            return [sw > 0.0 for sw in k[2]]

        done, dt, resume = 0.0, min(h, h_max), None
        while True:
            remaining = h - done
            last = dt >= remaining
            if last:
                dt = remaining
            elif dt > 0.5 * remaining:
                dt = 0.5 * remaining
            mid, nxt = t + (done + 0.5 * dt), (t + h if last else t + (done + dt))
            half = 0.5 * dt
            k2 = law(mid, [a + b * half for a, b in zip(x, first[0])])
            k3 = law(mid, [a + b * half for a, b in zip(x, k2[0])])
            k4 = law(nxt, [a + b * dt for a, b in zip(x, k3[0])])
            y = [a + (b1 + b2 * 2.0 + b3 * 2.0 + b4) * (dt / 6.0)
                 for a, b1, b2, b3, b4 in zip(x, first[0], k2[0], k3[0], k4[0])]
            k5 = law(nxt, y)
            start = side(first)
            if any(side(k) != start for k in (k2, k3, k4, k5)) and dt > h_switch:
                at_end = [j for j in range(3) if side(k5)[j] != start[j]]
                frac = 0.5
                if at_end:
                    frac = min(1.0, *(first[2][j] / (first[2][j] - k5[2][j]) for j in at_end))
                    frac = min(max(frac, 1e-3), 1.0 - 1e-3)
                resume = dt if resume is None else resume
                dt = max(frac * dt, h_switch)
                continue
            err = max(abs(dt / 6.0 * (a4 - a5)) / (tol * (1.0 + max(abs(a), abs(b))))
                      for a, b, a4, a5 in zip(x, y, k4[0], k5[0]))
            factor = 0.9 / math.sqrt(math.sqrt(err)) if err > 0.0 else math.inf
            if err <= 1.0 or dt <= h_min:
                done, x, first = done + dt, y, k5
                if last:
                    return x
                if resume is not None:
                    dt, resume = resume, None
                else:
                    dt = min(max(dt * min(max(factor, 0.2), 5.0), h_min), h_max)
            else:
                dt = max(dt * max(factor, 0.2), h_min)


# ---------------------------------------------------------------------------------------------
# The master

def simulate(scenario, stop_time=None):
    """The closed loop of `scenario` (duck-typed examples/uuv_loop.Scenario), with the master
    algorithm of uuv_loop.run; `stop_time` overrides the scenario's (shorter cross-checks).
    Returns {key: array} with the keys of uuv_loop.run, one row per t_k = k * step."""
    stop = scenario.stop_time if stop_time is None else stop_time
    h = scenario.step
    steps = int(round(stop / h))
    sub = Submarine(merged(SUBMARINE_DEFAULTS, scenario.target, "target"), 0.0)
    plant = Plant(merged(PLANT_DEFAULTS, scenario.plant, "plant"), 0.0)
    ctrl = Controller(merged(CONTROLLER_DEFAULTS, scenario.controller, "controller"))

    rows = np.empty((steps + 1, len(KEYS)))
    x_r, y_r, psi_r, _, _ = sub.outputs()
    eta0 = plant.outputs()
    state = ctrl.initial_state((x_r, y_r, psi_r), eta0[0:3], eta0[3:6])
    for k in range(steps + 1):
        t = k * h
        s_out = sub.outputs()
        p_out = plant.outputs()
        eta_r, eta, nu = s_out[0:3], p_out[0:3], p_out[3:6]
        dot, sig = ctrl.law(eta_r, eta, nu, state, signals=True)
        rows[k, 0] = t
        rows[k, 1:6] = s_out
        rows[k, 6:15] = p_out
        rows[k, 15:] = [sig[name] for name in CONTROLLER_KEYS]
        if k == steps:
            break
        state = ctrl.step(state, t, h, eta_r, eta, nu, k1=dot)
        plant.step(t, h, sig["tau_u"], sig["tau_r"])
        sub.step(t, h)
    return {name: rows[:, i].copy() for i, name in enumerate(KEYS)}


def simulate_continuous(scenario, stop_time=None):
    """The same loop without co-simulation: plant and controller state as one ODE, integrated by
    one RK4 step of `scenario.step` per row, the target and tau evaluated at every stage (nothing
    held). This is the harness of the Rust unit tests (src/controller/tests.rs, `paper_scenario`),
    where h_max of the plant and the controller play no part. psi_r is the wrapped course
    atan2(y_r', x_r') (the guidance wraps the heading difference anyway). Same keys as
    `simulate`; the plant's tau_d is evaluated at the row's time and heading."""
    stop = scenario.stop_time if stop_time is None else stop_time
    h = scenario.step
    steps = int(round(stop / h))
    sub_p = merged(SUBMARINE_DEFAULTS, scenario.target, "target")
    plant = Plant(merged(PLANT_DEFAULTS, scenario.plant, "plant"), 0.0)
    ctrl = Controller(merged(CONTROLLER_DEFAULTS, scenario.controller, "controller"))

    def target(t):
        x, y, xd, yd, xdd, ydd = submarine_kinematics(sub_p, t)
        u2 = xd * xd + yd * yd
        rate = 0.0 if math.sqrt(u2) < U_MIN else (xd * ydd - yd * xdd) / u2
        return (x, y, math.atan2(yd, xd)), math.hypot(xd, yd), rate

    def field(t, z):
        dot, sig = ctrl.law(target(t)[0], z[0:3], z[3:6], z[6:], signals=True)
        return list(plant.rhs(t, z[0:6], sig["tau_u"], sig["tau_r"])) + dot, sig

    s = plant.s
    z = s + ctrl.initial_state(target(0.0)[0], s[0:3], s[3:6])
    rows = np.empty((steps + 1, len(KEYS)))
    for k in range(steps + 1):
        t = k * h
        k1, sig = field(t, z)
        eta_r, speed, rate = target(t)
        rows[k, 0] = t
        rows[k, 1:6] = eta_r + (speed, rate)
        rows[k, 6:15] = tuple(z[0:6]) + plant.tau_d(t, z[2])
        rows[k, 15:] = [sig[name] for name in CONTROLLER_KEYS]
        if k == steps:
            break
        k2 = field(t + 0.5 * h, [a + 0.5 * h * b for a, b in zip(z, k1)])[0]
        k3 = field(t + 0.5 * h, [a + 0.5 * h * b for a, b in zip(z, k2)])[0]
        k4 = field(t + h, [a + h * b for a, b in zip(z, k3)])[0]
        z = [a + (b1 + 2.0 * b2 + 2.0 * b3 + b4) * (h / 6.0) for a, b1, b2, b3, b4 in zip(z, k1, k2, k3, k4)]
    return {name: rows[:, i].copy() for i, name in enumerate(KEYS)}
