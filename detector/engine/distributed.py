"""Data-parallel training under ``torchrun``: one process per device, DistributedDataParallel.

``torchrun --nproc-per-node N -m detector train ...`` starts N copies of the command; each
reads its rank from torchrun's environment (:func:`context_from_env`). The run is the
single-process run split across processes, not a different run:

- the epoch order (seeded permutation or weighted draw, :func:`detector.engine.train.
  epoch_order`) is computed by every rank and cut into the same global batches of
  ``--batch`` items; rank ``r`` takes the ``r``-th contiguous share of every global batch
  (:func:`plan_epoch`), so every item of the single-process order is seen once per epoch;
- each rank's loss is weighted by ``world_size * n_rank / n_global`` before backward, so the
  gradients DDP averages are those of the global batch's mean loss (exact when every image
  contributes the same number of sampled anchors and proposals, torchvision's
  ``batch_size_per_image``; the samples are drawn per image, :mod:`detector.model.sampling`,
  so the same items get the same samples in any process count);
- a global batch smaller than the world (the last of an epoch) gives the ranks without an
  item a copy of its first item with weight 0, so every rank joins the gradient all-reduce;
- rank 0 alone writes logs, TensorBoard, ``metrics.csv`` and checkpoints; validation runs on
  a share of the validation set per rank and the detections are gathered on rank 0.

What still differs from one process: gradients are summed across processes in another
order (float rounding, ~1e-7 relative per step); images of different sizes are padded to the
largest of each rank's share instead of the global batch's (GroupNorm statistics and border
features then differ); ``norm="batch"`` computes BatchNorm statistics per rank (the default
GroupNorm and FrozenBatchNorm are per image and unaffected).
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass
from typing import Any, Sequence

from ..errors import InputError


@dataclass(frozen=True)
class DistContext:
    """Where this process sits in a ``torchrun`` job (``world_size`` 1: no job)."""

    rank: int = 0
    world_size: int = 1
    local_rank: int = 0

    @property
    def enabled(self) -> bool:
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def context_from_env(environ=None) -> DistContext:
    """torchrun's ``RANK``, ``WORLD_SIZE``, ``LOCAL_RANK`` (absent: a single process).

    >>> context_from_env({"RANK": "1", "WORLD_SIZE": "2", "LOCAL_RANK": "1"})
    DistContext(rank=1, world_size=2, local_rank=1)
    >>> context_from_env({}).enabled
    False
    """
    env = os.environ if environ is None else environ
    try:
        world = int(env.get("WORLD_SIZE", "1"))
        rank = int(env.get("RANK", "0"))
        local = int(env.get("LOCAL_RANK", str(rank)))
    except ValueError:
        raise InputError("RANK / WORLD_SIZE / LOCAL_RANK are not integers; start "
                         "distributed runs with torchrun") from None
    if world < 1 or not 0 <= rank < world:
        raise InputError(f"RANK {rank} does not fit WORLD_SIZE {world}")
    return DistContext(rank=rank, world_size=world, local_rank=local)


def check_global_batch(ctx: DistContext, batch: int) -> None:
    """An :class:`InputError` unless the global ``batch`` gives every process an item.

    >>> check_global_batch(DistContext(0, 2, 0), 1)
    Traceback (most recent call last):
    ...
    rawsight_format.errors.InputError: --batch 1 is the global batch: it must be at least the number of processes (2)
    """
    if batch < ctx.world_size:
        raise InputError(f"--batch {batch} is the global batch: it must be at least the "
                         f"number of processes ({ctx.world_size})")


def init_distributed(ctx: DistContext, device, batch: int):
    """Join the process group (NCCL on CUDA, gloo on the CPU) once per process; returns the
    rank's device (``cuda:LOCAL_RANK`` on CUDA). ``batch`` is the global batch."""
    import torch
    import torch.distributed as dist

    if not ctx.enabled:
        return device
    check_global_batch(ctx, batch)
    if device.type == "cuda":
        device = torch.device("cuda", ctx.local_rank)
        torch.cuda.set_device(device)
    if not dist.is_initialized():
        backend = "nccl" if device.type == "cuda" else "gloo"
        dist.init_process_group(backend=backend, rank=ctx.rank, world_size=ctx.world_size)
    return device


def plan_epoch(order: Sequence[int], batch: int, ctx: DistContext) -> list[dict[str, Any]]:
    """This rank's steps of one epoch: per global batch of ``order``, the rank's share.

    Each step is ``{"indices": dataset indices, "positions": their places in ``order``,
    "weight": world_size * share / global batch}`` (weight 0 for a padding copy).

    >>> rank0 = plan_epoch([5, 3, 8, 1, 9], 4, DistContext(0, 2, 0))
    >>> rank1 = plan_epoch([5, 3, 8, 1, 9], 4, DistContext(1, 2, 1))
    >>> [s["indices"] for s in rank0], [s["indices"] for s in rank1]
    ([[5, 3], [9]], [[8, 1], [9]])
    >>> [s["weight"] for s in rank0], [s["weight"] for s in rank1]
    ([1.0, 0.0], [1.0, 2.0])
    """
    steps = []
    world, rank = ctx.world_size, ctx.rank
    for start in range(0, len(order), batch):
        n = min(batch, len(order) - start)
        lo, hi = rank * n // world, (rank + 1) * n // world
        if hi > lo:
            positions = list(range(start + lo, start + hi))
            weight = world * (hi - lo) / n
        else:  # fewer items than ranks: a zero-weight copy keeps this rank in the all-reduce
            positions, weight = [start], 0.0
        steps.append({"indices": [int(order[p]) for p in positions], "positions": positions,
                      "weight": float(weight)})
    return steps


def reduce_mean(values: dict[str, float], weight: float, ctx: DistContext) -> dict[str, float]:
    """The global batch's mean of per-rank means ``values`` (weighted like the losses)."""
    if not ctx.enabled:
        return values
    import torch
    import torch.distributed as dist

    keys = sorted(values)
    t = torch.tensor([values[k] * weight / ctx.world_size for k in keys], dtype=torch.float64)
    dist.all_reduce(t)
    return {k: float(v) for k, v in zip(keys, t.tolist())}


def broadcast(obj, ctx: DistContext):
    """Rank 0's ``obj`` on every rank."""
    if not ctx.enabled:
        return obj
    import torch.distributed as dist

    box = [obj]
    dist.broadcast_object_list(box, src=0)
    return box[0]


def barrier(ctx: DistContext) -> None:
    if ctx.enabled:
        import torch.distributed as dist

        dist.barrier()


def gathered_inference(model, dataset, ctx: DistContext, **kw):
    """:func:`detector.engine.evaluate.run_inference` on this rank's share of ``dataset``
    (items ``rank, rank + world, ...``); rank 0 gets everything back in dataset order,
    the others ``None``."""
    import numpy as np
    import torch
    import torch.distributed as dist

    from .evaluate import run_inference

    if not ctx.enabled:
        return run_inference(model, dataset, **kw)
    share = list(range(ctx.rank, len(dataset), ctx.world_size))
    part = run_inference(model, torch.utils.data.Subset(dataset, share), **kw)
    parts = [None] * ctx.world_size if ctx.is_main else None
    dist.gather_object((share, part), parts, dst=0)
    if not ctx.is_main:
        return None
    rows: dict[int, tuple] = {}
    for idx, (gts, dets, cams) in parts:
        for j, i in enumerate(idx):
            rows[i] = (gts[j], dets[j], cams[j])
    ordered = [rows[i] for i in range(len(dataset))]
    cams = np.stack([r[2] for r in ordered]) if ordered else np.zeros((0, 4))
    return [r[0] for r in ordered], [r[1] for r in ordered], cams


def wrap_model(model, ctx: DistContext, device):
    """``DistributedDataParallel(model)`` in a job, ``model`` otherwise."""
    if not ctx.enabled:
        return model
    from torch.nn.parallel import DistributedDataParallel

    ids = [device.index] if device.type == "cuda" else None
    return DistributedDataParallel(model, device_ids=ids)


def shutdown(ctx: DistContext) -> None:
    import torch.distributed as dist

    if ctx.enabled and dist.is_initialized():
        dist.destroy_process_group()


@contextlib.contextmanager
def joined(ctx: DistContext, device):
    """The process group for the block: joined on entry (:func:`init_distributed`) and left on
    exit, unless the caller already joined it (then the caller leaves it). A command that
    trains several runs (``detector experiment``) holds it across them; each run's
    :func:`detector.engine.train.train` (which trains inside this block too) then neither
    joins nor leaves. Yields the rank's
    device."""
    import torch.distributed as dist

    owned = ctx.enabled and not dist.is_initialized()
    device = init_distributed(ctx, device, ctx.world_size)
    try:
        yield device
    finally:
        if owned:
            shutdown(ctx)


def on_main(ctx: DistContext, fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` on rank 0 alone (file writes, lock decisions); its result on
    every rank. An :class:`InputError` it raises is raised on every rank, so no rank waits
    for one that stopped.

    >>> on_main(DistContext(), lambda a: a + 1, 1)
    2
    """
    if not ctx.enabled:
        return fn(*args, **kwargs)
    result, error = None, None
    if ctx.is_main:
        try:
            result = fn(*args, **kwargs)
        except InputError as exc:
            error = str(exc)
    result, error = broadcast((result, error), ctx)
    if error is not None:
        raise InputError(error)
    return result


__all__ = ["DistContext", "context_from_env", "check_global_batch", "init_distributed",
           "plan_epoch", "reduce_mean",
           "broadcast", "barrier", "gathered_inference", "wrap_model", "shutdown",
           "joined", "on_main"]
