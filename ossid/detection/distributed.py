"""Data-parallel training with torch.distributed: process context, launcher, batch sharding.

``launch(nproc, fn, *args)`` runs ``fn(ctx, *args)`` in every process of a job:
- under ``torchrun`` (``WORLD_SIZE`` in the environment: one or several machines), in this
  process, joining the group torchrun set up (``env://``);
- with ``nproc > 1``, in ``nproc`` processes spawned on this machine (rendezvous on loopback);
- otherwise in this process alone, with no process group.

Backend: gloo on the CPU, nccl when the processes use CUDA devices.

A global batch is split across the processes, not multiplied by them: ``batch`` is what one
optimiser step sees whatever the number of processes, so a run's result does not depend on
how many processes made it (up to float summation order).
"""

from __future__ import annotations

import logging
import os
import socket
from collections.abc import Callable
from dataclasses import dataclass

import torch
import torch.distributed as dist

from sim.configlib import ConfigError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class DistContext:
    """This process's place in a data-parallel job (``world == 1``: no process group)."""

    rank: int = 0
    world: int = 1
    local_rank: int = 0
    device: str = "cpu"

    @property
    def is_main(self) -> bool:
        """Rank 0: the only process that writes checkpoints, logs and progress."""
        return self.rank == 0

    @property
    def distributed(self) -> bool:
        return self.world > 1

    def all_reduce_sum(self, t: torch.Tensor) -> torch.Tensor:
        """Element-wise sum over the processes (a copy; ``t`` itself is left alone)."""
        if not self.distributed:
            return t
        t = t.detach().clone()
        dist.all_reduce(t, op=dist.ReduceOp.SUM)
        return t

    def broadcast_object(self, obj):
        """Rank 0's ``obj`` on every process (pickled; for checkpoints and small state)."""
        if not self.distributed:
            return obj
        box = [obj if self.is_main else None]
        dist.broadcast_object_list(box, src=0)
        return box[0]

    def barrier(self) -> None:
        if self.distributed:
            dist.barrier()


def shard_of_global_batch(global_batch: list[int], world: int, rank: int) -> list[tuple[int, int]]:
    """This rank's items of one global batch as ``(position in the batch, sample index)``:
    every ``world``-th item from ``rank``. Over an epoch this is what
    :class:`torch.utils.data.DistributedSampler` deals (``indices[rank::world]``) batched by
    ``batch / world``, without its padding of the last batch with repeated samples."""
    return [(p, int(i)) for p, i in enumerate(global_batch)][rank::world]


def steps_per_epoch(n: int, batch: int, world: int) -> int:
    """Optimiser steps of an epoch of ``n`` samples: every global batch of ``batch``, but a
    last one too small to give each process a sample (fewer than ``world`` items) is skipped,
    as every process must take part in every step."""
    steps = -(-n // batch)
    tail = n - (steps - 1) * batch
    return steps - 1 if steps and tail < world else steps


def free_port() -> int:
    """A TCP port free on loopback now (for a rendezvous)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _device_for(local_rank: int, device: str) -> str:
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda":
        torch.cuda.set_device(local_rank)
        return f"cuda:{local_rank}"
    return "cpu"


def _spawned(local_rank: int, world: int, port: int, device: str, threads: int, fn, args):
    torch.set_num_threads(threads)  # the processes share this machine's cores
    dev = _device_for(local_rank, device)
    dist.init_process_group(
        "nccl" if dev.startswith("cuda") else "gloo",
        init_method=f"tcp://127.0.0.1:{port}",
        rank=local_rank,
        world_size=world,
    )
    try:
        fn(DistContext(local_rank, world, local_rank, dev), *args)
        # every rank reaches teardown before any leaves: a rank that destroyed its gloo group
        # while its peer was still in a collective once aborted the peer (SIGABRT, "terminate
        # called without an active exception", 1 of 3 test-suite runs)
        dist.barrier()
    finally:
        dist.destroy_process_group()


def launch(nproc: int, fn: Callable, *args, device: str = "cpu") -> None:
    """Runs ``fn(ctx: DistContext, *args)`` in each process of the job (module docstring).
    ``fn`` and ``args`` must pickle when ``nproc > 1`` (a module-level function)."""
    if device not in ("cpu", "cuda", "auto"):
        raise ConfigError("device", device, "not one of cpu, cuda, auto")
    if "WORLD_SIZE" in os.environ and int(os.environ["WORLD_SIZE"]) > 1:
        local_rank = int(os.environ.get("LOCAL_RANK", 0))
        dev = _device_for(local_rank, device)
        dist.init_process_group("nccl" if dev.startswith("cuda") else "gloo")
        ctx = DistContext(dist.get_rank(), dist.get_world_size(), local_rank, dev)
        log.info("torchrun process %d of %d on %s", ctx.rank, ctx.world, dev)
        try:
            fn(ctx, *args)
        finally:
            dist.destroy_process_group()
        return
    if nproc < 1:
        raise ConfigError("nproc", nproc, "must be >= 1")
    if nproc == 1:
        fn(DistContext(device=_device_for(0, device)), *args)
        return
    import torch.multiprocessing as mp

    threads = max(1, (os.cpu_count() or 1) // nproc)
    mp.spawn(
        _spawned,
        args=(nproc, free_port(), device, threads, fn, args),
        nprocs=nproc,
        join=True,
    )
