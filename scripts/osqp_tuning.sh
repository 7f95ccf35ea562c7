#!/usr/bin/env bash
# OSQP tuning study (issue 4 "tuned baselines"): OSQP settings side by side with TurboADMM and
# PIQP through the same SQP loop, interleaved per scenario. Writes docs/osqp_tuning.csv and
# docs/osqp_tuning.md. About 5 min on the 2-core reference machine.
# Margins: with eps_rel = 0 OSQP's primal residual bounds each pair row's violation by eps_abs,
# so collision_margin = eps_abs keeps d_safe (the ADMM solvers use 2√2·eps for the same purpose).
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
AGENTS=${AGENTS:-6,10,14}
SEEDS=${SEEDS:-5}
configs=(
  turbo piqp
  osqp                                                          # bench default: eps 1e-6, ρ 0.1 adaptive, polish, warm start
  osqp:eps_abs=1e-5:eps_rel=1e-5
  osqp:eps_abs=1e-5:eps_rel=0:collision_margin=1e-5
  osqp:eps_abs=1e-4:eps_rel=0:collision_margin=1e-4
  osqp:eps_abs=1e-4:eps_rel=0:collision_margin=1e-4:polish=0
  osqp:eps_abs=1e-3:eps_rel=0:collision_margin=1e-3:polish=0
  osqp:eps_abs=1e-3:eps_rel=1e-3:polish=0:max_iterations=4000  # OSQP's own defaults
  osqp:eps_abs=1e-4:eps_rel=0:collision_margin=1e-4:rho=0.01
  osqp:eps_abs=1e-4:eps_rel=0:collision_margin=1e-4:rho=1
  osqp:eps_abs=1e-4:eps_rel=0:collision_margin=1e-4:adaptive_rho=0
  osqp:eps_abs=1e-4:eps_rel=0:collision_margin=1e-4:warm_start=0
  osqp:eps_abs=1e-4:eps_rel=0:collision_margin=1e-4:check_termination=5
  osqp:rho=1
  osqp:warm_start=0
)
list=$(IFS=,; echo "${configs[*]}")
{
  scripts/machine_info.sh
  echo "agents: $AGENTS, seeds: $SEEDS, threads: 1"
} > docs/osqp_tuning_machine.txt
"$B/bench/bench_compare" --agents "$AGENTS" --seeds "$SEEDS" --threads-list 1 --time-budget-s 30 \
  --solvers "$list" --csv docs/osqp_tuning.csv
.venv/bin/python scripts/tuning_report.py docs/osqp_tuning.csv --machine docs/osqp_tuning_machine.txt \
  --reference osqp --out docs/osqp_tuning.md
