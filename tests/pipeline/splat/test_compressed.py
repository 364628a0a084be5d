import subprocess

import numpy as np
import pytest
from scipy.spatial import cKDTree

from pipeline.splat.compressed import CHUNK
from pipeline.splat.constants import SH_C0
from pipeline.splat.ply import OPACITY_LOGIT_LIMIT, PlyError, Splats, read_ply, write_ply

CHUNK_PROPS = ([f"{m}_{a}" for m in ("min", "max") for a in "xyz"]
               + [f"{m}_scale_{a}" for m in ("min", "max") for a in "xyz"])
COLOR_PROPS = [f"{m}_{c}" for m in ("min", "max") for c in "rgb"]


def _file(path, chunks: np.ndarray, packed: np.ndarray, sh: np.ndarray | None, colour_ranges: bool = True) -> None:
    """A compressed PLY as SuperSplat writes it: chunk floats, four packed uint32 per Gaussian, uint8 SH."""
    names = CHUNK_PROPS + (COLOR_PROPS if colour_ranges else [])
    head = ["ply", "format binary_little_endian 1.0", f"element chunk {len(chunks)}"]
    head += [f"property float {n}" for n in names]
    head += [f"element vertex {len(packed)}"]
    head += [f"property uint {n}" for n in ("packed_position", "packed_rotation", "packed_scale", "packed_color")]
    if sh is not None:
        head += [f"element sh {len(sh)}"] + [f"property uchar f_rest_{k}" for k in range(sh.shape[1])]
    body = chunks.astype("<f4").tobytes() + packed.astype("<u4").tobytes()
    body += b"" if sh is None else sh.astype("u1").tobytes()
    path.write_bytes(("\n".join(head + ["end_header"]) + "\n").encode() + body)


def test_hand_packed_words_decode_as_the_layout_says(tmp_path):
    chunk = np.array([[-1, 0, 2, 1, 4, 3, -5, -6, -7, -1, -2, -3, 0.1, 0.2, 0.3, 0.9, 0.8, 0.7]])
    rotation = (2 << 30) | (1023 << 20) | (511 << 10) | 767  # rot_2 largest; the others 1023, 511, 767
    packed = np.array([[(2047 << 21) | 1023, rotation, (1023 << 11) | 2047, (255 << 24) | (51 << 8) | 255],
                       [0, 0, 0, 128 << 24]], np.uint64)
    sh = np.array([[0, 255, 128] * 3, [7] * 9])
    _file(tmp_path / "c.ply", chunk, packed, sh)
    s = read_ply(tmp_path / "c.ply")
    np.testing.assert_allclose(s.means, [[1, 0, 2 + 1023 / 2047], [-1, 0, 2]], atol=1e-6)
    np.testing.assert_allclose(s.log_scales, [[-5, -6 + 4 * 1023 / 1023, -3], [-5, -6, -7]], atol=1e-6)
    a, b, c = ((np.array([1023, 511, 767]) / 1023 - 0.5) * np.sqrt(2)).tolist()
    np.testing.assert_allclose(s.quats[0], [a, b, np.sqrt(1 - a * a - b * b - c * c), c], atol=1e-6)
    np.testing.assert_allclose(s.sh[0, 0], (np.array([0.9, 0.2, 0.3 + 0.4 * 51 / 255]) - 0.5) / SH_C0, atol=1e-5)
    np.testing.assert_allclose(s.sh[1, 0, 0], (0.1 + 0.8 * 128 / 255 - 0.5) / SH_C0, atol=1e-5)
    assert s.opacity_logits.tolist() == [OPACITY_LOGIT_LIMIT, -OPACITY_LOGIT_LIMIT]
    assert s.degree == 1
    np.testing.assert_allclose(s.sh[0, 1:, 0], [-4, 4, (128.5 / 256 - 0.5) * 8], atol=1e-6)  # f_rest_0..2: red


def _pack(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:  # [N, 3] -> 11-10-11 words
    t = np.clip((values - lo) / np.where(hi > lo, hi - lo, 1), 0, 1)
    q = [np.round(t[:, k] * m).astype(np.uint64) for k, m in enumerate((2047, 1023, 2047))]
    return (q[0] << 21) | (q[1] << 11) | q[2]


def _compress(means, quats, log_scales, colours, alpha):
    """The encoder's side of the layout, for the round trip (rounded where the encoder truncates)."""
    n = len(means)
    index = np.arange(n) // CHUNK
    ranges = []
    for values in (means, log_scales, colours):
        lo = np.stack([values[index == c].min(0) for c in range(index.max() + 1)])
        hi = np.stack([values[index == c].max(0) for c in range(index.max() + 1)])
        ranges.append((lo, hi))
    q = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    which = np.abs(q).argmax(1)
    q = q * np.sign(q[np.arange(n), which])[:, None]
    rest = np.stack([np.delete(row, w) for row, w in zip(q, which, strict=True)])
    codes = np.round((rest / np.sqrt(2) + 0.5) * 1023).astype(np.uint64)
    rotation = (which.astype(np.uint64) << 30) | (codes[:, 0] << 20) | (codes[:, 1] << 10) | codes[:, 2]
    c = np.clip((colours - ranges[2][0][index]) / (ranges[2][1] - ranges[2][0])[index], 0, 1)
    rgba = [np.round(v * 255).astype(np.uint64) for v in (*c.T, alpha)]
    colour = (rgba[0] << 24) | (rgba[1] << 16) | (rgba[2] << 8) | rgba[3]
    packed = np.stack([_pack(means, *[r[index] for r in ranges[0]]), rotation,
                       _pack(log_scales, *[r[index] for r in ranges[1]]), colour], 1)
    chunks = np.concatenate([ranges[0][0], ranges[0][1], ranges[1][0], ranges[1][1], ranges[2][0], ranges[2][1]], 1)
    return chunks, packed


def test_random_splats_round_trip_within_the_quantisation(tmp_path):
    rng = np.random.default_rng(3)
    n = 2 * CHUNK + 88  # the last chunk is partial
    means, quats = rng.normal(size=(n, 3)), rng.normal(size=(n, 4))
    log_scales, colours, alpha = rng.normal(-4, 1, (n, 3)), rng.uniform(0, 1, (n, 3)), rng.uniform(0.05, 0.95, n)
    chunks, packed = _compress(means, quats, log_scales, colours, alpha)
    _file(tmp_path / "c.ply", chunks, packed, None)
    s = read_ply(tmp_path / "c.ply")
    span = (chunks[:, 3:6] - chunks[:, 0:3])[np.arange(n) // CHUNK]
    assert (np.abs(s.means - means) <= span / 1023 * 0.51 + 1e-5).all()
    unit = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    assert (np.abs((s.quats * unit).sum(1)) > 1 - 1e-5).all()  # the same rotation, up to sign
    np.testing.assert_allclose(s.sh[:, 0], (colours - 0.5) / SH_C0, atol=0.5 / 255 / SH_C0 + 1e-5)
    np.testing.assert_allclose(1 / (1 + np.exp(-s.opacity_logits)), alpha, atol=0.5 / 255 + 1e-6)


def test_chunks_without_colour_ranges_and_wrong_chunk_counts(tmp_path):
    chunk = np.array([[0, 0, 0, 1, 1, 1, -5, -5, -5, -4, -4, -4]])
    packed = np.array([[0, 0, 0, (204 << 24) | (102 << 16) | (51 << 8) | 128]], np.uint64)
    _file(tmp_path / "old.ply", chunk, packed, None, colour_ranges=False)
    np.testing.assert_allclose(read_ply(tmp_path / "old.ply").sh[0, 0], (np.array([0.8, 0.4, 0.2]) - 0.5) / SH_C0,
                               atol=1e-5)
    _file(tmp_path / "bad.ply", np.concatenate([chunk, chunk]), packed, None, colour_ranges=False)
    with pytest.raises(PlyError, match="2 chunks for 1 Gaussians"):
        read_ply(tmp_path / "bad.ply")


def test_a_compressed_ply_that_splat_transform_writes_reads_back_within_its_quantisation(tmp_path, splat_transform):
    """SuperSplat's compressed layout as PlayCanvas's own tool writes it (it reorders the Gaussians in space)."""
    rng, n = np.random.default_rng(0), 1000
    quats = rng.normal(size=(n, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    sh = np.concatenate([rng.uniform(-1, 1, (n, 1, 3)), 0.1 * rng.normal(size=(n, 8, 3))], 1)
    splats = Splats(means=rng.uniform(-0.1, 0.1, (n, 3)), quats=quats, log_scales=rng.uniform(-6, -3, (n, 3)),
                    opacity_logits=rng.uniform(-3, 3, n), sh=sh, normals=None)
    write_ply(splats, tmp_path / "in.ply")
    subprocess.run([str(splat_transform), "-w", str(tmp_path / "in.ply"), str(tmp_path / "out.compressed.ply")],
                   check=True, timeout=120, capture_output=True)
    back = read_ply(tmp_path / "out.compressed.ply")
    distance, match = cKDTree(splats.means).query(back.means)
    assert len(back.means) == n and sorted(match) == list(range(n))
    assert distance.max() < 0.2 / 2047 * np.sqrt(3)  # 11-10-11 bits over a chunk's extent, at most the cloud's
    np.testing.assert_allclose(back.log_scales, splats.log_scales[match], atol=3 / 1023)
    alignment = np.abs(np.sum(back.quats * splats.quats[match], 1))  # q and -q are one rotation
    assert alignment.min() > 0.999
    colour = lambda s: SH_C0 * s[:, 0] + 0.5  # noqa: E731
    np.testing.assert_allclose(colour(back.sh), colour(splats.sh[match]), atol=1 / 255)
    opacity = lambda logits: 1 / (1 + np.exp(-logits))  # noqa: E731
    np.testing.assert_allclose(opacity(back.opacity_logits), opacity(splats.opacity_logits[match]), atol=1 / 255)
    np.testing.assert_allclose(back.sh[:, 1:], splats.sh[match, 1:], atol=0.02)
