import pytest

from pipeline.core.params import ParamsError, apply_overrides, load_sections

PARAMS = "synthesize:\n  num_objects: 16\n  out_dir: data/x\ningest:\n  ycb_root: ''\n  test_fraction: 0.2\n"


def test_overrides_use_dvc_dotted_keys_and_yaml_values(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(PARAMS)
    p = load_sections(("synthesize",), ["synthesize.num_objects=3", "synthesize.out_dir=/tmp/a b"], path)["synthesize"]
    assert p == {"num_objects": 3, "out_dir": "/tmp/a b"}


def test_unknown_keys_and_bad_syntax_are_refused():
    params = {"ingest": {"ycb_root": ""}}
    with pytest.raises(ParamsError, match="unknown parameter 'ingest.ycb_rot'.*ycb_root"):
        apply_overrides(params, ["ingest.ycb_rot=/x"])
    with pytest.raises(ParamsError, match="key=value"):
        apply_overrides(params, ["ingest.ycb_root"])


def test_empty_paths_fall_back_to_the_environment(tmp_path, monkeypatch):
    path = tmp_path / "params.yaml"
    path.write_text(PARAMS)
    monkeypatch.setenv("GRASPLAT_YCB_ROOT", "/data/ycb")
    assert load_sections(("ingest",), [], path)["ingest"]["ycb_root"] == "/data/ycb"
    assert load_sections(("ingest",), ["ingest.ycb_root=/mine"], path)["ingest"]["ycb_root"] == "/mine"
