"""hil_oracle: an independent Python reference model of the testbench (issue 12).

Written from Lv et al. (2016) and the project's docs (docs/plant.md, docs/actuator.md,
docs/controller.md, docs/conventions.md, docs/scenario-format.md, docs/metrics.md), not translated
from the C++ cores. Where a convention is not in the paper or the docs it was read from the C++ and
the place says so in a comment beginning "from the C++ because the docs do not say".

Modules: scenario (the canonical scenario.toml in SI units), plant (eq. (1), f0..f6, trim,
disturbances, RK4), actuator (eqs. (2), (3), (5), saturation, rate limit, lag, chain), controller
(reference, scheme 1, scheme 2, PID cascade, command guard), sim (the closed loop and the per-core
replays against a recorded timeseries.csv).
"""
