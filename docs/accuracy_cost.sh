#!/usr/bin/env bash
# Regenerate every study of docs/accuracy-cost.md (resumable: finished runs are skipped; --force to redo).
# Each study writes runs/study_<case>/study.{csv,md,png}; the tables in the doc are those study.md files.
# Cost here (1 thread, loaded 2-core machine): about 1 h for the gate, a few minutes for the others.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="${JOBS:-1}"
sphcouple study taylor_green --dx 0.05 0.025 0.0125 0.00625 --option no-diffusion=off,on --out runs/study_taylor_green --jobs "$jobs" "$@"
sphcouple study poiseuille --dx 0.1 0.05 0.025 0.0125 --out runs/study_poiseuille --jobs "$jobs" "$@"
sphcouple study channel --dx 0.1 0.05 0.025 --out runs/study_channel --jobs "$jobs" "$@"
sphcouple study dam_break --dx 0.0146 0.009733333333333333 0.0073 0.00365 --option layout=column t-end=0.3 --out runs/study_dam_break --jobs "$jobs" "$@"
sphcouple study flexible_gate --dx 0.0025 0.002 0.0015 --option reuse-windows=0 iqn-filter=1e-10 rho-inf=0.5 tolerance=1e-4 --out runs/study_gate --jobs "$jobs" "$@"
