#!/usr/bin/env bash
# The GPU benchmark suite in one command: physics-only (both control laws, four sizes, and the
# shared-terrain layout), teacher training, and student training with both cameras.
# JSON and a Markdown summary go to results/benchmarks/ (and, as bench_results.tar, to $OUT when set).
#   bash benchmarks/run_gpu_suite.sh [physics|teacher|student|all] [teacher run or model_N.pt]
# Each part fits one 10-minute command on an H100 once Warp's kernels are cached (~150 s to build).
set -uo pipefail
part=${1:-all}
teacher=${2:-}
dev=cuda:0
: "${BENCH_COMMIT:?set BENCH_COMMIT to the commit under test (the tree on the GPU host has no .git)}"
source "$(dirname "$0")/../tools/offline_gpu/gpu_host_env.sh"
step_log=$(mktemp)  # each step's output, shown in part
started=$(mktemp)  # only results written by this run go back (a step that times out leaves none)
# One archive, rewritten after each step: the device tool brings back at most 8 files per call.
keep() {
  [ -n "${OUT:-}" ] || return 0
  find results/benchmarks -name '*NVIDIA*' -newer "$started" -print0 | tar cf "$OUT/bench_results.tar" --null -T -
}
run() {
  echo "+ $*"; timeout "$@" >"$step_log" 2>&1; local rc=$?
  grep -E '"(device|num_envs|env_steps_per_s|env_steps_per_s_eager|worst_slot|host_syncs_per_iteration|collection_env_steps_per_s|render_ms_per_frame|gpu_peak_memory_gb|layout|control|host_syncs_per_step|torch_ops_per_step|speedup|agree|max_abs_diff)"' "$step_log"
  [ $rc -eq 0 ] || { echo "exit $rc:"; grep -v '^Module' "$step_log" | tail -25; }
  keep
}
# Most important first (a lease can end mid-suite): the 4096-env ceiling, then training, then the rest.
has() { [ "$part" = "$1" ] || [ "$part" = all ]; }
has physics && run 300 python benchmarks/bench_sim.py --device $dev --num_envs 4096
if has teacher; then
  run 200 python benchmarks/check_cuda_graph.py --device $dev --num_envs 4096
  for n in 4096 8192; do run 200 python benchmarks/bench_train.py --device $dev --num_envs $n --iterations 20 --warmup 3; done
  run 150 python benchmarks/profile_step.py --device $dev --num_envs 4096 --steps 20
  for n in 6144 1024; do run 200 python benchmarks/bench_train.py --device $dev --num_envs $n --iterations 20 --warmup 3; done
  run 150 python benchmarks/profile_step.py --device $dev --num_envs 4096 --steps 20 --eager
  run 300 python benchmarks/check_env_graph.py --device $dev --num_envs 4096
fi
if has student && [ -n "$teacher" ]; then
  run 300 python benchmarks/check_env_graph.py --device $dev --num_envs 1024 --task go2_multiview
  for n in 4096 1024; do
    run 300 python benchmarks/bench_student.py --device $dev --num_envs $n --iterations 20 --warmup 2 --teacher "$teacher"
  done
  # What the replay in env groups costs against one group (the training config's default is 8).
  run 300 python benchmarks/bench_student.py --device $dev --num_envs 4096 --iterations 10 --warmup 2 --teacher "$teacher" --num_mini_batches 1
fi
if has physics; then
  for n in 1024 8192 16384; do run 120 python benchmarks/bench_sim.py --device $dev --num_envs $n; done
  run 150 python benchmarks/bench_sim.py --device $dev --num_envs 4096 --control torch
  run 120 python benchmarks/bench_sim.py --device $dev --num_envs 4096 --layout shared --steps 50 --warmup 5
fi
card=$(python -c 'import torch; print(torch.cuda.get_device_name(0))')
python benchmarks/summarize.py --device "$card" >/dev/null && keep
