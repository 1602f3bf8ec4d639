#!/usr/bin/env bash
# The GPU benchmark suite in one command: physics-only (both layouts, both control laws, two
# sizes) and teacher training. JSON goes to benchmarks/results/ (and to $OUT when set).
#   bash benchmarks/run_gpu_suite.sh [device]
set -uo pipefail
dev=${1:-cuda:0}
out=${OUT:-}
run() { echo "+ $*"; "$@" 2>&1 | grep -v '^Module' | tail -25; [ -n "$out" ] && cp benchmarks/results/*NVIDIA*.json "$out"/ 2>/dev/null; }
run python benchmarks/bench_sim.py --device "$dev" --num_envs 4096
run python benchmarks/bench_sim.py --device "$dev" --num_envs 4096 --control torch
run python benchmarks/bench_sim.py --device "$dev" --num_envs 16384
run python benchmarks/bench_sim.py --device "$dev" --num_envs 4096 --layout shared --steps 50 --warmup 5
run python benchmarks/bench_train.py --device "$dev" --num_envs 4096 --iterations 20 --warmup 3
