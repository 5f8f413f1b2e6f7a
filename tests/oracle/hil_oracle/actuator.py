"""Actuator chain: command u (rad) -> elevator deflection delta (rad), docs/actuator.md.

Stages run in the listed order, delta = s_n(...s_1(u)), each stepped once per control step with
t_k and dt. Status bits: 1 in dead band, 2 backlash crossing its play, 4 saturated, 8 rate limited;
the chain reports their OR (docs/metrics.md, `actuator_status`).
"""
import math

IN_DEAD_BAND, BACKLASH_HOLDING, SATURATED, RATE_LIMITED = 1, 2, 4, 8


class DeadZone:
    """Eq. (3) / (48): k_r (u - b_r) for u >= b_r; 0 for -b_l < u < b_r; k_l (u + b_l) for u <= -b_l."""

    def __init__(self, p):
        self.kr, self.kl = p["slope_right"], p["slope_left"]
        self.br, self.bl = p["break_right_rad"], p["break_left_rad"]
        self.status = 0

    def step(self, u, t, dt):
        self.status = 0
        if u >= self.br:
            return self.kr * (u - self.br)
        if u <= -self.bl:
            return self.kl * (u + self.bl)
        self.status = IN_DEAD_BAND          # strictly inside (-b_l, b_r)
        return 0.0


class Backlash:
    """Eq. (5) / (49) in discrete time, the play operator
    delta_k = min(k (u_k - B_l), max(k (u_k - B_r), delta_{k-1})), delta_{-1} = initial output."""

    def __init__(self, p):
        self.k = p["slope"]
        self.Br, self.Bl = p["right_rad"], p["left_rad"]
        self.out = p["initial_output_rad"]
        self.status = 0

    def step(self, u, t, dt):
        lower = self.k * (u - self.Br)      # followed while u increases
        upper = self.k * (u - self.Bl)      # followed while u decreases
        prev = self.out
        # docs/actuator.md: holding while delta_{k-1} is strictly between the two lines.
        self.status = BACKLASH_HOLDING if lower < prev < upper else 0
        self.out = min(upper, max(lower, prev))
        return self.out


class GeneralForm:
    """Eq. (2): delta = k(t) u + eps(u), k(t) = k_mean + k_amp sin(w t), eps = a tanh(u / width)."""

    def __init__(self, p):
        self.p = p
        self.status = 0

    def step(self, u, t, dt):
        p = self.p
        k = p["slope_mean"] + p["slope_amplitude"] * math.sin(p["slope_frequency_radps"] * t)
        return k * u + p["offset_amplitude_rad"] * math.tanh(u / p["offset_width_rad"])


class Saturation:
    def __init__(self, p):
        self.lo, self.hi = p["min_rad"], p["max_rad"]
        self.status = 0

    def step(self, u, t, dt):
        # from the C++ because the docs do not say: the flag is set only when u is strictly beyond
        # a limit (u == limit passes unflagged) (actuator/src/stages.cpp; now in docs/actuator.md).
        self.status = 0
        if u > self.hi:
            self.status = SATURATED
            return self.hi
        if u < self.lo:
            self.status = SATURATED
            return self.lo
        return u


class RateLimit:
    """delta_k = delta_{k-1} + clamp(u_k - delta_{k-1}, +-r dt); |delta_k - delta_{k-1}| <= r dt
    holds exactly in floating point: a rounded overshoot is stepped back one ulp at a time
    (docs/actuator.md)."""

    def __init__(self, p):
        self.r = p["max_rate_radps"]
        self.out = p["initial_output_rad"]
        self.status = 0

    def step(self, u, t, dt):
        max_step = self.r * dt
        prev = self.out
        change = u - prev
        self.status = 0
        if change > max_step:
            self.status = RATE_LIMITED
            out = prev + max_step
            while out - prev > max_step:
                out = math.nextafter(out, -math.inf)
        elif change < -max_step:
            self.status = RATE_LIMITED
            out = prev - max_step
            while out - prev < -max_step:
                out = math.nextafter(out, math.inf)
        else:
            # from the C++ because the docs do not say: within the limit the output is u itself,
            # not delta_{k-1} + (u - delta_{k-1}) (which can differ from u in the last bit)
            # (actuator/src/stages.cpp; now in docs/actuator.md).
            out = u
        self.out = out
        return out


class FirstOrderLag:
    """tau delta' + delta = u, exact zero-order-hold discretisation
    delta_k = delta_{k-1} + (1 - e^{-dt/tau}) (u_k - delta_{k-1}), gain as -expm1(-dt/tau)."""

    def __init__(self, p):
        self.tau = p["time_constant_s"]
        self.out = p["initial_output_rad"]
        self.status = 0

    def step(self, u, t, dt):
        gain = -math.expm1(-dt / self.tau)
        self.out = self.out + gain * (u - self.out)
        return self.out


def make_stage(name, scenario):
    if name == "dead_zone":
        return DeadZone(scenario.dead_zone)
    if name == "backlash":
        return Backlash(scenario.backlash)
    if name == "general_form":
        return GeneralForm(scenario.general_form)
    if name == "saturation":
        return Saturation(scenario.saturation)
    if name == "rate_limit":
        return RateLimit(scenario.rate_limit)
    if name == "lag":
        return FirstOrderLag(scenario.lag)
    raise ValueError("unknown actuator stage %r" % name)


class Chain:
    def __init__(self, scenario):
        self.stages = [make_stage(n, scenario) for n in scenario.actuator_chain]

    def step(self, u, t, dt):
        for s in self.stages:
            u = s.step(u, t, dt)
        return u

    @property
    def status(self):
        bits = 0
        for s in self.stages:
            bits |= s.status
        return bits
