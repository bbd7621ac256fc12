"""covernet.devkit.metrics: the devkit's metric classes and helpers on hand-computed
values, its OffRoadRate cases (the devkit test's points and answers) on the real maps,
and whole-split numbers against ``covernet evaluate``'s METRICS.json."""

import json

import numpy as np
import pytest

from covernet import devkit
from covernet.devkit import Prediction
from covernet.devkit import metrics as m


def _prediction(modes, probabilities, sample="s"):
    return Prediction("i", sample, np.asarray(modes, dtype=np.float64), np.asarray(probabilities, dtype=np.float64))


def test_the_devkits_public_names_are_offered():
    names = ["returns_2d_array", "mean_distances", "max_distances", "final_distances", "miss_max_distances",
             "rank_metric_over_top_k_modes", "miss_rate_top_k", "min_ade_k", "min_fde_k", "stack_ground_truth",
             "SerializableFunction", "Aggregator", "RowMean", "Metric", "desired_number_of_modes", "MinADEK",
             "MinFDEK", "MissRateTopK", "OffRoadRate", "deserialize_aggregator", "deserialize_metric",
             "flatten_metrics"]
    assert [n for n in names if not hasattr(m, n)] == []


def test_top_k_metrics_by_hand():
    # Ground truth along +x; mode 0 one metre off to the side, mode 1 on it but stopping
    # short at the end by 3 m, mode 2 two metres off. Probabilities rank 2, 0, 1.
    t = np.arange(1, 5, dtype=np.float64)
    truth = np.stack([t, np.zeros(4)], axis=1)
    modes = [truth + [0, 1], np.stack([t, np.zeros(4)], axis=1) - [[0, 0], [0, 0], [0, 0], [3, 0]], truth + [0, 2]]
    p = _prediction(modes, [0.3, 0.2, 0.5])
    ade = m.MinADEK([1, 2, 3, 5], [m.RowMean()])(truth, p)
    # ADE: mode 0 = 1, mode 1 = 3/4, mode 2 = 2. Top 1: mode 2; top 2: + mode 0; top 3: all.
    assert ade.tolist() == [[2.0, 1.0, 0.75, 0.75]]
    fde = m.MinFDEK([1, 3], [m.RowMean()])(truth, p)
    assert fde.tolist() == [[2.0, 1.0]]
    miss = m.MissRateTopK([1, 2, 3], [m.RowMean()], tolerance=1.0)(truth, p)
    # A miss is max distance >= 1: modes 2 (2 m), 0 (1 m, the boundary) and 1 (3 m) all miss.
    assert miss.tolist() == [[True, True, True]]
    assert m.MissRateTopK([1, 2, 3], [m.RowMean()], tolerance=2.5)(truth, p).tolist() == [[False, False, False]]
    assert m.MinADEK([1], []).shape == 1 and m.MissRateTopK([1, 5], [], 2).name == "MissRateTopK_2"


def test_row_mean_serialize_and_flatten():
    rows = np.array([[1.0, 2.0], [3.0, 6.0]])
    assert m.RowMean()(rows) == [2.0, 4.0]
    metrics = [m.MinADEK([1, 5], [m.RowMean()]), m.MissRateTopK([1, 5], [m.RowMean()], tolerance=2.5)]
    config = [x.serialize() for x in metrics]
    assert config == [{"k_to_report": [1, 5], "name": "MinADEK", "aggregators": [{"name": "RowMean"}]},
                      {"k_to_report": [1, 5], "name": "MissRateTopK", "aggregators": [{"name": "RowMean"}],
                       "tolerance": 2.5}]
    back = [m.deserialize_metric(c, None) for c in config]
    assert [b.name for b in back] == ["MinADEK", "MissRateTopK_2.5"] and back[1].tolerance == 2.5
    results = {"MinADEK": {"RowMean": [1.5, 1.0]}, "MissRateTopK_2.5": {"RowMean": [0.5, 0.25]}}
    assert m.flatten_metrics(results, back) == {"MinADEK_1": 1.5, "MinADEK_5": 1.0, "MissRateTopK_2.5_1": 0.5,
                                                "MissRateTopK_2.5_5": 0.25}
    with pytest.raises(ValueError, match="Cannot deserialize Aggregator Median"):
        m.deserialize_aggregator({"name": "Median"})
    with pytest.raises(ValueError, match="Cannot deserialize function HitRate"):
        m.deserialize_metric({"name": "HitRate", "aggregators": []}, None)
    with pytest.raises(TypeError):
        m.Metric()  # abstract, as the devkit's


def test_returns_2d_array():
    assert m.returns_2d_array(lambda: 2)().tolist() == [[2]]
    assert m.returns_2d_array(lambda: np.arange(3))().shape == (1, 3)
    assert m.returns_2d_array(lambda: np.ones((2, 3)))().shape == (2, 3)


# ---- OffRoadRate on the real maps ---------------------------------------------------------


@pytest.fixture(scope="module")
def helper(mini_root):
    return devkit.PredictHelper(devkit.NuScenes("v1.0-mini", dataroot=str(mini_root), verbose=False))


# The devkit's test_metrics.py TestOffRoadRate cases: (map, modes, off-road fraction on
# the full nuScenes maps). ../shared/data's maps are clipped to about 80 m around the mini
# scenes, so there the devkit itself gives other fractions: DEVKIT_HERE (its OffRoadRate on
# this dataroot, checked live by test_off_road_rate_equals_the_devkit).
OFF_ROAD_CASES = [
    ("boston-seaport", [[(486.91778944573264, 812.8782745377198), (487.3648565923963, 813.7269620253566),
                         (487.811923719944, 814.5756495230632), (488.2589908474917, 815.4243370207698)],
                        [(486.91778944573264, 812.8782745377198), (487.3648565923963, 813.7269620253566),
                         (487.811923719944, 814.5756495230632), (0, 0)],
                        [(0, 0), (0, 1), (0, 2), (0, 3)]], 2 / 3),
    ("singapore-onenorth", [[[965.8515334916171, 535.711518726687], [963.6475430050381, 532.9713854167148],
                             [961.4435525191437, 530.231252106192], [959.239560587773, 527.4911199583674]],
                            [[508.8742570078554, 875.3458194583762], [505.2029816111618, 877.7929160023881],
                             [501.5317062144682, 880.2400125464], [497.86043081777467, 882.6871090904118]],
                            [[0, 0], [0, 1], [0, 2], [0, 3]]], 1 / 3),
    ("singapore-queenstown", [[[744.8769428947988, 2508.398411382534], [747.7808552527478, 2507.131371270205],
                               [750.7893530020073, 2506.1385301483474], [751, 2506]],
                              [[-100, 0], [-10, 100], [0, 2], [-20, 70]]], 1 / 2),
    ("singapore-hollandvillage", [[(1150.811356677105, 1598.0397224872172), (1158.783061670897, 1595.5210995059333),
                                   (1166.7543904812692, 1593.0012894706226), (1174.6895821186222, 1590.3704726754975)],
                                  [(1263.841977478558, 943.4546342496925), (1262.3235250519404, 944.6782247770625),
                                   (1260.8163412684773, 945.9156425437817), (1259.3272449205788, 947.1747683330505)]],
     0.0),
]
DEVKIT_HERE = [1.0, 1.0, 1.0, 0.5]


def _off_road(rate, helper, monkeypatch, map_name, modes):
    monkeypatch.setattr(helper, "get_map_name_from_sample_token", lambda sample: map_name)
    return rate(np.array([]), _prediction(modes, [1 / len(modes)] * len(modes)))


def test_off_road_rate_devkit_cases(helper, monkeypatch):
    rate = m.OffRoadRate(helper, [m.RowMean()])
    assert sorted(rate.drivable_area_polygons) == ["boston-seaport", "singapore-hollandvillage",
                                                   "singapore-onenorth", "singapore-queenstown"]
    assert rate.serialize() == {"name": "OffRoadRate", "aggregators": [{"name": "RowMean"}]}
    for (map_name, modes, _), answer in zip(OFF_ROAD_CASES, DEVKIT_HERE):
        assert _off_road(rate, helper, monkeypatch, map_name, modes).tolist() == [answer], map_name


def test_off_road_rate_at_the_agents(helper, mini_val, monkeypatch):
    # Every mini_val agent stands on the drivable area (the challenge's rule): a mode that
    # stays there is on the road; the same mode moved to negative coordinates leaves the
    # mask (a negative pixel index is off-road, as in the devkit).
    rate = m.OffRoadRate(helper, [m.RowMean()])
    for token in mini_val[::6]:
        i, s = token.split("_")
        x, y = helper.get_sample_annotation(i, s)["translation"][:2]
        map_name = helper.get_map_name_from_sample_token(s)
        still = [[[x, y]] * 12]
        assert _off_road(rate, helper, monkeypatch, map_name, still).tolist() == [0.0], token
        assert _off_road(rate, helper, monkeypatch, map_name, still + [[[-5.0, -5.0]] * 12]).tolist() == [0.5]
        monkeypatch.undo()


def test_off_road_rate_equals_the_devkit(helper, mini_root, monkeypatch):
    from test_devkit import _devkit

    ns, prediction, *_ = _devkit()
    devkit_metrics = pytest.importorskip("nuscenes.eval.prediction.metrics")
    data_classes = pytest.importorskip("nuscenes.eval.prediction.data_classes")
    theirs = prediction.PredictHelper(ns.NuScenes("v1.0-mini", dataroot=str(mini_root), verbose=False))
    reference = devkit_metrics.OffRoadRate(theirs, [devkit_metrics.RowMean()])
    ours = m.OffRoadRate(helper, [m.RowMean()])
    for map_name, modes, _ in OFF_ROAD_CASES:
        monkeypatch.setattr(theirs, "get_map_name_from_sample_token", lambda sample, n=map_name: n)
        modes = np.asarray(modes, dtype=np.float64)
        expected = reference(np.array([]), data_classes.Prediction("i", "s", modes, np.ones(len(modes)) / len(modes)))
        assert _off_road(ours, helper, monkeypatch, map_name, modes).tolist() == expected.tolist(), map_name


def test_interpolate_path():
    # 3 or fewer distinct points are tested as they are, repeats dropped in order.
    x, y = m.OffRoadRate.interpolate_path(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 5.0]]), 200)
    assert x.tolist() == [0.0, 1.0, 2.0] and y.tolist() == [0.0, 0.0, 5.0]
    # More: 200 points of a smoothing spline from the first point to about the last.
    line = np.stack([np.arange(12.0), 2 * np.arange(12.0)], axis=1)
    x, y = m.OffRoadRate.interpolate_path(line, 200)
    assert x.shape == (200,) and y == pytest.approx(2 * x, abs=1e-6)
    assert (x[0], x[-1]) == pytest.approx((0.0, 11.0), abs=1e-6)


# ---- a whole split against covernet evaluate ---------------------------------------------


def test_split_metrics_equal_covernet_evaluate(cli, mini_root, helper, tmp_path):
    predictions = tmp_path / "cvh.json"
    cli.run("predict", "--dataroot", str(mini_root), "--split", "mini_val", "--model", "constant_velocity_heading",
            "--out", str(predictions), "--quiet")
    cli.run("evaluate", "--dataroot", str(mini_root), "--predictions", str(predictions), "--out",
            str(tmp_path / "metrics.json"), "--quiet")
    reference = json.loads((tmp_path / "metrics.json").read_text())["devkit"]
    # The devkit's compute_metrics with predict_2020_icra.json, by hand over the classes.
    metrics = [m.deserialize_metric(c, helper) for c in (
        {"name": "MinFDEK", "k_to_report": [1, 5, 10], "aggregators": [{"name": "RowMean"}]},
        {"name": "MinADEK", "k_to_report": [1, 5, 10], "aggregators": [{"name": "RowMean"}]},
        {"name": "MissRateTopK", "k_to_report": [1, 5, 10], "tolerance": 2, "aggregators": [{"name": "RowMean"}]},
        {"name": "OffRoadRate", "aggregators": [{"name": "RowMean"}]})]
    rows = {metric.name: [] for metric in metrics}
    for record in json.loads(predictions.read_text()):
        p = Prediction.deserialize(record)
        truth = helper.get_future_for_agent(p.instance, p.sample, 6, in_agent_frame=False)
        for metric in metrics:
            rows[metric.name].append(metric(truth, p))
    results = {name: {"RowMean": m.RowMean()(np.vstack(r))} for name, r in rows.items()}  # [N, shape]
    assert list(results) == list(reference)
    for name in reference:
        assert results[name]["RowMean"] == pytest.approx(reference[name]["RowMean"], rel=1e-12, abs=1e-15), name
    flat = m.flatten_metrics(results, metrics)
    assert set(flat) == {"MinFDEK_1", "MinFDEK_5", "MinFDEK_10", "MinADEK_1", "MinADEK_5", "MinADEK_10",
                         "MissRateTopK_2_1", "MissRateTopK_2_5", "MissRateTopK_2_10", "OffRoadRate"}
