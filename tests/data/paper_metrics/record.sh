#!/usr/bin/env bash
# Record the paper metrics of the current code into DIR (default: a new temporary folder):
# f16-sitl offline on truth (uncertainties on, off, baseline), on the EKF with seed 1, and
# the SITL pair's --compare. Then: python tests/data/paper_metrics/compare.py before DIR
set -euo pipefail
out="${1:-$(mktemp -d)}"
mkdir -p "$out"
export CI=1 RERUN_TELEMETRY_ENABLED=0
f16-sitl offline --quiet --json "$out/truth_on.json" >/dev/null
f16-sitl offline --quiet --uncertainty off --json "$out/truth_off.json" >/dev/null
f16-sitl offline --quiet --controller baseline --json "$out/truth_baseline.json" >/dev/null
f16-sitl offline --quiet --estimator ekf --seed 1 --json "$out/ekf_seed1.json" >/dev/null
run="$(mktemp -d)/paper"
f16-sitl run --scenario paper --compare --out "$run" --quiet >/dev/null
cp "$run/metrics.json" "$out/compare_metrics.json"
cp "$run/metrics_table.json" "$out/compare_metrics_table.json"
echo "$out"
