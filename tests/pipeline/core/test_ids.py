import hashlib

from pipeline.core import ids


def test_stable_hash_is_the_sha256_prefix_and_fits_64_bits():
    for text in ("", "obj_0003", "ycb/002_master_chef_can", "ü"):
        value = ids.stable_hash(text)
        assert value == int(hashlib.sha256(text.encode()).hexdigest()[:16], 16)
        assert 0 <= value < 2**64


def test_stable_hash_tells_ids_apart():
    values = {ids.stable_hash(f"obj_{k:04d}") for k in range(1000)}
    assert len(values) == 1000
