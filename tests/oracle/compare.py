#!/usr/bin/env python3
"""Oracle check (issue 12): run hil-sim on a scenario, run the independent Python model
(tests/oracle/hil_oracle) on the same canonical scenario, compare every step.

Usage: compare.py SCENARIO [--hil-sim PATH] [--set KEY=VALUE]... [--inject KEY=VALUE]...
                  [--free-run-tol COLUMN=ATOL]... [--nudge KEY] [--keep DIR] [--quiet]

Four comparisons, every row of timeseries.csv (tests/oracle/README.md):
  free        the Python closed loop on its own against the C++ run (every column)
  plant       one RK4 step of eq. (1) from each recorded x(t_k), delta_k against x(t_{k+1}); the
              initial state, gamma_d, d_w, d_n
  actuator    the Python actuator chain driven by the recorded u_k against delta_k, status
  controller  the Python control law driven by the recorded x(t_k) against u_k, guard flags and
              the adaptive internals
A column passes if |python - c++| <= atol * max(1, |c++|) on every step (atol = 1e-9 unless
--free-run-tol or the built-in table for an ill-conditioned scenario says otherwise; integer
columns must then match exactly).

--set KEY=VALUE     passed to hil-sim; it lands in the canonical scenario, so both sides see it.
--inject KEY=VALUE  passed to hil-sim only: the Python model runs the scenario without it (a
                    simulated regression in the C++; the negative tests use it).
--nudge KEY         also run hil-sim with KEY moved by one ulp and print the C++'s own difference
                    (how well-conditioned the free run is).
Exit status: 0 every comparison within tolerance, 1 a mismatch, 2 bad usage or a failure to run.
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.dont_write_bytecode = True  # no __pycache__ in the source tree

DEFAULT_ATOL = 1e-9
INTEGER_COLUMNS = ("guard_flags", "actuator_status")

# Free runs that are ill-conditioned: a change of one ulp in one gain moves the C++ run itself by
# more than 1e-9 (measured with --nudge, tests/oracle/README.md). The Python closed loop cannot agree
# with the C++ better than the C++ agrees with itself, so these columns get the tolerances below in
# the free run (about 10x the C++'s own one-ulp sensitivity); u, delta, the flags and the status
# switch between the guard limits in the chattering phase (t ~ 4.8 s) and are reported only. The
# replays, which cannot amplify a difference, keep 1e-9 on every column.
ILL_CONDITIONED_FREE_RUN = {
    ("example9-deadzone", "scheme1"): {
        "gamma_rad": 1e-6, "theta_rad": 1e-5, "alpha_rad": 1e-5, "q_radps": 3e-3,
        "e1_rad": 1e-6, "e2_rad": 1e-5, "e3_radps": 3e-3, "alpha1_rad": 1e-5,
        "alpha2_radps": 1e-4, "alpha2f_rad": 1e-5, "alpha3f_radps": 1e-4, "zeta": 1e-5,
        "nussbaum": 1e-5, "delta_hat1": 1e-6, "delta_hat2": 1e-5, "delta_hat3": 1e-5,
        "w1_norm": 1e-6, "w2_norm": 1e-5, "w3_norm": 1e-5,
        "u_rad": math.inf, "delta_rad": math.inf, "guard_flags": math.inf,
        "actuator_status": math.inf,
    },
}


class UsageError(Exception):
    pass


def key_value(text):
    if "=" not in text:
        raise argparse.ArgumentTypeError("expected KEY=VALUE, got %r" % text)
    return text


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario")
    default_sim = os.environ.get("HIL_SIM", os.path.join(HERE, "..", "..", "build", "bin",
                                                         "hil-sim"))
    ap.add_argument("--hil-sim", default=default_sim, help="hil-sim executable")
    ap.add_argument("--set", action="append", default=[], type=key_value, dest="sets")
    ap.add_argument("--inject", action="append", default=[], type=key_value)
    ap.add_argument("--free-run-tol", action="append", default=[], type=key_value)
    ap.add_argument("--nudge", default=None)
    ap.add_argument("--keep", default=None, help="keep the hil-sim run folder here")
    ap.add_argument("--quiet", action="store_true", help="print failing columns only")

    try:
        return ap.parse_args(argv)
    except SystemExit as e:
        if e.code == 0:  # --help
            raise
        raise UsageError("bad command line") from e


def run_hil_sim(exe, scenario, out_dir, sets):
    cmd = [exe, scenario, "--out", out_dir, "--no-figures", "--log-level", "warn"]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 1):
        raise UsageError("hil-sim exited %d:\n%s%s" % (p.returncode, p.stdout, p.stderr))
    if not os.path.exists(os.path.join(out_dir, "timeseries.csv")):
        raise UsageError("hil-sim wrote no timeseries.csv:\n%s%s" % (p.stdout, p.stderr))
    return p.returncode


def canonical_text(exe, scenario, sets):
    cmd = [exe, scenario, "--check", "--log-level", "warn"]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise UsageError("hil-sim --check exited %d:\n%s" % (p.returncode, p.stderr))
    return p.stdout


def diff(a, b):
    """|a - b| per step; equal non-finite values (inf == inf, nan and nan) count as 0."""
    import numpy as np
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    with np.errstate(invalid="ignore"):
        d = np.abs(a - b)
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    d = np.where(same, 0.0, d)
    return np.nan_to_num(d, nan=math.inf)


def compare(mode, got, rec, tols, results, nudged=None):
    import numpy as np
    for col, values in got.items():
        ref = rec[col]
        n = min(len(values), len(ref))
        d = diff(values, ref)
        atol = tols.get(col, DEFAULT_ATOL)
        if col in INTEGER_COLUMNS and atol == DEFAULT_ATOL:
            ok_steps = d == 0.0
        else:
            with np.errstate(invalid="ignore"):
                scale = np.maximum(1.0, np.nan_to_num(np.abs(ref[:n]), nan=1.0, posinf=1.0))
            ok_steps = d <= atol * scale
        k = int(np.argmax(d)) if n else 0
        worst = float(d[k]) if n else 0.0
        bad = np.flatnonzero(~ok_steps)
        first_bad = int(bad[0]) if len(bad) else None
        selfd = None
        if nudged is not None and col in nudged:
            selfd = float(np.max(diff(nudged[col], ref))) if n else 0.0
        results.append((mode, col, worst, k, atol, first_bad, selfd))


def main(argv):
    args = parse_args(argv)
    try:
        import numpy  # noqa: F401
    except ImportError:
        raise UsageError("%s has no numpy (Debian: apt-get install python3-numpy; the python3 on "
                         "PATH may be another interpreter, try /usr/bin/python3)" % sys.executable)
    from hil_oracle import scenario as scn
    from hil_oracle import sim

    if not os.path.isfile(args.scenario):
        raise UsageError("no such scenario file: %s" % args.scenario)
    if not os.access(args.hil_sim, os.X_OK):
        raise UsageError("hil-sim not executable: %s (use --hil-sim or HIL_SIM)" % args.hil_sim)
    extra_tol = {}
    for kv in args.free_run_tol:
        k, v = kv.split("=", 1)
        extra_tol[k] = float(v)

    tmp = tempfile.TemporaryDirectory(prefix="hil-oracle-")
    out_dir = args.keep or os.path.join(tmp.name, "run")
    os.makedirs(out_dir, exist_ok=True)
    t0 = time.monotonic()
    rc = run_hil_sim(args.hil_sim, args.scenario, out_dir, args.sets + args.inject)
    t_cxx = time.monotonic() - t0
    if args.inject:
        sc = scn.loads(canonical_text(args.hil_sim, args.scenario, args.sets))
        print("oracle: --inject %s given to hil-sim only" % " ".join(args.inject))
    else:
        sc = scn.load(os.path.join(out_dir, "scenario.toml"))
    rec = sim.read_csv(os.path.join(out_dir, "timeseries.csv"))
    nrec = len(rec["step"])

    nudged = None
    if args.nudge:
        with open(os.path.join(out_dir, "scenario.toml"), "rb") as f:
            doc = tomllib.load(f)
        node = doc
        for part in args.nudge.split("."):
            node = node[part] if isinstance(node, dict) else None
        if not isinstance(node, float):
            raise UsageError("--nudge %s: not a real-valued key" % args.nudge)
        value = repr(math.nextafter(node, math.inf))
        ndir = os.path.join(tmp.name, "nudged")
        run_hil_sim(args.hil_sim, args.scenario, ndir, args.sets + args.inject +
                    ["%s=%s" % (args.nudge, value)])
        nudged = sim.read_csv(os.path.join(ndir, "timeseries.csv"))

    free_tol = dict(ILL_CONDITIONED_FREE_RUN.get((sc.name, sc.law), {}))
    free_tol.update(extra_tol)
    results = []
    t0 = time.monotonic()
    free, reason = sim.closed_loop(sc)
    t_free = time.monotonic() - t0
    compare("free", free, rec, free_tol, results, nudged)
    t0 = time.monotonic()
    compare("plant", sim.replay_plant(sc, rec), rec, {}, results)
    compare("actuator", sim.replay_actuator(sc, rec), rec, {}, results)
    compare("controller", sim.replay_controller(sc, rec), rec, {}, results)
    t_replay = time.monotonic() - t0

    nfree = len(free["gamma_rad"])
    print("oracle: scenario %s, law %s, chain %s, %d steps of %g s" %
          (sc.name, sc.law, sc.actuator_chain, sc.steps, sc.dt_s))
    print("oracle: hil-sim exit %d, %d rows (%.2f s); Python free run %d rows, %s (%.2f s); "
          "replays %.2f s" % (rc, nrec, t_cxx, nfree, reason, t_free, t_replay))
    if (sc.name, sc.law) in ILL_CONDITIONED_FREE_RUN:
        print("oracle: %s has an ill-conditioned free run: free-run tolerances from the table in "
              "compare.py (README.md)" % sc.name)
    failed = []
    if nfree != nrec:
        failed.append("free run length: Python %d rows, C++ %d rows" % (nfree, nrec))
    hdr = "%-10s %-16s %12s %7s %9s  %s" % ("mode", "column", "max |diff|", "step", "tol",
                                             "verdict")
    if nudged is not None:
        hdr += "   c++ vs c++ (1 ulp on %s)" % args.nudge
    print(hdr)
    for mode, col, worst, k, atol, first_bad, selfd in results:
        verdict = "ok" if first_bad is None else "MISMATCH (first at step %d)" % first_bad
        if first_bad is not None:
            failed.append("%s %s" % (mode, col))
        if args.quiet and first_bad is None:
            continue
        line = "%-10s %-16s %12.3e %7d %9.0e  %s" % (mode, col, worst, k, atol, verdict)
        if selfd is not None:
            line += "   %.3e" % selfd
        print(line)
    if failed:
        print("oracle: MISMATCH in %d comparison(s): %s" % (len(failed), ", ".join(failed)))
        return 1
    print("oracle: all %d comparisons within tolerance" % len(results))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except UsageError as e:
        print("compare.py: %s" % e, file=sys.stderr)
        sys.exit(2)
    except Exception:  # an internal error must not look like a detected mismatch (exit 1)
        traceback.print_exc()
        sys.exit(2)
