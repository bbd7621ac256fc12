"""covernet.devkit: the devkit's names and return conventions, checked against the devkit's
reference outputs of ../shared/data/reference and, when COVERNET_DEVKIT points at the
devkit's python-sdk folder, against the devkit itself on the same dataroot."""

import importlib

import numpy as np
import pytest
from PIL import Image

from conftest import devkit_on_path, require_shared
from covernet import devkit


@pytest.fixture(scope="module")
def helper(mini_root):
    return devkit.PredictHelper(devkit.NuScenes("v1.0-mini", dataroot=str(mini_root), verbose=False))


def test_helper_equals_the_devkit_reference(helper):
    import json

    reference = json.loads(require_shared("reference/helper_scene-0103.json").read_text())
    for token, ref in reference.items():
        instance, sample = token.split("_")
        for key, got in (
            ("past_2s_agent", helper.get_past_for_agent(instance, sample, 2, in_agent_frame=True)),
            ("past_2s_global", helper.get_past_for_agent(instance, sample, 2, in_agent_frame=False)),
            ("future_6s_agent", helper.get_future_for_agent(instance, sample, 6, in_agent_frame=True)),
            ("future_6s_global", helper.get_future_for_agent(instance, sample, 6, in_agent_frame=False)),
        ):
            if not ref[key]:
                assert got.shape == (0,), (token, key)  # the devkit's np.array([])
            else:
                assert got.shape == (len(ref[key]), 2) and got == pytest.approx(np.array(ref[key]), abs=1e-6)
        for key, got in (("velocity", helper.get_velocity_for_agent(instance, sample)),
                         ("acceleration", helper.get_acceleration_for_agent(instance, sample)),
                         ("heading_change_rate", helper.get_heading_change_rate_for_agent(instance, sample))):
            assert np.isnan(got) if ref[key] is None else got == pytest.approx(ref[key], abs=1e-6), (token, key)
        assert helper.get_map_name_from_sample_token(sample) == ref["map"]


def test_records_follow_the_links(helper, mini_val):
    instance, sample = mini_val[0].split("_")
    now = helper.get_sample_annotation(instance, sample)
    assert now["instance_token"] == instance and now["sample_token"] == sample
    future = helper.get_future_for_agent(instance, sample, 6, in_agent_frame=False, just_xy=False)
    xy = helper.get_future_for_agent(instance, sample, 6, in_agent_frame=False)
    assert [r["translation"][:2] for r in future] == xy.tolist()
    assert future[0]["prev"] == now["token"] and all(a["next"] == b["token"] for a, b in zip(future, future[1:]))
    anns = helper.get_annotations_for_sample(sample)
    assert [a["token"] for a in anns] == helper.data.get("sample", sample)["anns"]
    pasts = helper.get_past_for_sample(sample, 1, in_agent_frame=True)
    assert set(pasts) == {a["instance_token"] for a in anns}
    with pytest.raises(KeyError):
        helper.get_sample_annotation(instance, "0" * 32)
    with pytest.raises(ValueError, match="non-negative"):
        helper.get_past_for_agent(instance, sample, -1, in_agent_frame=True)


def test_nuscenes_tables(helper, mini_val):
    nusc = helper.data
    assert len(nusc.scene) == 10 and len(nusc.sample) == 404
    assert nusc.get("scene", nusc.scene[0]["token"])["name"] == nusc.scene[0]["name"]
    with pytest.raises(AttributeError, match="sample_data"):
        nusc.sample_data


def test_input_representation_equals_the_devkit_reference(helper):
    folder = require_shared("reference/rasters")
    mtp_input = devkit.InputRepresentation(devkit.StaticLayerRasterizer(helper),
                                           devkit.AgentBoxesWithFadedHistory(helper, seconds_of_history=1),
                                           devkit.Rasterizer())
    for png in sorted(folder.glob("*.png"))[:10]:
        instance, sample = png.stem.split("_")
        image = mtp_input.make_input_representation(instance, sample)
        assert np.array_equal(image, np.asarray(Image.open(png).convert("RGB"))), png.stem


def test_what_is_not_drawn_says_so(helper, mini_val):
    instance, sample = mini_val[0].split("_")
    with pytest.raises(NotImplementedError, match="one pass"):
        devkit.StaticLayerRasterizer(helper).make_representation(instance, sample)
    with pytest.raises(NotImplementedError, match="layers"):
        devkit.StaticLayerRasterizer(helper, layer_names=["drivable_area"])
    with pytest.raises(NotImplementedError, match="color_mapping"):
        devkit.AgentBoxesWithFadedHistory(helper, color_mapping=lambda name: (1, 2, 3))
    with pytest.raises(NotImplementedError, match="differ"):
        devkit.InputRepresentation(devkit.StaticLayerRasterizer(helper, resolution=0.2),
                                   devkit.AgentBoxesWithFadedHistory(helper), devkit.Rasterizer())


# ---- against the devkit itself ----------------------------------------------------------


def _devkit():
    devkit_on_path()
    try:
        return (importlib.import_module("nuscenes"), importlib.import_module("nuscenes.prediction"),
                importlib.import_module("nuscenes.prediction.input_representation.static_layers"),
                importlib.import_module("nuscenes.prediction.input_representation.agents"),
                importlib.import_module("nuscenes.prediction.input_representation.interface"),
                importlib.import_module("nuscenes.prediction.input_representation.combinators"))
    except ImportError as error:
        pytest.skip(f"the devkit does not import here: {error}")


def test_equals_the_devkit(helper, mini_root, mini_val):
    ns, prediction, static_layers, agents, interface, combinators = _devkit()
    theirs = prediction.PredictHelper(ns.NuScenes("v1.0-mini", dataroot=str(mini_root), verbose=False))
    # Other lengths than the reference's 2 s / 6 s, and another max_time_diff.
    for token in mini_val[::3]:
        i, s = token.split("_")
        for seconds in (0.5, 1, 3):
            for frame in (True, False):
                a = helper.get_past_for_agent(i, s, seconds, frame)
                b = theirs.get_past_for_agent(i, s, seconds, frame)
                assert a.shape == b.shape and np.allclose(a, b, rtol=0, atol=1e-9), (token, seconds, frame)
                a = helper.get_future_for_agent(i, s, seconds, frame)
                b = theirs.get_future_for_agent(i, s, seconds, frame)
                assert a.shape == b.shape and np.allclose(a, b, rtol=0, atol=1e-9), (token, seconds, frame)
        for name in ("get_velocity_for_agent", "get_acceleration_for_agent", "get_heading_change_rate_for_agent"):
            for max_time_diff in (0.4, 1.5):
                a = getattr(helper, name)(i, s, max_time_diff=max_time_diff)
                b = getattr(theirs, name)(i, s, max_time_diff=max_time_diff)
                assert (np.isnan(a) and np.isnan(b)) or a == pytest.approx(b, abs=1e-9), (token, name)
        assert helper.get_sample_annotation(i, s).items() <= {**theirs.get_sample_annotation(i, s)}.items()
    # A raster configuration the references do not hold: 2 s of history.
    mine = devkit.InputRepresentation(devkit.StaticLayerRasterizer(helper),
                                      devkit.AgentBoxesWithFadedHistory(helper, seconds_of_history=2),
                                      devkit.Rasterizer())
    reference = interface.InputRepresentation(static_layers.StaticLayerRasterizer(theirs),
                                              agents.AgentBoxesWithFadedHistory(theirs, seconds_of_history=2),
                                              combinators.Rasterizer())
    for token in mini_val[::12]:
        i, s = token.split("_")
        assert np.array_equal(mine.make_input_representation(i, s), reference.make_input_representation(i, s)), token
