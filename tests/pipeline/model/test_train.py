import dataclasses

import torch

from pipeline.core.rotations import axis_angle_to_matrix
from pipeline.hand import HandLayer
from pipeline.model.data import Examples
from pipeline.model.experiment import build_model
from pipeline.model.head import HeadConfig
from pipeline.model.train import TrainSettings, Validation, train, validate


def _examples(n: int = 12) -> Examples:
    g = torch.Generator().manual_seed(0)
    transl = 0.05 * torch.randn(n, 3, generator=g) + torch.tensor([0.0, 0.0, 0.4])
    images = torch.rand(n, 3, 32, 32, generator=g)
    images[:, 0] = transl[:, :1, None] * 10  # the translation is visible in the red channel
    return Examples([f"g{i}" for i in range(n)], ["o"] * n, images,
                    axis_angle_to_matrix(0.3 * torch.randn(n, 3, generator=g)), 0.2 * torch.randn(n, 45, generator=g),
                    torch.zeros(n, 10), transl, torch.zeros(n, 3), torch.eye(4).repeat(n, 1, 1),
                    torch.tensor([[1.2, 0, 0.5], [0, 1.2, 0.5], [0, 0, 1]]).repeat(n, 1, 1))


class _Interrupt:
    """A stand-in for dvclive's Live that interrupts training after a number of steps."""

    def __init__(self, after: int) -> None:
        self.steps, self.after = 0, after

    def log_metric(self, name, value) -> None:
        pass

    def next_step(self) -> None:
        self.steps += 1
        if self.steps == self.after:
            raise KeyboardInterrupt


def _model(e):
    torch.manual_seed(3)
    return build_model(e, list(range(len(e))), "small", None, 14, HeadConfig(d_model=32, mlp_hidden=64))


def test_a_tiny_training_run_lowers_the_loss(tmp_path, open_hand):
    e = _examples()
    model, choice = _model(e)
    history, kept = train(model, e, e.images, None, HandLayer(open_hand),
                          TrainSettings(epochs=6, batch_size=4, photometric=False), tmp_path / "ckpt.pt")
    assert history[-1]["mano"] < history[0]["mano"] and not choice.frozen and kept == 5  # no validation: the last


def test_the_kept_epoch_is_the_one_with_the_lowest_validation_error(tmp_path, open_hand):
    e, layer = _examples(16), HandLayer(open_hand)
    train_e, val_e = e.subset(list(range(12))), e.subset(list(range(12, 16)))
    val = Validation(val_e, val_e.images, None)
    model = _model(train_e)[0]
    s = TrainSettings(epochs=6, batch_size=4, photometric=False)
    history, kept = train(model, train_e, train_e.images, None, layer, s, tmp_path / "ckpt.pt", val=val)
    errors = [h["val/mje_cm"] for h in history]
    assert kept == errors.index(min(errors)) and all(0 <= h["grad_share/mano"] <= 1 for h in history)
    assert validate(model, val, None, layer, s, False)["val/mje_cm"] == min(errors)  # the kept epoch's weights


def test_an_interrupted_run_resumes_from_its_last_checkpoint(tmp_path, open_hand):
    e, layer = _examples(), HandLayer(open_hand)
    s = TrainSettings(epochs=4, batch_size=4, photometric=False)
    whole = train(_model(e)[0], e, e.images, None, layer, s, tmp_path / "a.pt")[0]
    try:
        train(_model(e)[0], e, e.images, None, layer, s, tmp_path / "b.pt", live=_Interrupt(after=7))
    except KeyboardInterrupt:
        pass
    resumed = train(_model(e)[0], e, e.images, None, layer, s, tmp_path / "b.pt")[0]
    assert [round(h["total"], 5) for h in resumed] == [round(h["total"], 5) for h in whole]
    other = dataclasses.replace(s, epochs=2)  # other settings: the checkpoint is not reused
    assert len(train(_model(e)[0], e, e.images, None, layer, other, tmp_path / "b.pt")[0]) == 2
    moved = dataclasses.replace(e, transl=e.transl + 0.01)  # other data: not reused either
    assert train(_model(e)[0], moved, e.images, None, layer, other, tmp_path / "b.pt")[0][0]["epoch"] == 0


def test_translation_is_de_normalised_with_training_statistics():
    e = _examples()
    model, _ = build_model(e, list(range(6)), "small", None, 14, HeadConfig(d_model=32, mlp_hidden=64))
    torch.testing.assert_close(model.transl_mean, e.transl[:6].mean(0))
    with torch.no_grad():
        p = model(e.images[:2])
    torch.testing.assert_close(p.transl, p.transl_norm * model.transl_std + model.transl_mean)


class _ModeProbe(_Interrupt):
    """A stand-in for dvclive's Live that records whether torch's deterministic algorithms are on at each step."""

    def __init__(self) -> None:
        super().__init__(after=-1)
        self.modes: set[bool] = set()

    def next_step(self) -> None:
        self.modes.add(torch.are_deterministic_algorithms_enabled())


def test_training_runs_with_deterministic_algorithms_and_restores_the_callers_mode(tmp_path, open_hand):
    e, probe = _examples(), _ModeProbe()
    train(_model(e)[0], e, e.images, None, HandLayer(open_hand), TrainSettings(epochs=1, batch_size=4,
          photometric=False), tmp_path / "ckpt.pt", live=probe)
    assert probe.modes == {True} and not torch.are_deterministic_algorithms_enabled()
