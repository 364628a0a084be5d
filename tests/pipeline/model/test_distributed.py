import json
import os
import socket
from pathlib import Path

import torch
import torch.multiprocessing as mp

from pipeline.hand import HandLayer, load_hand
from pipeline.model.distributed import World, close_world, init_world, rank_share
from pipeline.model.train import TrainSettings, train
from tests.pipeline.model.test_train import _examples, _model


def test_each_rank_takes_an_equal_share_of_one_order_padded_by_wrapping():
    order = torch.arange(7)
    shares = [rank_share(order, World(rank, 3)) for rank in range(3)]
    assert [s.tolist() for s in shares] == [[0, 3, 6], [1, 4, 0], [2, 5, 1]]
    assert rank_share(order, World()).tolist() == order.tolist()


def _frozen_features(e):
    """The model with its CNN frozen, and the CNN's features of e (the cached-features path of training)."""
    model = _model(e)[0]
    model.backbone.requires_grad_(False)
    model.backbone.eval()
    with torch.no_grad():
        return model, model.backbone(e.images)


def _rank(rank: int, port: int, folder: str) -> None:
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), RANK=str(rank), WORLD_SIZE="2")
    world = init_world("gloo")
    e = _examples()
    model, feats = _frozen_features(e)
    s = TrainSettings(epochs=2, batch_size=4, photometric=False)
    history, _ = train(model, e, feats, None, HandLayer(load_hand(None)), s, Path(folder) / f"ckpt{rank}.pt",
                       cached=True, world=world)
    if world.is_main:
        torch.save(model.state_dict(), f"{folder}/ddp.pt")
        Path(folder, "history.json").write_text(json.dumps(history))
    close_world(world)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_two_gloo_ranks_train_like_one_process_with_their_batches_together(tmp_path, open_hand):
    mp.spawn(_rank, args=(_free_port(), str(tmp_path)), nprocs=2, join=True)
    e = _examples()
    model, feats = _frozen_features(e)
    history, _ = train(model, e, feats, None, HandLayer(open_hand),
                       TrainSettings(epochs=2, batch_size=8, photometric=False), tmp_path / "single.pt", cached=True)
    for ours, theirs in zip(json.loads((tmp_path / "history.json").read_text()), history, strict=True):
        assert ours.keys() == theirs.keys()  # gradient shares are measured on rank 0's own first batch
        assert all(abs(ours[k] - theirs[k]) <= 1e-4 * abs(theirs[k]) for k in ours if not k.startswith("grad_share/"))
    ddp = torch.load(tmp_path / "ddp.pt", weights_only=True)
    for name, value in model.state_dict().items():  # Adam turns rounding-level gradient differences into
        torch.testing.assert_close(ddp[name], value, rtol=0, atol=3e-4)  # up to lr-sized steps on tiny gradients
    assert (tmp_path / "ckpt0.pt").is_file() and not (tmp_path / "ckpt1.pt").exists()  # only rank 0 writes
