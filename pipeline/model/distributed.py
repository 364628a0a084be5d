"""Data-parallel training under torchrun: the process group from torchrun's environment, each rank's share of
an epoch, gradients averaged by DistributedDataParallel, and only rank 0 writing."""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch
import torch.distributed as dist
from torch import Tensor, nn


@dataclass(frozen=True)
class World:
    """This process's rank among size training processes."""

    rank: int = 0
    size: int = 1

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def init_world(backend: str = "gloo") -> World:
    """Join torchrun's process group (RANK, WORLD_SIZE, MASTER_ADDR in the environment); a single process when
    WORLD_SIZE is absent or 1."""
    size = int(os.environ.get("WORLD_SIZE", "1"))
    if size <= 1:
        return World()
    if not dist.is_initialized():
        dist.init_process_group(backend=backend)
    return World(rank=dist.get_rank(), size=dist.get_world_size())


def close_world(world: World) -> None:
    """Leave the process group (after a barrier, so no rank exits while another still writes)."""
    if world.size > 1 and dist.is_initialized():
        dist.barrier()
        dist.destroy_process_group()


def rank_share(order: Tensor, world: World) -> Tensor:  # [N] -> [ceil(N / size)]
    """This rank's examples of an epoch's order (the same on every rank), padded by wrapping around so every
    rank takes as many steps, as DistributedSampler does."""
    per = -(-len(order) // world.size)
    padded = torch.cat([order, order[: per * world.size - len(order)]])
    return padded[world.rank::world.size]


def wrap(model: nn.Module, world: World) -> nn.Module:
    """model in DistributedDataParallel when there are several ranks (it averages the gradients)."""
    return nn.parallel.DistributedDataParallel(model) if world.size > 1 else model


def all_ranks_sum(values: dict[str, float], world: World) -> dict[str, float]:
    """values summed over the ranks (the same keys on every rank)."""
    if world.size <= 1:
        return values
    keys = sorted(values)
    t = torch.tensor([values[k] for k in keys], dtype=torch.float64)
    dist.all_reduce(t)
    return dict(zip(keys, t.tolist()))
