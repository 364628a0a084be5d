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
    """This process's rank among size training processes, and the device it trains on."""

    rank: int = 0
    size: int = 1
    device: str = "cpu"

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def init_world(backend: str | None = None) -> World:
    """Join torchrun's process group (RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR in the environment): on a CUDA
    machine each rank takes GPU LOCAL_RANK over NCCL, else the CPU over gloo. A single process (WORLD_SIZE absent
    or 1) trains on the CPU, as without torchrun."""
    size = int(os.environ.get("WORLD_SIZE", "1"))
    if size <= 1:
        return World()
    cuda = torch.cuda.is_available() and backend != "gloo"
    device = f"cuda:{int(os.environ.get('LOCAL_RANK', '0'))}" if cuda else "cpu"
    if cuda:
        torch.cuda.set_device(device)
    if not dist.is_initialized():
        dist.init_process_group(backend=backend or ("nccl" if cuda else "gloo"))
    return World(rank=dist.get_rank(), size=dist.get_world_size(), device=device)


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
    if world.size <= 1:
        return model
    ids = [torch.device(world.device).index] if world.device.startswith("cuda") else None
    return nn.parallel.DistributedDataParallel(model, device_ids=ids)


def all_ranks_sum(values: dict[str, float], world: World) -> dict[str, float]:
    """values summed over the ranks (the same keys on every rank)."""
    if world.size <= 1:
        return values
    keys = sorted(values)
    t = torch.tensor([values[k] for k in keys], dtype=torch.float64, device=world.device)
    dist.all_reduce(t)
    return dict(zip(keys, t.tolist(), strict=True))
