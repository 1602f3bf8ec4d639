"""Replay the env's post-physics step as one CUDA graph.

The teacher's post-physics step (observations, rewards, terminations, resets) is about 560 small
kernels. Captured once, it replays in a single launch and leaves the host free to run ahead: on
an H200 at 4,096 envs it took 1.18 ms per step instead of 1.56 ms
(results/benchmarks/check_env_graph_NVIDIA_H200_4096.json).

The step is plain torch code: it reads tensor attributes and rebinds them to new tensors
(``self.x = torch.where(...)``). A graph always reads and writes the addresses of its capture, so
every attribute the step rebinds gets a fixed *home* tensor: before the capture the attribute is
bound to its home, and at the end of the captured step (still inside the capture) the step's new
value is copied into it. State therefore stays at fixed addresses from one replay to the next and
the env code needs no special form. Two things a replay cannot repeat are refused at capture:
a change of a plain Python attribute (a counter, a flag), and a rebinding that the eager run of
the same key did not make.

The env names its holders of state (objects and dicts whose tensor attributes the step reads or
rebinds) explicitly, `state_holders()`: no walk of its object graph per step. When that list is
first seen, or changes (a sensor replaced after the env was built, say), it is checked once: an attribute of a
holder that itself holds tensors but is not in the list raises, since a graph would silently leave
its state out.

``StateSlots`` (the bookkeeping, device-free) is separate from ``GraphedStep`` so the CPU tests can
check that the env's step is graph-safe.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

import torch

PLAIN = (int, float, bool, str, type(None))


def _entries(holder) -> dict:
    """A holder's named values: a dict's items, an object's attributes ({} for objects without)."""
    if isinstance(holder, dict):
        return holder
    try:
        return vars(holder)
    except TypeError:  # no __dict__ (torch.Generator, MuJoCo's C structs): holds no Python-level state
        return {}


def _holds_tensors(obj) -> bool:
    return not torch.is_tensor(obj) and any(torch.is_tensor(v) for v in _entries(obj).values())


class StateSlots:
    """Every (holder, name) of the given holders of state (objects or dicts), in order, each once."""

    def __init__(self, holders):
        self.holders, seen = [], set()
        for holder in holders:
            if id(holder) not in seen:
                seen.add(id(holder))
                self.holders.append(holder)

    def check_closed(self):
        """RuntimeError naming an attribute of a holder that holds tensors without being a holder."""
        known = set(self.ids())
        for holder in self.holders:
            for name, value in _entries(holder).items():
                if id(value) not in known and not isinstance(value, GraphedStep) and _holds_tensors(value):
                    raise RuntimeError(f"{type(holder).__name__}.{name} ({type(value).__name__}) holds state tensors "
                                       "but is not one of the env's state_holders(): a graphed step would leave it out")

    def ids(self) -> list:
        return [id(h) for h in self.holders]

    def tensors(self) -> dict:
        """{(holder id, name): tensor} of every tensor slot."""
        return {(id(h), k): v for h in self.holders for k, v in list(_entries(h).items()) if torch.is_tensor(v)}

    def plain_values(self) -> dict:
        """{(holder id, name): value} of the plain Python attributes (what a replay cannot update)."""
        return {(id(h), k): v for h in self.holders if not isinstance(h, dict)
                for k, v in vars(h).items() if isinstance(v, PLAIN)}

    def bind(self, key, tensor: torch.Tensor):
        holder = next(h for h in self.holders if id(h) == key[0])
        if isinstance(holder, dict):
            holder[key[1]] = tensor
        else:
            setattr(holder, key[1], tensor)

    def name(self, key) -> str:
        holder = next(h for h in self.holders if id(h) == key[0])
        return f"{type(holder).__name__}.{key[1]}"


def same_memory(a: torch.Tensor, b: torch.Tensor) -> bool:
    return a is b or (a.data_ptr() == b.data_ptr() and a.shape == b.shape and a.stride() == b.stride())


def rebound(before: dict, after: dict) -> set:
    """Slots now bound to other memory (a fresh view of the same memory does not count)."""
    return {k for k, t in after.items() if k not in before or not same_memory(before[k], t)}


@torch.inference_mode()  # the copies may land in tensors made under inference mode
def adopt(slots: StateSlots, bound: dict):
    """Rebind every slot to the tensor a graph reads (``bound``), first copying in any value that code
    outside the graph (a reset, a resume, the runner) bound to the slot in the meantime."""
    current = slots.tensors()
    for key, tensor in bound.items():
        value = current.get(key)
        if value is tensor:
            continue
        if value is None or value.shape != tensor.shape or value.dtype != tensor.dtype:
            raise RuntimeError(f"{slots.name(key)} was rebound outside the graphed step to "
                               f"{None if value is None else (tuple(value.shape), value.dtype)}, but its graph "
                               f"reads {(tuple(tensor.shape), tensor.dtype)}")
        if not same_memory(value, tensor):
            tensor.copy_(value)
        slots.bind(key, tensor)


class GraphedStep:
    """``step(*args)``: ``fn(*args)`` eagerly on the first call with these args, then captured and replayed.

    The args (hashable) name the code path: ``fn``'s Python branches must depend on them alone; ``generators``
    are the non-default torch generators ``fn`` draws from (registered with each graph so every
    replay draws new numbers, as the eager step would).

    ``holders()`` lists the objects and dicts whose tensors ``fn`` reads and rebinds (the env's
    ``state_holders``); it is called at every step, so it must be a cheap list.

    ``capture=False`` runs every later call eagerly but with the graph's state handling (homes,
    adoption, the refusals): what a replay computes, on any device. The CPU tests use it to check the
    env and its consumers against state that is updated in place.

    ``homed_warmup``: one such call per key before its capture, so that code which compiles itself for
    the tensors it meets (torch.compile: the homes are normal tensors where the eager call's were made
    under inference mode) has compiled before the capture, which could not record a compilation.
    """

    def __init__(self, fn: Callable, holders: Callable[[], list], device, generators=(), capture: bool = True,
                 homed_warmup: bool = False):
        self.fn, self.holders, self.device = fn, holders, torch.device(device)
        self.generators = tuple(generators)
        self.capture = capture
        self.homed_warmup = homed_warmup
        self.warmed: set = set()
        self.slots: StateSlots | None = None
        self.homes: dict = {}  # slot → the fixed tensor that carries a rebound value between replays
        self.bound: dict = {}  # slot → the tensor every graph reads (homes included)
        self.moved: dict[Hashable, set] = {}
        self.graphs: dict[Hashable, torch.cuda.CUDAGraph] = {}
        self.pool = None

    def __call__(self, *args: Hashable):
        key = args
        self._follow_objects()
        if key in self.graphs:
            adopt(self.slots, self.bound)
            with torch.cuda.device(self.device):  # the graph's device, whatever the current one is
                self.graphs[key].replay()
        elif key not in self.moved:
            before = self.slots.tensors()
            self.fn(*args)
            self.moved[key] = rebound(before, self.slots.tensors())
        elif self.capture and (key in self.warmed or not self.homed_warmup):
            with torch.cuda.device(self.device):
                self._capture(key, args)
        else:
            self.warmed.add(key)
            before, plain = self._homes_for(key)
            self._settle(key, before, plain, self._homed_step(args, before))

    def _follow_objects(self):
        """A graph replays the code of the objects it was captured with: when a holder of the state
        was added or replaced since (a sensor replaced after the env was built, say), start over from eager."""
        slots = StateSlots(self.holders())
        if self.slots is not None and slots.ids() == self.slots.ids():
            return
        slots.check_closed()
        self.slots = slots
        self.homes, self.bound, self.moved, self.graphs, self.pool = {}, {}, {}, {}, None
        self.warmed = set()

    def _homes_for(self, key) -> tuple[dict, dict]:
        """Bind every slot the key's step rebinds to its home; returns the tensor and plain slots then."""
        adopt(self.slots, self.bound)
        current = self.slots.tensors()
        read_in_place = sorted(self.slots.name(k) for k in self.moved[key] & self.bound.keys() - self.homes.keys())
        if read_in_place:  # a captured graph reads them where they are: a new home would leave it stale
            raise RuntimeError(f"the step with args {key} rebinds {read_in_place}, which another captured key's "
                               "step only reads; every key of a GraphedStep must rebind the same attributes")
        for k in self.moved[key] - self.homes.keys():
            with torch.inference_mode(False):  # a normal tensor: writable in and out of inference mode
                self.homes[k] = current[k].clone()
            self.slots.bind(k, self.homes[k])
        return self.slots.tensors(), self.slots.plain_values()

    def _homed_step(self, args, before: dict) -> set:
        """The step, then each rebound value copied into its home (what a capture records)."""
        self.fn(*args)
        after = self.slots.tensors()
        moved = rebound(before, after)
        for k in moved & self.homes.keys():
            self.homes[k].copy_(after[k])
        return moved

    def _settle(self, key, before: dict, plain: dict, moved: set):
        """Refuse what a replay could not repeat; bind every slot back to what the step read."""
        unexpected = moved - self.moved[key]
        changed = [self.slots.name(k) for k, v in self.slots.plain_values().items() if k not in plain or plain[k] != v]
        if unexpected or changed:
            raise RuntimeError("the step cannot be replayed as a CUDA graph: "
                               + (f"it rebinds {sorted(map(self.slots.name, unexpected))} only when captured; "
                                  if unexpected else "")
                               + (f"it changes the Python attributes {sorted(changed)}" if changed else ""))
        self.bound.update(before)  # homes, and the first of any fresh views of fixed memory
        for k, tensor in before.items():  # (after a capture the outputs hold nothing yet: bind, never copy)
            self.slots.bind(k, tensor)

    def _capture(self, key, args):
        before, plain = self._homes_for(key)
        graph = torch.cuda.CUDAGraph()
        for gen in self.generators:
            graph.register_generator_state(gen)
        torch.cuda.synchronize(self.device)
        try:
            with torch.cuda.graph(graph, pool=self.pool):
                moved = self._homed_step(args, before)
        except RuntimeError as err:
            raise RuntimeError(f"CUDA graph capture of the env step failed ({err}); set sim.graph_env_step = "
                               "False to run it eagerly") from err
        self._settle(key, before, plain, moved)
        self.pool = graph.pool()
        self.graphs[key] = graph
        graph.replay()  # a capture records the kernels without running them
