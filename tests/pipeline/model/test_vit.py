import pytest
import torch
from safetensors.torch import save_file

from pipeline.model.checkpoints import CheckpointError, load_dinov2, to_meta_layout
from pipeline.model.vit import DinoV2, ViTConfig

SMALL = ViTConfig(dim=384, depth=2, heads=6, mlp_dim=1536, pos_grid=4)


def _random_vit(c: ViTConfig = SMALL, seed: int = 0) -> DinoV2:
    torch.manual_seed(seed)
    model = DinoV2(c)
    with torch.no_grad():
        for p in model.parameters():
            p.copy_(0.2 * torch.randn_like(p))
    return model.eval()


def _timm_layout(state):
    return {k: v for k, v in state.items() if k != "mask_token"}


def _hugging_face_v4_layout(state):
    out = {"embeddings.cls_token": state["cls_token"], "embeddings.mask_token": state["mask_token"],
           "embeddings.position_embeddings": state["pos_embed"],
           "embeddings.patch_embeddings.projection.weight": state["patch_embed.proj.weight"],
           "embeddings.patch_embeddings.projection.bias": state["patch_embed.proj.bias"],
           "layernorm.weight": state["norm.weight"], "layernorm.bias": state["norm.bias"]}
    for i in range(SMALL.depth):
        b, e = f"blocks.{i}.", f"encoder.layer.{i}."
        for kind in ("weight", "bias"):
            q, k, v = state[b + f"attn.qkv.{kind}"].chunk(3)
            out.update({e + f"attention.attention.query.{kind}": q, e + f"attention.attention.key.{kind}": k,
                        e + f"attention.attention.value.{kind}": v,
                        e + f"attention.output.dense.{kind}": state[b + f"attn.proj.{kind}"]})
            for part in ("norm1", "norm2", "mlp.fc1", "mlp.fc2"):
                out[e + f"{part}.{kind}"] = state[b + f"{part}.{kind}"]
        out[e + "layer_scale1.lambda1"] = state[b + "ls1.gamma"]
        out[e + "layer_scale2.lambda1"] = state[b + "ls2.gamma"]
    return out


@pytest.mark.parametrize("layout", ["meta.pth", "timm.safetensors", "hf.safetensors"])
def test_checkpoints_in_every_layout_load_key_for_key(tmp_path, layout):
    model = _random_vit()
    state = {k: v.contiguous() for k, v in model.state_dict().items()}
    path = tmp_path / f"dinov2_{layout}"
    if layout == "meta.pth":
        torch.save(state, path)
    else:
        save_file(_timm_layout(state) if layout.startswith("timm") else _hugging_face_v4_layout(state), str(path))
    loaded = load_dinov2(path)
    images = torch.randn(2, 3, 56, 70)
    with torch.no_grad():
        expected, got = model(images), loaded(images)
    torch.testing.assert_close(got, expected, atol=1e-5, rtol=1e-5)
    assert got.shape == (2, 4, 5, 384) and not any(p.requires_grad for p in loaded.parameters())


def test_matches_hugging_face_dinov2_on_the_same_random_weights(tmp_path):
    transformers = pytest.importorskip("transformers")
    config = transformers.Dinov2Config(hidden_size=384, num_hidden_layers=2, num_attention_heads=6,
                                       intermediate_size=1536, image_size=56, patch_size=14)
    torch.manual_seed(1)
    reference = transformers.Dinov2Model(config).eval()
    with torch.no_grad():
        for p in reference.parameters():
            p.copy_(0.2 * torch.randn_like(p))
    save_file({k: v.contiguous() for k, v in reference.state_dict().items()}, str(tmp_path / "hf.safetensors"))
    ours = load_dinov2(tmp_path / "hf.safetensors")
    images = torch.randn(2, 3, 56, 56)
    with torch.no_grad():
        theirs = reference(pixel_values=images).last_hidden_state[:, 1:].reshape(2, 4, 4, 384)
        torch.testing.assert_close(ours(images), theirs, atol=1e-4, rtol=1e-4)


def test_stride_seven_doubles_the_grid_and_resamples_positions():
    model = _random_vit(ViTConfig(dim=384, depth=1, heads=6, mlp_dim=1536, stride=7, pos_grid=4))
    with torch.no_grad():
        out = model(torch.randn(1, 3, 56, 56))
    assert out.shape == (1, 7, 7, 384) and torch.isfinite(out).all()
    assert model.position_embeddings(4, 4) is model.pos_embed


def test_bad_checkpoints_are_named(tmp_path):
    torch.save({"weight": torch.zeros(2)}, tmp_path / "other.pth")
    with pytest.raises(CheckpointError, match="not a DINOv2 ViT state dict"):
        load_dinov2(tmp_path / "other.pth")
    (tmp_path / "junk.pth").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="junk.pth: cannot read checkpoint"):
        load_dinov2(tmp_path / "junk.pth")
    with pytest.raises(CheckpointError, match="unexpected Hugging Face key"):
        to_meta_layout({"embeddings.cls_token": torch.zeros(1, 1, 384), "encoder.layer.0.weird.weight": torch.zeros(1)})
