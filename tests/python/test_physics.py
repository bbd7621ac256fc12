"""covernet.physics and covernet.devkit.physics: the motion models on hand-computed
kinematics, the oracle's choice, the devkit-style classes on v1.0-mini against
``covernet predict`` (the CLI's submission JSON, bit for bit), and, with COVERNET_DEVKIT,
against the devkit's own baselines."""

import json
import math

import numpy as np
import pytest

from covernet import devkit, physics
from covernet.devkit import Prediction

# (x, y, vx, vy, ax, ay, speed, yaw_rate, acceleration, yaw)
EAST = (10.0, 20.0, 2.0, 0.0, 2.0, 0.0, 2.0, 0.0, 2.0, 0.0)


def test_constant_velocity_heading_by_hand():
    path = physics.constant_velocity_heading(EAST)
    assert path.shape == (12, 2) and path.dtype == np.float64
    t = np.arange(1, 13) * 0.5
    assert np.array_equal(path, np.stack([10.0 + 2.0 * t, np.full(12, 20.0)], axis=1))
    assert physics.constant_velocity_heading(EAST, 3).shape == (6, 2)
    assert physics.constant_velocity_heading(EAST, 1, frequency_hz=4).shape == (4, 2)


def test_constant_acceleration_and_heading_by_hand():
    # vy = 2, ay = 2: y = 2 t + t^2 (the devkit test's answer 1.25, 3, 5.25, ...).
    path = physics.constant_acceleration_and_heading((0, 0, 0, 2, 0, 2, 2, 0.05, 2, 0))
    t = np.arange(1, 13) * 0.5
    assert path[:, 0] == pytest.approx(np.zeros(12)) and path[:, 1] == pytest.approx(2 * t + t * t, abs=1e-12)


def test_constant_speed_and_yaw_rate_by_hand():
    # 2 m/s for 0.5 s steps of 1 m, turning a quarter after each step: a unit square.
    k = (0, 0, 2, 0, 0, 0, 2, math.pi, 0, 0)
    path = physics.constant_speed_and_yaw_rate(k, 2)
    assert path == pytest.approx(np.array([[1, 0], [1, 1], [0, 1], [0, 0]]), abs=1e-12)


def test_constant_magnitude_accel_and_yaw_rate_by_hand():
    # Speed 2, 3, 4, 5 m/s over 0.5 s steps, heading east: x = 1, 2.5, 4.5, 7.
    path = physics.constant_magnitude_accel_and_yaw_rate(EAST, 2)
    assert path == pytest.approx(np.array([[11, 20], [12.5, 20], [14.5, 20], [17, 20]]), abs=1e-12)


def test_oracle_picks_the_closest_model_and_the_first_on_a_tie():
    k = (0, 0, 2, 0, 1, 0, 2, 0.3, 1, 0)
    for index, name in enumerate(physics.MOTION_MODELS):
        truth = getattr(physics, name)(k) + 0.01
        chosen, path = physics.physics_oracle(k, truth)
        assert chosen == index and np.array_equal(path, getattr(physics, name)(k)), name
    # No acceleration, no turn: all four paths are the same; the first wins.
    still = (0, 0, 1, 0, 0, 0, 1, 0, 0, 0)
    assert physics.physics_oracle(still, physics.constant_velocity_heading(still))[0] == 0
    with pytest.raises(ValueError, match=r"ground_truth: expected \(12, 2\)"):
        physics.physics_oracle(k, np.zeros((10, 2)))


def test_bad_horizons_and_kinematics():
    with pytest.raises(ValueError, match="multiple of 0.5"):
        physics.constant_velocity_heading(EAST, 2.25)
    with pytest.raises(ValueError, match="10"):
        physics.constant_velocity_heading(EAST[:9])
    with pytest.raises(AssertionError, match="divisible by 0.5"):
        devkit.ConstantVelocityHeading(2.23, None)
    devkit.PhysicsOracle(5.5, None)


def test_prediction_checks_as_the_devkit():
    p = Prediction("i", "s", np.ones((2, 12, 2)), np.array([0.4, 0.6]))
    assert p.number_of_modes == 2
    assert Prediction.deserialize(json.loads(json.dumps(p.serialize()))) == p
    with pytest.raises(ValueError, match="three dimensions"):
        Prediction("i", "s", np.ones((12, 2)), np.array([1.0]))
    with pytest.raises(ValueError, match="same number of probabilities"):
        Prediction("i", "s", np.ones((2, 12, 2)), np.array([1.0]))
    with pytest.raises(ValueError, match="more than 25 modes"):
        Prediction("i", "s", np.ones((26, 12, 2)), np.ones(26))


# ---- v1.0-mini ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def helper(mini_root):
    return devkit.PredictHelper(devkit.NuScenes("v1.0-mini", dataroot=str(mini_root), verbose=False))


@pytest.fixture(scope="module")
def cli_predictions(cli, mini_root, tmp_path_factory):
    out = {}
    d = tmp_path_factory.mktemp("predict")
    for model in physics.MODELS:
        path = d / f"{model}.json"
        cli.run("predict", "--dataroot", str(mini_root), "--split", "mini_val", "--model", model, "--out", str(path),
                "--quiet")
        out[model] = json.loads(path.read_text())
    return out


def test_predictions_equal_the_cli(mini, mini_val, helper, cli_predictions):
    models = {"constant_velocity_heading": devkit.ConstantVelocityHeading(6, helper),
              "physics_oracle": devkit.PhysicsOracle(6, helper)}
    for name, records in cli_predictions.items():
        assert [f"{r['instance']}_{r['sample']}" for r in records] == mini_val
        theirs = np.array([r["prediction"][0] for r in records])
        assert np.array_equal(physics.predict(mini, mini_val, name), theirs), name
        for token, record in list(zip(mini_val, records))[::7]:
            p = models[name](token)
            assert isinstance(p, Prediction) and p.prediction.shape == (1, 12, 2)
            assert np.array_equal(p.probabilities, [1])
            assert p.serialize() == record, (name, token)  # the CLI's record, number for number


def test_kinematics_from_any_helper(helper, mini_val):
    # The devkit's own steps (records, quaternion yaw, NaN as 0) through a helper that is
    # not covernet's, against the C++ kinematics of the agent sample.
    class Other:
        def __getattr__(self, name):
            return getattr(helper, name)

    for token in mini_val[::9]:
        i, s = token.split("_")
        mine = physics.kinematics(helper._dataset.agent_sample(token))
        assert devkit.physics._kinematics_from_tokens(helper, i, s) == mine
        assert devkit.physics._kinematics_from_tokens(Other(), i, s) == pytest.approx(mine, abs=1e-9)
        annotation = helper.get_sample_annotation(i, s)
        assert mine[:2] == tuple(annotation["translation"][:2])
        speed = helper.get_velocity_for_agent(i, s)
        assert mine[6] == (0.0 if np.isnan(speed) else speed)
        assert math.hypot(mine[2], mine[3]) == pytest.approx(mine[6], abs=1e-12)


def test_unknown_tokens_and_short_futures(mini, helper, mini_val):
    with pytest.raises(KeyError):
        devkit.ConstantVelocityHeading(6, helper)(mini_val[0].split("_")[0] + "_" + "0" * 32)
    with pytest.raises(ValueError, match="unknown model 'kalman'"):
        physics.predict(mini, mini_val[:1], "kalman")
    # The last sample of a scene has no future: the devkit's assertion, and the CLI's error.
    ann = helper.get_sample_annotation(*mini_val[0].split("_"))
    while ann["next"]:
        ann = mini.record("sample_annotation", ann["next"])
    last = f"{ann['instance_token']}_{ann['sample_token']}"
    with pytest.raises(AssertionError, match="6 seconds"):
        devkit.PhysicsOracle(6, helper)(last)
    with pytest.raises(ValueError, match="the oracle needs 12"):
        physics.predict(mini, [last], "physics_oracle")
    assert physics.predict(mini, [last], "constant_velocity_heading").shape == (1, 12, 2)


def test_equals_the_devkits_baselines(helper, mini_root, mini_val):
    from test_devkit import _devkit

    ns, prediction, *_ = _devkit()
    models = pytest.importorskip("nuscenes.prediction.models.physics")
    theirs = prediction.PredictHelper(ns.NuScenes("v1.0-mini", dataroot=str(mini_root), verbose=False))
    for token in mini_val[::10]:
        for ours, reference in ((devkit.ConstantVelocityHeading(6, helper), models.ConstantVelocityHeading(6, theirs)),
                                (devkit.PhysicsOracle(6, helper), models.PhysicsOracle(6, theirs))):
            a, b = ours(token), reference(token)
            assert a.prediction.shape == b.prediction.shape
            assert np.allclose(a.prediction, b.prediction, rtol=0, atol=1e-6), token
