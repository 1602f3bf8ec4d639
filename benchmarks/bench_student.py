"""Student training throughput (DAgger, both cameras at 10 Hz): bench_train.py on a student task.

    python benchmarks/bench_student.py --teacher logs/go2_parkour_teacher/RUN --num_envs 4096
"""

import sys

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from bench_train import main  # noqa: E402

if __name__ == "__main__":
    if "--task" not in sys.argv:
        sys.argv[1:1] = ["--task", "go2_multiview"]
    main()
