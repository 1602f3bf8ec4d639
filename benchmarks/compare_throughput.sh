#!/usr/bin/env bash
# Env-step and training throughput of this tree against a baseline tree, on one card in one call:
# the same benchmarks run in both trees, baseline first, as round ROUND (one round fits a 10-minute
# call on an H100; run rounds back to back so a drift of the card or the host shows in both). Each run's JSON goes to
# results/benchmarks/compare/<BENCH_COMMIT>/<tree>_<round>/; compare_throughput.py prints the ratios and writes
# compare_throughput_<card>.json there.
#   BASE_COMMIT=73dd1cb BENCH_COMMIT=<this commit> bash benchmarks/compare_throughput.sh BASELINE_DIR TEACHER [ROUND]
# BASELINE_DIR: the baseline commit's tree (git archive BASE_COMMIT | tar x -C BASELINE_DIR);
# TEACHER: a teacher run folder both trees can load (the student benchmark distils from it).
set -uo pipefail
base=$(cd "$1" && pwd); teacher=$(cd "$2" && pwd); round=${3:-1}
here=$(pwd)
PYTHONPATH=${PYTHONPATH:-}  # unset outside the GPU host's environment
: "${BASE_COMMIT:?set BASE_COMMIT to the baseline tree's commit}"
: "${BENCH_COMMIT:?set BENCH_COMMIT to this tree's commit}"
dev=${DEVICE:-cuda:0} n=${NUM_ENVS:-4096} it=${ITERATIONS:-20}  # the last three for a dry run on the CPU
# BENCHES picks the benchmarks (default "physics teacher student"; the student's is the longest, ~2 minutes
# per tree on an H100): BENCHES=student for a short lease after a student-only change.
benches=${BENCHES:-physics teacher student}
# HEAD_STUDENT_FLAGS: more flags for this tree's student benchmark only (e.g. "--set algorithm.cuda_graph=true",
# an option the baseline's configs lack); its JSON's command records them.
head_flags=${HEAD_STUDENT_FLAGS:-}
# HEAD_TEACHER_FLAGS: the same for this tree's teacher benchmark (e.g. "--env_set sim.compile_env_step=true").
head_teacher_flags=${HEAD_TEACHER_FLAGS:-}
for b in $benches; do
  case $b in
    physics|teacher|student) ;;
    *) echo "error: BENCHES: '$b' is none of physics, teacher, student"; exit 2;;
  esac
done
runs() { [[ " $benches " == *" $1 "* ]]; }
suite() {  # suite TREE COMMIT DEST [STUDENT_FLAGS [TEACHER_FLAGS]]: the benchmarks, in TREE, results moved to DEST
  local tree=$1 commit=$2 dest=$3 student_flags=${4:-} teacher_flags=${5:-}
  mkdir -p "$dest"
  (
    cd "$tree" && export BENCH_COMMIT=$commit PYTHONPATH=$tree:${PYTHONPATH#"$here":}
    # results/benchmarks/ here, benchmarks/results/ in a tree from before the move (a36ef32 and older)
    mkdir -p results/benchmarks benchmarks/results && touch "$dest/.started"
    ! runs physics || timeout 200 python benchmarks/bench_sim.py --device $dev --num_envs $n
    ! runs teacher || timeout 200 python benchmarks/bench_train.py --device $dev --num_envs $n --iterations $it \
      --warmup 3 $teacher_flags
    ! runs student || timeout 300 python benchmarks/bench_student.py --device $dev --num_envs $n \
      --iterations $((it / 2)) --warmup 2 --teacher "$teacher" $student_flags  # unquoted: a flag per word
    find results/benchmarks benchmarks/results -maxdepth 1 -name '*.json' -newer "$dest/.started" \
      -exec mv {} "$dest/" \;
  ) > "$dest/log.txt" 2>&1
  sed -i "s#$here/#<this tree>/#g" "$dest"/*.json  # the teacher's path names no machine's folder
  echo "$(basename "$dest"): $(ls "$dest" | grep -c json) results"
}
out=results/benchmarks/compare/$BENCH_COMMIT
suite "$base" "$BASE_COMMIT" "$here/$out/base_$round"
suite "$here" "$BENCH_COMMIT" "$here/$out/head_$round" "$head_flags" "$head_teacher_flags"
python benchmarks/compare_throughput.py "$out"
