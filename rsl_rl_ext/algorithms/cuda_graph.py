"""Replay a minibatch update as one CUDA graph.

One PPO + ROA minibatch update (forward of actor and critic, two backward passes, two fused Adam
steps, gradient clipping, the adaptive learning rate) issues about 400 small kernels. At 4,096
envs their launches, not their arithmetic, bound the learning phase on a GPU; a captured graph
launches them all at once. Replay needs fixed addresses, so each call's input is copied into static
buffers first, and every value that changes between calls lives in a tensor: PPO's input is the
minibatch's row indices (the graph gathers the rows from the rollout storage), DAgger's TBPTT windows
(a student pass, a backward, clipping and an Adam step each) a window's inputs and start state.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Hashable

import torch


class GraphedUpdate:
    """``step(batch) -> output``, captured once per key (a code path) and replayed afterwards.

    A key's first ``warmup`` calls run eagerly on a side stream (optimiser state, autograd and
    cuBLAS buffers come into being then, outside any capture). The next call copies its batch into
    static buffers, clears the gradients (``clear_grads``: the backward passes inside the capture
    then allocate them from the graph's memory and overwrite them on every replay, as
    ``zero_grad(set_to_none=True)`` before each backward does eagerly), captures ``step`` and
    replays it; later calls copy and replay. What a call returns is the graph's static output (the
    step's tensor, or tuple of tensors): read or accumulate it before the next call.

    Captured graphs hold the addresses of the parameters and optimiser states: after a checkpoint
    load (which replaces optimiser states), build a new ``GraphedUpdate``. Python objects the step
    creates are those of the capture: e.g. the policy's last distribution stays the rollout's, so
    the action std the runner logs after a replayed update is the one the rollout acted with.

    ``clone`` and ``tensors`` give an input with its own storage and its tensors in a fixed order (each with
    ``copy_``: a tensor or a TensorDict).
    ``share_pool``: all keys' graphs allocate from one memory pool, for keys replayed in the order they
    were captured and never side by side (DAgger's windows), so their activations take the room of one.
    ``max_graphs``: keys past that many run eagerly, so a key that keeps changing cannot fill the memory.
    """

    def __init__(self, step: Callable, clear_grads: Callable[[], None], device: torch.device | str, clone: Callable,
                 tensors: Callable, warmup: int = 3, share_pool: bool = False, max_graphs: int | None = None) -> None:
        self.step = step
        self.device = torch.device(device)  # streams and captures belong to it, whatever the current device
        self.clear_grads = clear_grads
        self.warmup = warmup
        self.clone = clone
        self.tensors = tensors
        self.pool = torch.cuda.graph_pool_handle() if share_pool else None
        self.max_graphs = max_graphs
        self.eager_calls: dict[Hashable, int] = {}
        self.graphs: dict[Hashable, tuple[torch.cuda.CUDAGraph, tuple, object]] = {}

    def __call__(self, key: Hashable, batch):
        with torch.cuda.device(self.device):
            return self._call(key, batch)

    def _call(self, key: Hashable, batch):
        if key in self.graphs:
            graph, inputs, output = self.graphs[key]
            for static, new in zip(inputs, self.tensors(batch)):
                static.copy_(new)
            graph.replay()
            return output
        if self.max_graphs is not None and len(self.graphs) >= self.max_graphs:
            warnings.warn(f"{self.max_graphs} CUDA graphs captured already: a new code path runs eagerly", stacklevel=3)
            return self.step(batch)
        if self.eager_calls.get(key, 0) < self.warmup:
            self.eager_calls[key] = self.eager_calls.get(key, 0) + 1
            side = torch.cuda.Stream()
            side.wait_stream(torch.cuda.current_stream())
            with torch.cuda.stream(side):
                output = self.step(batch)
            torch.cuda.current_stream().wait_stream(side)
            return output
        static_batch = self.clone(batch)
        inputs = self.tensors(static_batch)  # the captured addresses, whatever step does to the batch
        self.clear_grads()
        graph = torch.cuda.CUDAGraph()
        try:
            with torch.cuda.graph(graph, pool=self.pool):
                output = self.step(static_batch)
        except RuntimeError as err:
            raise RuntimeError(f"CUDA graph capture of the update failed ({err}); set algorithm.cuda_graph = "
                               "False to run it eagerly") from err
        graph.replay()  # capture records the kernels without running them
        self.graphs[key] = (graph, inputs, output)
        return output
