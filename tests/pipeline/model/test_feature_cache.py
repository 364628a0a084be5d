import torch
from torch import nn

from pipeline.model.feature_cache import CACHE_ENV, cache_dir, cached_features, features_key


def _counting(backbone: nn.Module, calls: list):
    def compute(images):
        calls.append(len(images))
        return backbone(images).permute(0, 2, 3, 1).contiguous()
    return compute


def test_second_call_reads_the_same_features_back(tmp_path):
    torch.manual_seed(0)
    net, images, calls = nn.Conv2d(3, 4, 3, stride=2, padding=1), torch.rand(5, 3, 16, 16), []
    first = cached_features(net, images, tmp_path, _counting(net, calls))
    again = cached_features(net, images, tmp_path, _counting(net, calls))
    assert calls == [5]
    assert torch.equal(first, again) and again.shape == (5, 8, 8, 4)


def test_other_weights_layout_or_images_are_other_entries():
    torch.manual_seed(0)
    net, images = nn.Conv2d(3, 4, 3), torch.rand(2, 3, 8, 8)
    key = features_key(net, images)
    other = nn.Conv2d(3, 4, 3)
    strided = nn.Conv2d(3, 4, 3, stride=2)
    strided.load_state_dict(net.state_dict())
    assert len({key, features_key(other, images), features_key(strided, images),
                features_key(net, images + 1e-3)}) == 4
    assert features_key(net, images.clone()) == key


def test_a_damaged_entry_is_recomputed_and_replaced(tmp_path):
    net, images, calls = nn.Conv2d(3, 2, 1), torch.rand(3, 3, 4, 4), []
    path = tmp_path / f"{features_key(net, images)}.pt"
    path.write_bytes(b"not a torch file")
    out = cached_features(net, images, tmp_path, _counting(net, calls))
    assert calls == [3]
    assert torch.equal(torch.load(path, weights_only=True), out)


def test_no_folder_always_computes():
    net, images, calls = nn.Conv2d(3, 2, 1), torch.rand(1, 3, 4, 4), []
    cached_features(net, images, None, _counting(net, calls))
    cached_features(net, images, None, _counting(net, calls))
    assert calls == [1, 1]


def test_cache_folder_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv(CACHE_ENV, raising=False)
    assert cache_dir(tmp_path) == tmp_path / ".cache" / "features"
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "elsewhere"))
    assert cache_dir(tmp_path) == tmp_path / "elsewhere"
    monkeypatch.setenv(CACHE_ENV, "off")
    assert cache_dir(tmp_path) is None
