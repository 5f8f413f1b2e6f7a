#!/usr/bin/env bash
# Regenerates docs/figures/dashboard.png (the README's screenshot of hil-monitor serve): the browser
# test (ctest monitor.dashboard) with HIL_DASHBOARD_FIGURE set, in a private network namespace. The
# picture is the page 12 s into a live Example 9 run (HIL_DASHBOARD_FIGURE_AT_T to change it).
#   bash tests/monitor/dashboard_figure.sh [BUILD_DIR]      (default: build; run as root, for unshare)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
mkdir -p "$root/docs/figures"
export HIL_DASHBOARD_FIGURE="$root/docs/figures/dashboard.png"
unshare -n bash -c 'ip link set lo up && ctest --test-dir "$0" -R "^monitor\.dashboard$" --output-on-failure' "$build"
echo "wrote $HIL_DASHBOARD_FIGURE"
