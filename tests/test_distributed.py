"""Data-parallel training over torch.distributed, on CPU ranks (gloo): rsl-rl's multi-GPU path."""

import os
import socket
import subprocess
import sys

import pytest
import torch
import torch.multiprocessing as mp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rank_worker(rank, world, port, out_dir, task_args):
    os.environ.update(WORLD_SIZE=str(world), RANK=str(rank), LOCAL_RANK=str(rank),
                      MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), LEGGED_GYM_LOG_ROOT=out_dir)
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING
    from legged_gym.scripts import train

    runner, _, _ = train.setup(train.cli.train_parser().parse_args(task_args))
    first_obs = runner.env.get_observations()["policy"].clone()
    runner.learn(2)
    train.distributed.leave_process_group()
    torch.save({"first_obs": first_obs, "weights": runner.alg.get_policy().state_dict()},
               os.path.join(out_dir, f"rank{rank}.pt"))


@pytest.mark.parametrize("task", ["go2_parkour_teacher"])
def test_two_ranks_collect_different_data_and_end_with_identical_weights(tmp_path, task):
    args = ["--task", task, "--num_envs", "4", "--device", "cpu", "--headless"]
    mp.spawn(_rank_worker, args=(2, _free_port(), str(tmp_path), args), nprocs=2, join=True)
    r0, r1 = (torch.load(tmp_path / f"rank{i}.pt", weights_only=False) for i in (0, 1))
    assert not torch.equal(r0["first_obs"], r1["first_obs"]), "ranks must run distinct seeds"
    for name, w in r0["weights"].items():
        assert torch.equal(w, r1["weights"][name]), name
    runs = os.listdir(tmp_path / "go2_parkour_teacher")
    assert len(runs) == 1, "only rank 0 writes a run folder"


def test_torchrun_launches_train_py(tmp_path):
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node=2", f"--master_port={_free_port()}",
           os.path.join(ROOT, "legged_gym", "scripts", "train.py"), "--task", "go2_parkour_teacher",
           "--num_envs", "4", "--max_iterations", "1", "--device", "cpu", "--headless"]
    env = {**os.environ, "LEGGED_GYM_LOG_ROOT": str(tmp_path), "PYTHONPATH": ROOT}
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    (run,) = os.listdir(tmp_path / "go2_parkour_teacher")
    assert os.path.isfile(tmp_path / "go2_parkour_teacher" / run / "model_0.pt")
