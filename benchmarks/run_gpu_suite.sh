#!/usr/bin/env bash
# The GPU benchmark suite in one command: physics-only (both control laws, two sizes, and the
# shared-terrain layout), teacher training, and student training with both cameras.
# JSON and a Markdown summary go to benchmarks/results/ (and to $OUT when set).
#   bash benchmarks/run_gpu_suite.sh [physics|teacher|student|all] [teacher run or model_N.pt]
set -uo pipefail
part=${1:-all}
teacher=${2:-}
dev=cuda:0
keep() { [ -n "${OUT:-}" ] && cp benchmarks/results/*NVIDIA* "$OUT"/ 2>/dev/null; true; }
run() {
  echo "+ $*"; timeout "$@" >/tmp/bench_step.log 2>&1; local rc=$?
  grep -E '"(device|num_envs|env_steps_per_s|collection_env_steps_per_s|render_ms_per_frame|gpu_peak_memory_gb|layout|control)"' /tmp/bench_step.log
  [ $rc -eq 0 ] || { echo "exit $rc:"; grep -v '^Module' /tmp/bench_step.log | tail -25; }
  keep
}
if [ "$part" = physics ] || [ "$part" = all ]; then
  run 300 python benchmarks/bench_sim.py --device $dev --num_envs 4096
  run 120 python benchmarks/bench_sim.py --device $dev --num_envs 1024
  run 120 python benchmarks/bench_sim.py --device $dev --num_envs 8192
  run 120 python benchmarks/bench_sim.py --device $dev --num_envs 16384
fi
if [ "$part" = teacher ] || [ "$part" = all ]; then
  run 200 python benchmarks/bench_train.py --device $dev --num_envs 4096 --iterations 20 --warmup 3
fi
if [ "$part" = physics ] || [ "$part" = all ]; then
  run 150 python benchmarks/bench_sim.py --device $dev --num_envs 4096 --control torch
  run 120 python benchmarks/bench_sim.py --device $dev --num_envs 4096 --layout shared --steps 50 --warmup 5
fi
if { [ "$part" = student ] || [ "$part" = all ]; } && [ -n "$teacher" ]; then
  run 200 python benchmarks/bench_student.py --device $dev --num_envs 1024 --iterations 3 --warmup 1 --teacher "$teacher"
  run 250 python benchmarks/bench_student.py --device $dev --num_envs 4096 --iterations 3 --warmup 1 --teacher "$teacher"
fi
card=$(python -c 'import torch; print(torch.cuda.get_device_name(0))')
python benchmarks/summarize.py --device "$card" >/dev/null && keep
