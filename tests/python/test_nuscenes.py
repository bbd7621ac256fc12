"""covernet.nuscenes on the real v1.0-mini dataroot of ../shared/data: facts its README
states, arithmetic on the table records, the devkit's reference values, and the CLI's
`covernet nuscenes` outputs bit for bit."""

import errno
import gc
import json

import numpy as np
import pytest

from conftest import require_shared
from covernet import nuscenes

# ---- facts of the data (../shared/data/README.md) ----------------------------------


def test_table_sizes_and_splits_of_mini(mini):
    c = mini.counts
    assert (c["scenes"], c["samples"], c["sample_annotations"], c["instances"]) == (10, 404, 18389, 905)
    assert c["ego_poses"] == 0  # not asked for
    assert mini.maps == ["boston-seaport", "singapore-hollandvillage", "singapore-onenorth", "singapore-queenstown"]
    split = mini.prediction_split("mini_val")
    assert split.scenes == ["scene-0103", "scene-0916"] and split.source == "official"
    assert len(split.tokens) == 61 and len(mini.split("mini_train")) == 838
    assert {"mini_train", "mini_val", "train", "train_val", "val"} <= set(mini.split_names())


def test_split_tokens_are_prediction_scenes_in_scene_order(mini_root):
    # The devkit's get_prediction_challenge_split: the file's tokens of each scene of the
    # split, scene by scene.
    table = json.loads((mini_root / "maps/prediction/prediction_scenes.json").read_text())
    tokens = nuscenes.get_prediction_challenge_split("mini_val", dataroot=str(mini_root))
    assert tokens == table["scene-0103"] + table["scene-0916"]
    assert len(table["scene-0103"]) == 43


def test_agent_sample_by_hand_from_the_records(mini, mini_val):
    # Speed, heading change rate and the past point, computed here from the annotation
    # records: this dataroot's samples are exactly 0.5 s apart.
    checked = 0
    for token in mini_val:
        s = mini.agent_sample(token)
        instance, sample = token.split("_")
        now = mini.record("sample_annotation", mini.annotation_token(instance, sample))
        assert s.instance_token == instance and s.sample_token == sample and s.token == token
        assert s.translation.tolist() == now["translation"] and s.rotation.tolist() == now["rotation"]
        assert s.category == now["category_name"]
        assert s.map_name == mini.map_name(sample)
        if now["prev"] == "":
            assert np.isnan(s.speed_mps) and np.isnan(s.acceleration_mps2) and s.past_global.shape == (0, 2)
            continue
        prev = mini.record("sample_annotation", now["prev"])
        dt = 1e-6 * mini.record("sample", sample)["timestamp"] - 1e-6 * mini.record("sample", prev["sample_token"])["timestamp"]
        assert dt == pytest.approx(0.5, abs=1e-6)
        step = (np.array(now["translation"][:2]) - np.array(prev["translation"][:2])) / dt
        assert s.speed_mps == pytest.approx(np.hypot(*step), rel=1e-12)
        assert s.past_global[0].tolist() == prev["translation"][:2]
        # The agent frame: the previous position rotated by -(yaw - pi/2) about the present.
        d = np.array(prev["translation"][:2]) - np.array(now["translation"][:2])
        a = np.pi / 2 - s.yaw_rad
        assert s.past_agent[0] == pytest.approx([np.cos(a) * d[0] - np.sin(a) * d[1],
                                                 np.sin(a) * d[0] + np.cos(a) * d[1]], abs=1e-9)
        checked += 1
    assert checked > 30


def test_past_and_future_lengths_follow_the_seconds(mini, mini_val):
    # At most int(2 * seconds) annotations each way (2 Hz keyframes).
    for token in mini_val[:10]:
        s = mini.agent_sample(token, past_s=1.0, future_s=3.0)
        assert len(s.past_global) <= 2 and len(s.future_global) == 6  # the split holds 6 s futures
        full = mini.agent_sample(token)
        assert np.array_equal(s.future_global, full.future_global[:6])
        assert np.array_equal(s.past_global, full.past_global[: len(s.past_global)])
        none = mini.agent_sample(token, past_s=0.0, future_s=0.0)
        assert none.past_global.shape == (0, 2) and none.future_agent.shape == (0, 2)


def test_nan_kinematics_where_the_devkit_gives_null(mini):
    reference = json.loads(require_shared("reference/helper_scene-0103.json").read_text())
    nulls = 0
    for token, ref in reference.items():
        s = mini.agent_sample(token)
        for ours, key in ((s.speed_mps, "velocity"), (s.acceleration_mps2, "acceleration"),
                          (s.heading_change_rate_radps, "heading_change_rate")):
            if ref[key] is None:
                nulls += 1
                assert np.isnan(ours), (token, key)
            else:
                assert ours == pytest.approx(ref[key], abs=1e-6), (token, key)
        for key, ours in (("past_2s_agent", s.past_agent), ("past_2s_global", s.past_global),
                          ("future_6s_agent", s.future_agent), ("future_6s_global", s.future_global)):
            assert ours.shape == (len(ref[key]), 2), (token, key)
            if ref[key]:
                assert ours == pytest.approx(np.array(ref[key]), abs=1e-6), (token, key)
        k = s.model_kinematics()
        assert k.dtype == np.float32 and k[3] == (0.0 if ref["velocity"] is None else 1.0)
    assert nulls > 0, "the reference has agents without a previous annotation"


def test_arrays_are_read_only_views_that_keep_the_sample(mini, mini_val):
    s = mini.agent_sample(mini_val[0])
    future = s.future_agent
    assert future.dtype == np.float64 and future.shape == (12, 2) and not future.flags.owndata
    assert not future.flags.writeable
    with pytest.raises(ValueError):
        future[0, 0] = 1.0
    kept = future.copy()
    del s
    gc.collect()
    assert np.array_equal(future, kept)  # the view holds the C++ sample


def test_records_have_the_devkits_fields(mini, mini_root, mini_val):
    raw = json.loads((mini_root / "v1.0-mini/sample_annotation.json").read_text())
    by_token = {r["token"]: r for r in raw[:200]}
    for token, expected in by_token.items():
        got = mini.record("sample_annotation", token)
        for key in ("token", "sample_token", "instance_token", "translation", "size", "rotation", "prev", "next"):
            assert got[key] == expected[key], (token, key)
    sample = mini.record("sample", mini_val[0].split("_")[1])
    anns = [r["token"] for r in raw if r["sample_token"] == sample["token"]]
    assert sample["anns"] == anns  # file order, as the devkit's sample['anns']
    with pytest.raises(KeyError):
        mini.record("sample", "0" * 32)
    with pytest.raises(ValueError, match="sample_data"):
        mini.record("sample_data", "0" * 32)


# ---- against the CLI ----------------------------------------------------------------


def test_info_equals_the_cli(cli, mini, mini_root):
    summary = cli.run("nuscenes", "info", "--dataroot", str(mini_root), "--version", "v1.0-mini", "--quiet")
    del summary["load_seconds"]
    assert mini.info() == summary


def test_helper_records_equal_the_cli(cli, mini, mini_root, mini_val, tmp_path):
    cli.run("nuscenes", "helper", "--dataroot", str(mini_root), "--split", "mini_val", "--out",
            str(tmp_path / "helper.json"), "--quiet")
    theirs = json.loads((tmp_path / "helper.json").read_text())
    ours = mini.helper_records(mini_val)
    assert list(ours) == mini_val  # split order (the CLI's file is sorted by token)
    assert ours == theirs  # the same doubles: JSON numbers round-trip exactly
    # The attributes carry the same numbers.
    for token in mini_val:
        s, r = mini.agent_sample(token), theirs[token]
        assert s.future_agent.tolist() == r["future_6s_agent"] and s.past_global.tolist() == r["past_2s_global"]
        if r["velocity"] is None:
            assert np.isnan(s.speed_mps)
        else:
            assert s.speed_mps == r["velocity"]


@pytest.mark.parametrize("maps", [None, "boston-seaport"])
def test_futures_equal_the_cli(cli, mini, mini_root, tmp_path, maps):
    flags = ["--maps", maps] if maps else []
    summary = cli.run("nuscenes", "futures", "--dataroot", str(mini_root), "--split", "mini_train", "--out",
                      str(tmp_path / "f.npy"), "--states-out", str(tmp_path / "s.npy"), "--quiet", *flags)
    f = mini.futures("mini_train", maps=maps)
    assert f.futures.dtype == np.float32 and f.states.dtype == np.float32
    assert np.array_equal(f.futures, np.load(tmp_path / "f.npy"))
    assert np.array_equal(f.states, np.load(tmp_path / "s.npy"))
    assert (len(f.tokens), f.skipped_short, f.skipped_map) == (summary["n"], summary["skipped_short"],
                                                               summary["skipped_map"])
    assert f.unknown_states == summary["states_nan_to_zero"]
    if maps:
        assert f.skipped_map > 0 and all(mini.map_name(t.split("_")[1]) == maps for t in f.tokens)


def test_errors_carry_the_clis_message(cli, mini, mini_root, tmp_path):
    stderr = cli.error("nuscenes", "helper", "--dataroot", str(mini_root), "--split", "nope", "--out",
                       str(tmp_path / "h.json"))
    with pytest.raises(ValueError) as error:
        mini.split("nope")
    assert f"covernet: error: {error.value}\n" in stderr
    missing = str(tmp_path / "absent")
    stderr = cli.error("nuscenes", "info", "--dataroot", missing, "--version", "v1.0-mini")
    with pytest.raises(FileNotFoundError) as error:
        nuscenes.Dataroot(missing, "v1.0-mini")
    assert error.value.errno == errno.ENOENT
    assert f"covernet: error: {error.value}\n" in stderr
    bad = "0" * 32 + "_" + "1" * 32
    stderr = cli.error("raster", "--dataroot", str(mini_root), "--token", bad, "--out", str(tmp_path / "r.png"))
    with pytest.raises(ValueError) as error:
        mini.agent_sample(bad)
    assert f"covernet: error: {error.value}\n" in stderr
    with pytest.raises(ValueError, match="past_s"):
        mini.agent_sample(bad, past_s=-1.0)


def test_missing_table_file_is_file_not_found(mini_root, tmp_path):
    # A version folder without its tables.
    (tmp_path / "v1.0-mini").mkdir()
    with pytest.raises(FileNotFoundError) as error:
        nuscenes.Dataroot(tmp_path, "v1.0-mini")
    assert str(tmp_path / "v1.0-mini") in str(error.value)


def test_loading_releases_the_gil(mini_root, gil_probe):
    # A Python thread ticks while the tables load: it could not if the GIL were held.
    inside, seconds = gil_probe(lambda: nuscenes.Dataroot(mini_root, "v1.0-mini"))
    assert inside > 0, f"no Python thread ran during {seconds:.3f} s of loading"
