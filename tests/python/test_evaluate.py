"""covernet.metrics.evaluate: a whole submission scored as `covernet evaluate` scores it,
compared with the CLI's METRICS.json on the real mini_val, and its errors."""

import json
from pathlib import Path

import numpy as np
import pytest

from covernet import metrics, physics


@pytest.fixture(scope="module")
def submission(mini, mini_val, tmp_path_factory) -> Path:
    """mini_val with three modes each (three of covernet.physics' motion models) of unequal
    probabilities: a submission whose top-k columns differ."""
    records = []
    for token in mini_val:
        sample = mini.agent_sample(token)
        k = physics.kinematics(sample)
        modes = [physics.constant_velocity_heading(k), physics.constant_acceleration_and_heading(k),
                 physics.constant_speed_and_yaw_rate(k)]
        records.append({"instance": sample.instance_token, "sample": sample.sample_token,
                        "prediction": np.stack(modes).tolist(), "probabilities": [0.2, 0.5, 0.3]})
    path = tmp_path_factory.mktemp("evaluate") / "submission.json"
    path.write_text(json.dumps(records))
    return path


@pytest.fixture(scope="module")
def cli_metrics(cli, mini_root, submission) -> dict:
    out = submission.parent / "METRICS.json"
    cli.run("evaluate", "--dataroot", str(mini_root), "--predictions", str(submission), "--out", str(out), "--quiet")
    return json.loads(out.read_text())


def test_equals_covernet_evaluate(mini_root, mini, submission, cli_metrics):
    got = metrics.evaluate(submission, mini_root)
    assert got == cli_metrics
    assert list(got["devkit"]) == ["MinFDEK", "MinADEK", "MissRateTopK_2", "OffRoadRate"]
    assert got["n"] == 61
    # A loaded Dataroot, the records themselves (dicts and devkit Predictions), any threads.
    records = json.loads(submission.read_text())
    assert metrics.evaluate(records, mini, threads=1) == cli_metrics
    assert metrics.evaluate(records, mini, threads=3) == cli_metrics
    from covernet.devkit import Prediction

    objects = [Prediction(r["instance"], r["sample"], np.array(r["prediction"]), np.array(r["probabilities"]))
               for r in records]
    assert metrics.evaluate(objects, mini) == cli_metrics


def test_no_off_road_equals_the_cli(cli, mini_root, mini, submission, tmp_path):
    out = tmp_path / "METRICS.json"
    cli.run("evaluate", "--dataroot", str(mini_root), "--predictions", str(submission), "--out", str(out),
            "--no-off-road", "--quiet")
    assert metrics.evaluate(submission, mini, off_road=False) == json.loads(out.read_text())


def test_devkit_config(mini, submission, cli_metrics):
    # The devkit's own config file's content is the default; a subset, other ks and a
    # PredictionConfig-like object pick from the same numbers.
    assert metrics.evaluate(submission, mini, config=metrics.DEFAULT_CONFIG) == cli_metrics
    config = {"seconds": 6, "metrics": [
        {"name": "MinADEK", "k_to_report": [5, 1], "aggregators": [{"name": "RowMean"}]},
        {"name": "MissRateTopK", "k_to_report": [10], "tolerance": 2, "aggregators": [{"name": "RowMean"}]}]}

    class PredictionConfig:
        def serialize(self):
            return config

    for given in (config, PredictionConfig()):
        got = metrics.evaluate(submission, mini, config=given)
        ade, miss = cli_metrics["devkit"]["MinADEK"]["RowMean"], cli_metrics["devkit"]["MissRateTopK_2"]["RowMean"]
        assert got["devkit"] == {"MinADEK": {"RowMean": [ade[1], ade[0]]}, "MissRateTopK_2": {"RowMean": [miss[2]]}}
        assert got["paper"] == cli_metrics["paper"]
    with pytest.raises(ValueError, match="Cannot deserialize Aggregator RowMax"):
        metrics.evaluate(submission, mini, config={"metrics": [
            {"name": "MinADEK", "k_to_report": [1], "aggregators": [{"name": "RowMax"}]}]})
    with pytest.raises(ValueError, match="Cannot deserialize function Nope"):
        metrics.evaluate(submission, mini, config={"metrics": [{"name": "Nope", "aggregators": []}]})


def test_errors_are_the_clis(cli, mini_root, mini, submission, tmp_path):
    records = json.loads(submission.read_text())
    bad = [dict(r) for r in records]
    bad[3] = dict(bad[3], instance="0" * 32)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    message = cli.error("evaluate", "--dataroot", str(mini_root), "--predictions", str(path), "--out",
                        str(tmp_path / "m.json"), "--quiet").strip().removeprefix("covernet: error: ")
    assert message.startswith(f"{path}: record 3: unknown token")
    with pytest.raises(ValueError) as error:
        metrics.evaluate(path, mini)
    assert str(error.value) == message
    # The records given from Python are named "submission".
    with pytest.raises(ValueError, match=r"^submission: record 3: unknown token"):
        metrics.evaluate(bad, mini)
    too_many = [dict(records[0], prediction=records[0]["prediction"] * 9, probabilities=[0.1] * 27)]
    with pytest.raises(ValueError, match=r"^submission: record 0"):
        metrics.evaluate(too_many, mini)
    with pytest.raises(ValueError, match="no predictions"):
        metrics.evaluate([], mini)
    with pytest.raises(FileNotFoundError) as missing:
        metrics.evaluate(tmp_path / "absent.json", mini)
    assert str(tmp_path / "absent.json") in str(missing.value)
    with pytest.raises(FileNotFoundError):
        metrics.evaluate(submission, tmp_path / "no-dataroot")
    # A dataroot without the map expansion: OffRoadRate's missing map, as the CLI says it.
    no_maps = tmp_path / "no-maps"
    (no_maps / "maps").mkdir(parents=True)
    (no_maps / "v1.0-mini").symlink_to(mini_root / "v1.0-mini")
    (no_maps / "maps" / "prediction").symlink_to(mini_root / "maps" / "prediction")
    message = cli.error("evaluate", "--dataroot", str(no_maps), "--predictions", str(submission), "--out",
                        str(tmp_path / "m.json"), "--quiet").strip().removeprefix("covernet: error: ")
    with pytest.raises(FileNotFoundError) as missing:
        metrics.evaluate(submission, no_maps)
    assert str(missing.value) == message
    assert metrics.evaluate(submission, no_maps, off_road=False)["n"] == 61
    with pytest.raises(ValueError, match="threads"):
        metrics.evaluate(submission, mini, threads=-1)


def test_releases_the_gil(mini, submission, gil_probe):
    records = json.loads(submission.read_text())[:10]
    inside, seconds = gil_probe(lambda: metrics.evaluate(records, mini, threads=1))
    assert inside > 0, f"no tick in {seconds:.2f} s of evaluate"
