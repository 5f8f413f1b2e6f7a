"""The closed loop of one run and the per-core replays against a recorded timeseries.csv.

Per-step schedule (docs/metrics.md "timeseries.csv", docs/lockstep.md): at step k the plant
reports x(t_k); the controller computes u_k from it and gamma_d(t_k); the actuator computes delta_k
from u_k; the plant integrates eq. (1) over [t_k, t_k + dt] holding delta_k. Row k of the CSV is
x(t_k), u_k, delta_k.
"""
import collections
import csv
import math

import numpy as np

from . import actuator as act
from . import controller as ctl
from . import plant as plt

# The CSV columns the model produces (docs/metrics.md), besides step and t_s.
COLUMNS = ["gamma_d_rad", "gamma_rad", "theta_rad", "q_radps", "alpha_rad", "u_rad", "delta_rad",
           "e1_rad", "e2_rad", "e3_radps", "alpha1_rad", "alpha2_radps", "alpha2f_rad",
           "alpha3f_radps", "zeta", "nussbaum", "delta_hat1", "delta_hat2", "delta_hat3",
           "w1_norm", "w2_norm", "w3_norm", "d_w_radps", "d_n_radps2", "guard_flags",
           "actuator_status"]
_DIAG = {"e1_rad": "e1", "e2_rad": "e2", "e3_radps": "e3", "alpha1_rad": "alpha1",
         "alpha2_radps": "alpha2", "alpha2f_rad": "alpha2f", "alpha3f_radps": "alpha3f",
         "zeta": "zeta", "nussbaum": "nussbaum", "delta_hat1": "delta_hat1",
         "delta_hat2": "delta_hat2", "delta_hat3": "delta_hat3", "w1_norm": "w1_norm",
         "w2_norm": "w2_norm", "w3_norm": "w3_norm"}


class DelayLine:
    """A link delayed by n steps: the value put in at step k comes out at step k + n.
    from the C++ because the docs do not say: before step n the link gives 0
    (sim/include/hil/sim/delay_line.hpp; now in docs/actuator.md "Chain")."""

    def __init__(self, n):
        self.buf = collections.deque([0.0] * n)
        self.n = n

    def pass_(self, v):
        if self.n == 0:
            return v
        self.buf.append(v)
        return self.buf.popleft()


def initial_state(sc, f_true):
    if sc.initial_trim:
        # from the C++ because the docs do not say which coefficients: the trim is that of the
        # plant as simulated (aircraft.scale applied), q = 0 (scenario/src/scenario_factories.cpp; now
        # in docs/plant.md "Integration").
        _, theta, _ = plt.trim(f_true, sc.initial_gamma_rad)
        return (sc.initial_gamma_rad, theta, 0.0)
    return (sc.initial_gamma_rad, sc.initial_theta_rad, sc.initial_q_radps)


def stabiliser_incidence(sc):
    if sc.stabiliser_trim:
        return plt.stabiliser_trim_incidence(sc.aircraft, sc.aero_scale, sc.initial_gamma_rad)
    return sc.stabiliser_incidence_rad


def make_plant(sc):
    f_true = plt.coefficients(sc.aircraft, sc.aero_scale, stabiliser_incidence(sc))
    d_w, d_n = plt.Disturbance(sc.d_w), plt.Disturbance(sc.d_n)
    return plt.Plant(f_true, d_w, d_n, initial_state(sc, f_true), sc.rk4_substeps)


def runaway(x):
    # docs/metrics.md `end_reason`: plant state non-finite or |gamma|, |theta| > 90 deg.
    g, th, q = x
    return (not (math.isfinite(g) and math.isfinite(th) and math.isfinite(q))
            or abs(g) > math.pi / 2 or abs(th) > math.pi / 2)


def closed_loop(sc, steps=None):
    """Runs the scenario. Returns (columns as numpy arrays, end reason)."""
    plant = make_plant(sc)
    chain = act.Chain(sc)
    law = ctl.make(sc)
    cmd_link = DelayLine(sc.command_delay_steps)
    out_link = DelayLine(sc.output_delay_steps)
    n = sc.steps if steps is None else min(steps, sc.steps)
    rows = {c: [] for c in COLUMNS}
    dt = sc.dt_s
    reason = "completed"
    for k in range(n):
        t = sc.step_time_s(k)
        x = plant.x
        if runaway(x):
            reason = "diverged at step %d" % k
            break
        ref = ctl.reference(sc.reference, t)
        u, gflags = law.step(t, x[0], x[1], x[2], ref, dt)
        delta = chain.step(cmd_link.pass_(u), t, dt)
        delta_held = out_link.pass_(delta)
        rows["gamma_d_rad"].append(ref[0])
        rows["gamma_rad"].append(x[0])
        rows["theta_rad"].append(x[1])
        rows["q_radps"].append(x[2])
        rows["alpha_rad"].append(x[1] - x[0])
        rows["u_rad"].append(u)
        rows["delta_rad"].append(delta_held)
        for col, key in _DIAG.items():
            rows[col].append(law.diag[key])
        rows["d_w_radps"].append(plant.d_w.value(t))
        rows["d_n_radps2"].append(plant.d_n.value(t))
        rows["guard_flags"].append(gflags)
        rows["actuator_status"].append(chain.status)
        plant.step(t, dt, delta_held)
    return {c: np.array(v, dtype=float) for c, v in rows.items()}, reason


def read_csv(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        data = [[float(v) for v in row] for row in r if row]
    arr = np.array(data, dtype=float).reshape(-1, len(header))
    return {h: arr[:, i] for i, h in enumerate(header)}


def replay_plant(sc, rec):
    """Plant alone: from each recorded x(t_k) and delta_k one step of RK4 gives x(t_{k+1}), to be
    compared with row k + 1; plus row 0 (the initial state), the reference and the disturbance
    columns, all of which depend on the plant and reference models only."""
    plant = make_plant(sc)
    n = len(rec["step"])
    out = {c: np.full(n, np.nan) for c in ("gamma_rad", "theta_rad", "q_radps", "alpha_rad",
                                           "gamma_d_rad", "d_w_radps", "d_n_radps2")}
    x0 = plant.x
    out["gamma_rad"][0], out["theta_rad"][0], out["q_radps"][0] = x0
    g, th, q, de = rec["gamma_rad"], rec["theta_rad"], rec["q_radps"], rec["delta_rad"]
    for k in range(n):
        t = sc.step_time_s(k)
        out["gamma_d_rad"][k] = ctl.reference(sc.reference, t)[0]
        out["d_w_radps"][k] = plant.d_w.value(t)
        out["d_n_radps2"][k] = plant.d_n.value(t)
        out["alpha_rad"][k] = th[k] - g[k]
        if k + 1 < n:
            x1 = plant.step(t, sc.dt_s, float(de[k]), x=(float(g[k]), float(th[k]), float(q[k])))
            out["gamma_rad"][k + 1], out["theta_rad"][k + 1], out["q_radps"][k + 1] = x1
    return out


def replay_actuator(sc, rec):
    """Actuator chain alone, driven by the recorded commands u_k (through the link delays)."""
    chain = act.Chain(sc)
    cmd_link = DelayLine(sc.command_delay_steps)
    out_link = DelayLine(sc.output_delay_steps)
    n = len(rec["step"])
    out = {"delta_rad": np.zeros(n), "actuator_status": np.zeros(n)}
    for k in range(n):
        t = sc.step_time_s(k)
        out["delta_rad"][k] = out_link.pass_(chain.step(cmd_link.pass_(float(rec["u_rad"][k])), t,
                                                        sc.dt_s))
        out["actuator_status"][k] = chain.status
    return out


def replay_controller(sc, rec):
    """Controller alone, driven by the recorded measurements x(t_k); its own states are integrated
    by this model from those inputs."""
    law = ctl.make(sc)
    n = len(rec["step"])
    cols = ["u_rad", "guard_flags"] + list(_DIAG)
    out = {c: np.zeros(n) for c in cols}
    for k in range(n):
        t = sc.step_time_s(k)
        ref = ctl.reference(sc.reference, t)
        u, flags = law.step(t, float(rec["gamma_rad"][k]), float(rec["theta_rad"][k]),
                            float(rec["q_radps"][k]), ref, sc.dt_s)
        out["u_rad"][k] = u
        out["guard_flags"][k] = flags
        for col, key in _DIAG.items():
            out[col][k] = law.diag[key]
    return out
