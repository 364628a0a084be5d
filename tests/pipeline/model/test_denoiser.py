import pytest
import torch
from torch import nn

from pipeline.model.backbone import build_backbone
from pipeline.model.checkpoints import CheckpointError
from pipeline.model.denoiser import Denoiser, load_denoiser


def _random(model: nn.Module) -> nn.Module:
    g = torch.Generator().manual_seed(0)
    with torch.no_grad():
        for p in model.parameters():
            p.copy_(0.1 * torch.randn(p.shape, generator=g))
    return model


def _dvt_state(model: Denoiser, wrapped: bool) -> dict:
    """The model's weights under DVT's released key names, plus a bundled ViT's keys the loader must skip."""
    block = "denoiser.0." if wrapped else "denoiser."
    state = {block + k.removeprefix("block."): v for k, v in model.state_dict().items() if k.startswith("block.")}
    state.update({"denoiser.1." + k.removeprefix("norm."): v for k, v in model.state_dict().items()
                  if k.startswith("norm.")})
    return {**state, "pos_embed": model.pos_embed.detach().clone(), "vit.cls_token": torch.zeros(1, 1, 128)}


@pytest.mark.parametrize("wrapped", [False, True])
def test_released_layouts_load_key_for_key(tmp_path, wrapped):
    model = _random(Denoiser(128, (6, 6), final_norm=wrapped))
    torch.save({"model": _dvt_state(model, wrapped)}, tmp_path / "dvt.pth")
    loaded = load_denoiser(tmp_path / "dvt.pth")
    feats = torch.randn(2, 4, 5, 128)
    torch.testing.assert_close(loaded(feats), model(feats))
    assert isinstance(loaded.norm, nn.LayerNorm) == wrapped


def test_the_block_matches_torchs_pre_norm_encoder_layer():
    model = _random(Denoiser(128, None))
    ref = nn.TransformerEncoderLayer(128, 2, 512, dropout=0.0, activation="gelu", layer_norm_eps=1e-6,
                                     batch_first=True, norm_first=True).eval()
    b = model.block
    with torch.no_grad():
        ref.self_attn.in_proj_weight.copy_(b.attn.qkv.weight)
        ref.self_attn.in_proj_bias.copy_(b.attn.qkv.bias)
        ref.self_attn.out_proj.weight.copy_(b.attn.proj.weight)
        ref.self_attn.out_proj.bias.copy_(b.attn.proj.bias)
        for mine, theirs in ((b.mlp.fc1, ref.linear1), (b.mlp.fc2, ref.linear2), (b.norm1, ref.norm1),
                             (b.norm2, ref.norm2)):
            theirs.weight.copy_(mine.weight)
            theirs.bias.copy_(mine.bias)
    feats = torch.randn(2, 3, 4, 128)
    torch.testing.assert_close(model(feats), ref(feats.reshape(2, 12, 128)).reshape(2, 3, 4, 128), atol=1e-5,
                               rtol=1e-5)


def test_position_embeddings_are_kept_on_their_grid_and_resampled_elsewhere():
    model = _random(Denoiser(128, (6, 6)))
    assert torch.equal(model.position_embeddings(6, 6), model.pos_embed)
    assert model.position_embeddings(3, 9).shape == (1, 27, 128)


def test_bad_denoiser_files_are_refused(tmp_path):
    torch.save({"weight": torch.zeros(3)}, tmp_path / "other.pth")
    with pytest.raises(CheckpointError, match="not a DVT denoiser"):
        load_denoiser(tmp_path / "other.pth")
    with pytest.raises(CheckpointError, match="needs a DINOv2 checkpoint"):
        build_backbone("pretrained", None, 7, tmp_path / "other.pth")


def test_the_frozen_backbone_denoises_its_dinov2_features(tmp_path):
    from pipeline.model.vit import DinoV2, ViTConfig

    vit = _random(DinoV2(ViTConfig(dim=384, depth=1, heads=6, mlp_dim=768, pos_grid=4)))
    torch.save(vit.state_dict(), tmp_path / "dinov2.pth")
    dvt = _random(Denoiser(384, (4, 4)))
    torch.save(_dvt_state(dvt, wrapped=False), tmp_path / "dvt.pth")
    backbone, choice = build_backbone("pretrained", tmp_path / "dinov2.pth", 14, tmp_path / "dvt.pth")
    images = torch.rand(1, 3, 56, 56)
    expected = dvt(vit((images - backbone.mean) / backbone.std))
    torch.testing.assert_close(backbone(images), expected)
    assert "DVT denoiser" in choice.description
    torch.save(_dvt_state(_random(Denoiser(128, (4, 4))), wrapped=False), tmp_path / "narrow.pth")
    with pytest.raises(CheckpointError, match="width 128, not 384"):
        build_backbone("pretrained", tmp_path / "dinov2.pth", 14, tmp_path / "narrow.pth")
