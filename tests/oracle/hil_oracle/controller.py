"""Controllers (docs/controller.md): the reference gamma_d, scheme 1 (Lv et al. 2016, eqs.
(15)-(25) with the RBF networks of (47) and the Nussbaum gain), scheme 2 (the same with the
control gain f3 taken as known, no Nussbaum gain), the PID cascade baseline, and the command guard.
"""
import itertools
import math

import numpy as np

# Guard flag bits (docs/metrics.md, `guard_flags`).
COMMAND_NON_FINITE, COMMAND_LIMITED, STATE_NON_FINITE, TIME_STEP_INVALID = 1, 2, 4, 8


def reference(p, t):
    """Section 5 / Assumption 3: gamma_d = bias + A sin(w t), with analytic derivatives.
    Returns (gamma_d, gamma_d', gamma_d'')."""
    A, w, b = p["amplitude_rad"], p["frequency_radps"], p["bias_rad"]
    return (b + A * math.sin(w * t), A * w * math.cos(w * t), -A * w * w * math.sin(w * t))


def nussbaum(zeta):
    """Section 5: N(zeta) = e^{zeta^2} cos(pi zeta / 2). IEEE semantics: e^{zeta^2} overflows to
    +inf above |zeta| ~ 26.6 (Python's math.exp raises instead), and the guard handles the result."""
    try:
        growth = math.exp(zeta * zeta)
    except OverflowError:
        growth = math.inf
    return growth * math.cos(math.pi * zeta / 2)


class RbfNetwork:
    """Gaussian RBF network, eq. (47): Phi_j(x) = exp(-|x - c_j|^2 / v^2). docs/controller.md:
    each network has its own tensor grid of P points per input axis on [c_min, c_max] (Section 5:
    P = 3, [-4, 4], v = 2 -> 3, 9, 27 nodes); the last input axis varies fastest."""

    def __init__(self, dim, points, cmin, cmax, width):
        if points == 1:
            axis = [0.5 * (cmin + cmax)]
        else:
            axis = list(np.linspace(cmin, cmax, points))
        self.centres = np.array(list(itertools.product(axis, repeat=dim)), dtype=float)
        self.width = width

    @property
    def size(self):
        return self.centres.shape[0]

    def phi(self, x):
        d = np.asarray(x, dtype=float)[None, :] - self.centres
        return np.exp(-np.sum(d * d, axis=1) / self.width ** 2)


class CommandGuard:
    """docs/controller.md "Command guard": a non-finite u holds the last guarded command (0
    before the first) and sets bit 1; |u| > limit is clipped to +-limit and sets bit 2."""

    def __init__(self, limit):
        self.limit = limit
        self.last = 0.0

    def apply(self, u):
        if not math.isfinite(u):
            return self.last, COMMAND_NON_FINITE
        flags = 0
        if u > self.limit:
            u, flags = self.limit, COMMAND_LIMITED
        elif u < -self.limit:
            u, flags = -self.limit, COMMAND_LIMITED
        self.last = u
        return u, flags


def _zero_diag():
    return {k: 0.0 for k in ("e1", "e2", "e3", "alpha1", "alpha2", "alpha2f", "alpha3f", "zeta",
                             "nussbaum", "delta_hat1", "delta_hat2", "delta_hat3", "w1_norm",
                             "w2_norm", "w3_norm")}


class AdaptiveDsc:
    """Scheme 1 (nussbaum=True) and scheme 2 (nussbaum=False), discretised at the control rate as
    in docs/controller.md ("Discretisation at the control rate"): the law is evaluated on the
    measurement at t_k with the states of step k, then every state is advanced by forward Euler
    with dt from the values of step k; u_k leaves at step k through the guard."""

    def __init__(self, p, nussbaum_gain):
        self.p = p
        self.use_nussbaum = nussbaum_gain
        P = p["rbf_points_per_axis"]
        args = (P, p["rbf_centre_min"], p["rbf_centre_max"], p["rbf_width"])
        self.net = [RbfNetwork(1, *args), RbfNetwork(2, *args), RbfNetwork(3, *args)]
        self.W = [np.zeros(n.size) for n in self.net]           # W_hat_i(0) = 0 (Section 5)
        self.dh = [p["delta_hat_initial"]] * 3                   # delta_hat_i(0)
        self.zeta = p["zeta0"]                                   # zeta(0) = 1 (Section 5)
        self.a2f = 0.0
        self.a3f = 0.0
        self.filters_started = False
        self.guard = CommandGuard(p["command_limit_rad"])
        self.diag = _zero_diag()

    def step(self, t, gamma, theta, q, ref, dt):
        p = self.p
        gd, gd_dot, _ = ref
        W1, W2, W3 = self.W
        dh1, dh2, dh3 = self.dh

        # Step 1, eq. (15), e1 = x1 - gamma_d, xbar1 = gamma.
        e1 = gamma - gd
        phi1 = self.net[0].phi([gamma])
        th1 = math.tanh(e1 / p["v1"])
        alpha1 = -(1.0 / p["f5_nominal_per_s"]) * (p["k1"] * e1 + float(W1 @ phi1) + dh1 * th1
                                                   - gd_dot)
        # Filter (17), alpha_2f(0) = alpha_1(0); its derivative is the right-hand side of (17).
        a2f = self.a2f if self.filters_started else alpha1
        a2f_dot = (alpha1 - a2f) / p["tau2"]

        # Step 2, eq. (19), e2 = x2 - alpha_2f, xbar2 = [gamma, theta].
        e2 = theta - a2f
        phi2 = self.net[1].phi([gamma, theta])
        th2 = math.tanh(e2 / p["v2"])
        alpha2 = -(p["k2"] * e2 + float(W2 @ phi2) + dh2 * th2 - a2f_dot)
        # Filter (21), alpha_3f(0) = alpha_2(0).
        a3f = self.a3f if self.filters_started else alpha2
        a3f_dot = (alpha2 - a3f) / p["tau3"]

        # Step 3, eqs. (23), (24), e3 = x3 - alpha_3f, xbar3 = [gamma, theta, q].
        e3 = q - a3f
        phi3 = self.net[2].phi([gamma, theta, q])
        th3 = math.tanh(e3 / p["v3"])
        s = p["k3"] * e3 + float(W3 @ phi3) + dh3 * th3 - a3f_dot    # the bracket of (23)
        if self.use_nussbaum:
            N = nussbaum(self.zeta)
            u = N * s                                                # (23)
            zeta_dot = e3 * s                                        # (24)
            zeta_used = self.zeta
        else:
            # Scheme 2: delta = u assumed, f3 known: u = -(1/f3)(bracket) (docs/controller.md).
            u = -(1.0 / p["f3_nominal_per_s2"]) * s
            N, zeta_dot, zeta_used = 0.0, 0.0, 0.0                  # reported as 0

        flags = 0
        if not (dt > 0.0 and math.isfinite(dt)):
            flags |= TIME_STEP_INVALID
        else:
            # Forward Euler of (16), (20), (25), (24), (17), (21).
            nW1 = W1 + dt * p["gamma1"] * (phi1 * e1 - p["sigma1"] * W1)
            nW2 = W2 + dt * p["gamma2"] * (phi2 * e2 - p["sigma3"] * W2)
            nW3 = W3 + dt * p["gamma3"] * (phi3 * e3 - p["sigma5"] * W3)
            ndh1 = dh1 + dt * p["mu1"] * (e1 * th1 - p["sigma2"] * dh1)
            ndh2 = dh2 + dt * p["mu2"] * (e2 * th2 - p["sigma4"] * dh2)
            ndh3 = dh3 + dt * p["mu3"] * (e3 * th3 - p["sigma6"] * dh3)
            # docs/controller.md: with freeze_zeta_while_limited, zeta is held on a step where the
            # guard clips u or u is non-finite.
            clipped = (not math.isfinite(u)) or abs(u) > self.guard.limit
            if p["freeze_zeta_while_limited"] and clipped:
                nzeta = self.zeta
            else:
                nzeta = self.zeta + dt * zeta_dot
            na2f = a2f + dt * a2f_dot
            na3f = a3f + dt * a3f_dot
            scalars = [ndh1, ndh2, ndh3, nzeta, na2f, na3f]
            finite = all(math.isfinite(v) for v in scalars) and all(
                bool(np.all(np.isfinite(w))) for w in (nW1, nW2, nW3))
            if finite:
                self.W = [nW1, nW2, nW3]
                self.dh = [ndh1, ndh2, ndh3]
                self.zeta = nzeta
                self.a2f, self.a3f = na2f, na3f
                self.filters_started = True
            else:
                flags |= STATE_NON_FINITE     # the whole update is discarded

        u_out, gflags = self.guard.apply(u)
        flags |= gflags
        # from the C++ because the docs do not say which value each CSV column holds: alpha2f,
        # alpha3f, zeta and nussbaum are the values used on this step (before the update), the
        # delta_hat_i and |W_i| are the states kept after this step's update
        # (controller/include/hil/controller/controller.hpp, struct Diagnostics; now in
        # docs/controller.md).
        self.diag = {
            "e1": e1, "e2": e2, "e3": e3, "alpha1": alpha1, "alpha2": alpha2,
            "alpha2f": a2f, "alpha3f": a3f, "zeta": zeta_used, "nussbaum": N,
            "delta_hat1": self.dh[0], "delta_hat2": self.dh[1], "delta_hat3": self.dh[2],
            "w1_norm": float(np.linalg.norm(self.W[0])), "w2_norm": float(np.linalg.norm(self.W[1])),
            "w3_norm": float(np.linalg.norm(self.W[2])),
        }
        return u_out, flags


class PitchCascadePid:
    """docs/controller.md "PID baseline":
        alpha_d = clamp(gamma_d'/f5 + kp_g e_g + ki_g I_g, +-alpha_lim),  theta_cmd = gamma + alpha_d
        q_cmd   = gamma_d' + gamma_d''/f5 + kp_t (theta_cmd - theta) + ki_t I_t
        u       = delta_trim + kq (q_cmd - q),   e_g = gamma_d - gamma
    Anti-windup: conditional integration (an integrator is frozen while the unguarded command is
    beyond the guard limit on the side its integrand pushes towards; I_g also while alpha_d is
    clamped), and each integral is clamped so that ki I alone stays within its loop's limit
    (ki_g I_g <= alpha_lim, ki_t I_t <= limit / kq)."""

    def __init__(self, p):
        self.p = p
        self.Ig = 0.0
        self.It = 0.0
        self.guard = CommandGuard(p["command_limit_rad"])
        self.diag = _zero_diag()

    @staticmethod
    def _clamp_integral(value, ki, limit):
        if ki <= 0.0:
            return value
        bound = limit / ki
        return min(bound, max(-bound, value))

    def step(self, t, gamma, theta, q, ref, dt):
        p = self.p
        gd, gd_dot, gd_ddot = ref
        f5 = p["f5_nominal_per_s"]
        e_g = gd - gamma
        alpha_unl = gd_dot / f5 + p["kp_gamma"] * e_g + p["ki_gamma_per_s"] * self.Ig
        alim = p["alpha_command_limit_rad"]
        alpha_d = min(alim, max(-alim, alpha_unl))
        theta_cmd = gamma + alpha_d
        e_t = theta_cmd - theta
        q_cmd = gd_dot + gd_ddot / f5 + p["kp_theta_per_s"] * e_t + p["ki_theta_per_s2"] * self.It
        e_q = q_cmd - q
        u = p["elevator_trim_rad"] + p["kq_s"] * e_q

        flags = 0
        limit = self.guard.limit
        high, low = u > limit, u < -limit
        if not (dt > 0.0 and math.isfinite(dt)):
            flags |= TIME_STEP_INVALID
        else:
            Ig, It = self.Ig, self.It
            # from the C++ because the docs do not say: the alpha-clamp freeze of I_gamma is
            # one-sided like the command one (frozen only if e_gamma pushes alpha_d further past
            # the clamp) (controller/src/pid.cpp; now in docs/controller.md).
            g_high = high or alpha_unl > alim
            g_low = low or alpha_unl < -alim
            if not ((g_high and e_g > 0.0) or (g_low and e_g < 0.0)):
                Ig = self._clamp_integral(self.Ig + dt * e_g, p["ki_gamma_per_s"], alim)
            if not ((high and e_t > 0.0) or (low and e_t < 0.0)):
                q_limit = limit / p["kq_s"] if p["kq_s"] > 0.0 else limit
                It = self._clamp_integral(self.It + dt * e_t, p["ki_theta_per_s2"], q_limit)
            if math.isfinite(Ig) and math.isfinite(It):
                self.Ig, self.It = Ig, It
            else:
                flags |= STATE_NON_FINITE

        u_out, gflags = self.guard.apply(u)
        flags |= gflags
        d = _zero_diag()
        # docs/controller.md: e1 = gamma - gamma_d, alpha1 = theta_cmd, e2 = theta - theta_cmd,
        # alpha2 = q_cmd, e3 = q - q_cmd; the DSC-only terms are 0.
        d.update({"e1": -e_g, "alpha1": theta_cmd, "e2": -e_t, "alpha2": q_cmd, "e3": -e_q})
        self.diag = d
        return u_out, flags


def make(scenario):
    if scenario.law == "scheme1":
        return AdaptiveDsc(scenario.dsc, True)
    if scenario.law == "scheme2":
        return AdaptiveDsc(scenario.dsc, False)
    if scenario.law == "pid":
        return PitchCascadePid(scenario.pid)
    raise ValueError("unknown controller.law %r" % scenario.law)
