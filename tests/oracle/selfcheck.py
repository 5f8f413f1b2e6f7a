#!/usr/bin/env python3
"""Checks of the oracle model itself against numbers stated by the paper, the reference coefficients and the
project's docs (not against the C++): the substitute aircraft's f0..f6, trim and short period
(docs/plant.md tables), RK4's order, std::mt19937_64's standard check value, the noise RMS, the
Nussbaum gain, the RBF node layout, and the actuator examples of docs/actuator.md.

Usage: selfcheck.py [--hil-sim PATH]   (with hil-sim: also the aircraft preset's SI values as the
                                        C++ loader writes them, against the conversion here)
Exit 0 all checks pass, 1 a check failed, 2 bad usage.
"""
import math
import os
import subprocess
import sys
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
from hil_oracle import actuator as act  # noqa: E402
from hil_oracle import controller as ctl  # noqa: E402
from hil_oracle import plant as plt  # noqa: E402

failures = []


def check(name, ok, detail=""):
    print("%-4s %s%s" % ("ok" if ok else "FAIL", name, (": " + detail) if detail else ""))
    if not ok:
        failures.append(name)


def stevens_transport_si():
    """docs/plant.md "Data set": Stevens, Lewis & Johnson medium transport, flaps and gear down,
    converted here with the exact factors the doc lists."""
    ft = 0.3048
    lbf = 0.45359237 * 9.80665
    slug = lbf / ft
    deg = math.pi / 180.0
    return {
        "wing_area_m2": 2170.0 * ft * ft, "mean_chord_m": 17.5 * ft, "mass_kg": 5.0e3 * slug,
        "pitch_inertia_kgm2": 4.1e6 * slug * ft * ft, "airspeed_mps": 70.0,
        "air_density_kgpm3": 1.222, "thrust_n": 95.7e3, "gravity_mps2": 9.80665, "cl0": 1.0,
        "cl_alpha_per_rad": 0.085 / deg, "cm0": -0.20 - 0.05, "cm_alpha_per_rad": -0.022 / deg,
        "cm_q_per_rad": -16.0, "cm_delta_per_rad": -0.016 / deg,
        "elevator_sign": "nose-up-positive",
    }


def main(argv):
    hil_sim = None
    if argv[:1] == ["--hil-sim"] and len(argv) == 2:
        hil_sim = argv[1]
    elif argv:
        print(__doc__, file=sys.stderr)
        return 2

    a = stevens_transport_si()
    f = plt.coefficients(a)
    # docs/plant.md "Derived coefficients" (6 printed decimals) and the reference values (3 decimals).
    table = {"f0": -0.144789, "f1": -0.353053, "f2": -0.730029, "f3": 0.530930, "f4": 0.140095,
             "f5": 0.594214, "f6": -0.118165}
    notes = {"f0": -0.145, "f1": -0.353, "f2": -0.730, "f3": 0.531, "f4": 0.140, "f5": 0.594,
             "f6": -0.118}
    for k in table:
        check("coefficient %s = %.6f (docs/plant.md %.6f, reference %.3f)" %
              (k, f[k], table[k], notes[k]),
              abs(f[k] - table[k]) <= 5e-7 and abs(f[k] - notes[k]) <= 5e-4)
    a_ted = dict(a, elevator_sign="trailing-edge-down-positive")
    check("trailing-edge-down-positive flips f3 only",
          plt.coefficients(a_ted)["f3"] == -f["f3"] and
          all(plt.coefficients(a_ted)[k] == f[k] for k in f if k != "f3"))

    # Trim table of docs/plant.md.
    for g_deg, al_deg, de_deg in ((-3.0, 2.0961, 18.507), (0.0, 2.1146, 18.533),
                                  (3.0, 2.0961, 18.507)):
        al, th, de = plt.trim(f, math.radians(g_deg))
        check("trim at gamma %+.0f deg: alpha %.4f deg, delta %.3f deg" %
              (g_deg, math.degrees(al), math.degrees(de)),
              abs(math.degrees(al) - al_deg) < 5e-5 and abs(math.degrees(de) - de_deg) < 5e-4)
        p0 = plt.Plant(f, plt.Disturbance([]), plt.Disturbance([]), (math.radians(g_deg), th, 0.0))
        r = p0.rhs(0.0, p0.x, de)
        check("eq. (1) residual at that trim <= 1e-15", max(abs(v) for v in r) <= 1e-15,
              "%.1e" % max(abs(v) for v in r))

    # Short period at gamma = 0 from the Jacobian of eq. (1) (docs/plant.md).
    A = np.array([[-f["f5"], f["f5"], 0.0], [0.0, 0.0, 1.0], [-f["f2"], f["f2"], f["f1"]]])
    lam = [z for z in np.linalg.eigvals(A) if z.imag > 0][0]
    wn, zeta = abs(lam), -lam.real / abs(lam)
    check("short period at gamma 0: wn %.5f rad/s, zeta %.5f (docs: 0.96944, 0.48856)" % (wn, zeta),
          abs(wn - 0.96944) < 5e-6 and abs(zeta - 0.48856) < 5e-6)

    # RK4 is 4th order: error ratio ~16 when dt halves (docs/plant.md "Integration").
    comps = [{"kind": "sinusoid", "amplitude": 0.02, "frequency_radps": 2.0, "phase_rad": 0.0},
             {"kind": "sinusoid", "amplitude": 0.05, "frequency_radps": 1.0,
              "phase_rad": math.pi / 2}]
    al0, th0, de0 = plt.trim(f, 0.0)

    def run(dt, substeps):
        p = plt.Plant(f, plt.Disturbance(comps), plt.Disturbance(comps[1:]),
                      (0.01, th0 + 0.02, 0.0), substeps)
        n = int(round(4.0 / dt))
        for k in range(n):
            p.step(k * dt, dt, de0)
        return p.x[0]

    ref = run(0.05, 64)
    e1, e2 = abs(run(0.1, 1) - ref), abs(run(0.05, 1) - ref)
    check("RK4 order: error ratio dt 0.1 -> 0.05 is %.1f (4th order: ~16)" % (e1 / e2),
          13.0 < e1 / e2 < 19.0)

    # std::mt19937_64: the 10000th output of a default-seeded engine is 9981545732273789042
    # ([rand.predef] of the C++ standard).
    rng = plt.MT19937_64(5489)
    for _ in range(9999):
        rng()
    check("mt19937_64 check value", rng() == 9981545732273789042)

    # Noise: RMS = |A|, mean ~ 0 (docs/plant.md: over 1000 s, B = 1 Hz, N = 64).
    d = plt.Disturbance([{"kind": "noise", "amplitude": 0.3, "bandwidth_hz": 1.0, "seed": 1,
                          "noise_components": 64}])
    t = np.arange(0.0, 1000.0, 0.01)
    v = np.zeros_like(t)
    for amp, w, phi in d.multisine:
        v += amp * np.sin(w * t + phi)
    freqs = [w / (2 * math.pi) for _, w, _ in d.multisine]
    cells_ok = all(i / 64 < fr <= (i + 1) / 64 for i, fr in enumerate(freqs))
    rms = math.sqrt(float(np.mean(v * v)))
    check("noise: one frequency per cell of (0, B]", cells_ok)
    check("noise: RMS/A - 1 = %.2f %% over 1000 s (docs: worst 0.58 %% over 30 seeds)" %
          (100 * (rms / 0.3 - 1)), abs(rms / 0.3 - 1) < 0.0058)
    check("noise: value(t) is the table's sum", abs(d.value(12.345) - sum(
        amp * math.sin(w * 12.345 + phi) for amp, w, phi in d.multisine)) < 1e-15)

    # Nussbaum gain (docs/controller.md, nussbaum.hpp): N(0) = 1, N(1) = 0, N(2) = -e^4, <0 on (1,3).
    check("N(0) = 1, N(1) ~ 0, N(2) = -e^4",
          ctl.nussbaum(0.0) == 1.0 and abs(ctl.nussbaum(1.0)) < 1e-15 and
          abs(ctl.nussbaum(2.0) + math.exp(4.0)) < 1e-12)
    check("N < 0 on (1, 3), > 0 on (3, 5)",
          all(ctl.nussbaum(z) < 0 for z in np.linspace(1.01, 2.99, 50)) and
          all(ctl.nussbaum(z) > 0 for z in np.linspace(3.01, 4.99, 50)))
    check("N overflows to an infinity, not an exception", math.isinf(ctl.nussbaum(30.0)))

    # RBF layout (docs/controller.md): 3, 9, 27 nodes; node 13 of network 3 is the origin, node 26
    # is (4, 4, 4); the last axis varies fastest; Phi at a centre is 1, e^{-16/4} one grid step away.
    nets = [ctl.RbfNetwork(n, 3, -4.0, 4.0, 2.0) for n in (1, 2, 3)]
    check("RBF sizes 3, 9, 27", [n.size for n in nets] == [3, 9, 27])
    c3 = nets[2].centres
    check("RBF node 13 = origin, node 26 = (4,4,4), node 1 = (-4,-4,0)",
          list(c3[13]) == [0, 0, 0] and list(c3[26]) == [4, 4, 4] and list(c3[1]) == [-4, -4, 0])
    phi = nets[2].phi([0.0, 0.0, 0.0])
    check("Phi(origin): 1 at node 13, e^-4 at its neighbours",
          phi[13] == 1.0 and abs(phi[12] - math.exp(-4.0)) < 1e-17)

    # Actuator examples of docs/actuator.md.
    class S:  # a minimal scenario for the chain
        pass
    s = S()
    s.dead_zone = {"slope_right": 1.2, "slope_left": 1.2, "break_right_rad": 0.35,
                   "break_left_rad": 0.35}
    s.saturation = {"min_rad": -0.2, "max_rad": 0.2}
    s.actuator_chain = ["dead_zone", "saturation"]
    c = act.Chain(s)
    out = c.step(0.6, 0.0, 0.001)
    check("dead zone -> saturation(+-0.2): u = 0.6 -> 0.2, saturated",
          out == 0.2 and c.status == act.SATURATED)
    s.actuator_chain = ["saturation", "dead_zone"]
    c = act.Chain(s)
    out = c.step(0.6, 0.0, 0.001)
    check("saturation(+-0.2) -> dead zone: u = 0.6 -> 0, in dead band (and saturated)",
          out == 0.0 and c.status == act.IN_DEAD_BAND | act.SATURATED)
    dz = act.DeadZone(s.dead_zone)
    check("eq. (48) at u = 0.35: 0 on the outer branch (flag clear), 1.2 (u - 0.35) beyond",
          dz.step(0.35, 0, 0) == 0.0 and dz.status == 0 and
          abs(dz.step(0.5, 0, 0) - 1.2 * 0.15) < 1e-16 and dz.step(-0.34, 0, 0) == 0.0 and
          dz.status == act.IN_DEAD_BAND)
    # Backlash (49): after a reversal the output holds for a command travel of B_r - B_l, and the
    # modelling error of (6) stays within k max(|B_r|, |B_l|) (docs: 0.020942, tight).
    bp = {"slope": 1.2, "right_rad": 1 / 57.3, "left_rad": -1 / 57.3, "initial_output_rad": 0.0}
    bl = act.Backlash(bp)
    for u in np.linspace(0.0, 0.2, 201):
        bl.step(float(u), 0, 0)
    top = bl.out
    held = 0
    for u in np.arange(0.2, 0.1, -1e-5):
        if bl.step(float(u), 0, 0) == top:
            held += 1
        else:
            break
    travel = held * 1e-5
    check("backlash holds for a reversal travel of B_r - B_l = %.6f (%.6f)" % (2 / 57.3, travel),
          abs(travel - 2 / 57.3) <= 2e-5)
    bl = act.Backlash(bp)
    eps = 0.0
    for k in range(60000):
        tt = k * 0.001
        u = 0.3 * math.sin(tt) + 0.05 * math.sin(7.3 * tt)
        eps = max(eps, abs(bl.step(u, tt, 0.001) - 1.2 * u))
    check("backlash eq. (6) error max %.6f <= bound %.6f" % (eps, 1.2 / 57.3),
          eps <= 1.2 / 57.3 + 1e-15 and eps > 1.2 / 57.3 - 1e-5)
    rl = act.RateLimit({"max_rate_radps": math.radians(60.0), "initial_output_rad": 0.0})
    prev, worst = 0.0, 0.0
    for k in range(1000):
        o = rl.step(0.3 + 0.1 * math.sin(k), 0, 0.001)
        worst = max(worst, abs(o - prev))
        prev = o
    check("rate limit |delta_k - delta_k-1| <= r dt exactly", worst <= math.radians(60.0) * 0.001)
    lag = act.FirstOrderLag({"time_constant_s": 0.05, "initial_output_rad": 0.0})
    for k in range(100):
        lag.step(1.0, 0, 0.001)
    check("lag: step response at 0.1 s = 1 - e^-2", abs(lag.out - (1 - math.exp(-2.0))) < 1e-14)

    if hil_sim:
        scen = os.path.join(HERE, "..", "..", "scenarios", "example9-deadzone.toml")
        p = subprocess.run([hil_sim, scen, "--check", "--log-level", "warn"], capture_output=True,
                           text=True)
        if p.returncode != 0:
            print("selfcheck.py: hil-sim --check failed: %s" % p.stderr, file=sys.stderr)
            return 2
        preset = tomllib.loads(p.stdout)["aircraft"]
        for k, v in a.items():
            if k == "elevator_sign":
                continue
            check("preset %s = %r (from the source data here: %r)" % (k, preset[k], v),
                  abs(preset[k] - v) <= 1e-15 * abs(v))
        # The controllers' model values the loader fills in when a file does not set them
        # (docs/scenario-format.md: from the aircraft data without aircraft.scale). None of the
        # shipped scenarios sets them; compare.py takes them from the canonical file, so check here.
        files = []
        for sdir in (os.path.join(HERE, "..", "..", "scenarios"), os.path.join(HERE, "scenarios")):
            files += [os.path.join(sdir, n) for n in sorted(os.listdir(sdir)) if n.endswith(".toml")]
        for path in files:
            name = os.path.basename(path)
            p = subprocess.run([hil_sim, path, "--check", "--log-level", "warn"],
                               capture_output=True, text=True)
            doc = tomllib.loads(p.stdout)
            fn = plt.coefficients(dict(doc["aircraft"]))
            c = doc["controller"]
            got = (c["dsc"]["f5_nominal_per_s"], c["dsc"]["f3_nominal_per_s2"],
                   c["pid"]["f5_nominal_per_s"])
            check("%s: nominal f5, f3, pid f5 = %r from the unscaled aircraft" % (name, got),
                  abs(got[0] - fn["f5"]) <= 1e-15 * abs(fn["f5"]) and
                  abs(got[1] - fn["f3"]) <= 1e-15 * abs(fn["f3"]) and
                  abs(got[2] - fn["f5"]) <= 1e-15 * abs(fn["f5"]))

    print("selfcheck: %d failure(s)" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
