"""covernet.metrics: hand-computed values, numpy's own arithmetic, and (when
COVERNET_DEVKIT points at the devkit's python-sdk folder) the nuScenes devkit itself."""

import importlib

import numpy as np
import pytest

from covernet import metrics
from conftest import devkit_on_path

# Ground truth (0, 0), (0, 1); mode 0 is 5 m off at both points (3-4-5), mode 1 is on it
# at the first point and 2 m off at the last.
GROUND_TRUTH = np.array([[0.0, 0.0], [0.0, 1.0]])
MODES = np.array([GROUND_TRUTH + [3.0, 4.0], [[0.0, 0.0], [0.0, 3.0]]])


def test_per_mode_distances_by_hand():
    stacked = metrics.stack_ground_truth(GROUND_TRUTH, 2)
    assert stacked.shape == (2, 2, 2) and np.array_equal(stacked[1], GROUND_TRUTH)
    assert metrics.mean_distances(MODES, stacked).tolist() == [[5.0, 1.0]]
    assert metrics.max_distances(MODES, stacked).tolist() == [[5.0, 2.0]]
    assert metrics.final_distances(MODES, stacked).tolist() == [[5.0, 2.0]]
    # The boundary is a miss: max distance 2 >= tolerance 2.
    assert metrics.miss_max_distances(MODES, stacked, 2.0).tolist() == [[True, True]]
    assert metrics.miss_max_distances(MODES, stacked, 2.5).tolist() == [[True, False]]


def test_top_k_by_hand():
    stacked = metrics.stack_ground_truth(GROUND_TRUTH, 2)
    # Mode 1 most probable: it is the best already at k = 1.
    p = np.array([0.3, 0.7])
    assert metrics.min_ade_k(MODES, stacked, p).tolist() == [[1.0, 1.0]]
    assert metrics.min_fde_k(MODES, stacked, p).tolist() == [[2.0, 2.0]]
    # Mode 0 most probable: k = 1 gets its 5 m, k = 2 the better mode.
    p = np.array([0.7, 0.3])
    assert metrics.min_ade_k(MODES, stacked, p).tolist() == [[5.0, 1.0]]
    miss = metrics.miss_rate_top_k(MODES, stacked, p, 2.5)
    assert miss.dtype == np.bool_ and miss.tolist() == [[True, False]]
    # Ties: the later mode ranks first (np.flip(np.argsort(p))).
    assert metrics.min_ade_k(MODES, stacked, np.array([0.5, 0.5])).tolist() == [[1.0, 1.0]]
    assert metrics.rank_metric_over_top_k_modes(np.array([[1.0, 5.0]]), np.array([0.5, 0.5]), "min").tolist() == [
        [5.0, 1.0]]
    assert metrics.rank_metric_over_top_k_modes(np.array([[1.0, 5.0, 3.0]]), np.array([0.5, 0.2, 0.3]),
                                                "max").tolist() == [[1.0, 3.0, 5.0]]
    # desired_number_of_modes: k beyond the modes takes the last column.
    results = np.array([[5.0, 1.0]])
    assert metrics.desired_number_of_modes(results, [1, 5, 10]).tolist() == [[5.0, 1.0, 1.0]]


def test_devkit_shapes():
    rng = np.random.default_rng(1)
    batch = rng.normal(size=(3, 4, 12, 2))
    truth = rng.normal(size=(3, 4, 12, 2))
    assert metrics.mean_distances(batch, truth).shape == (3, 4)
    assert metrics.final_distances(batch, truth).shape == (3, 4)
    assert metrics.min_ade_k(batch, truth, rng.random((3, 4))).shape == (3, 4)
    # One prediction [modes, T, 2] -> [1, modes]; one trajectory [T, 2] -> [[value]].
    assert metrics.mean_distances(batch[0], truth[0]).shape == (1, 4)
    assert metrics.max_distances(batch[0, 0], truth[0, 0]).shape == (1, 1)
    assert metrics.final_distances(batch[0, 0], truth[0, 0]).shape == (1, 1)
    # The devkit's final_distances squeezes: one mode in a batch of three gives [1, 3].
    assert metrics.final_distances(batch[:, :1], truth[:, :1]).shape == (1, 3)
    assert metrics.mean_distances(batch[:, :1], truth[:, :1]).shape == (3, 1)
    # An unstacked ground truth broadcasts, as in the devkit's subtraction.
    assert np.array_equal(metrics.mean_distances(batch[0], truth[0, 0]),
                          metrics.mean_distances(batch[0], metrics.stack_ground_truth(truth[0, 0], 4)))


@pytest.mark.parametrize("horizon", [1, 5, 12, 300])
def test_equals_numpy_bit_for_bit(horizon):
    # The devkit's own expressions on float64: ADE sums as numpy does (pairwise).
    rng = np.random.default_rng(horizon)
    trajs = rng.normal(size=(5, 6, horizon, 2)) * 1000
    truth = rng.normal(size=(5, 6, horizon, 2)) * 1000
    norms = np.linalg.norm(trajs - truth, axis=-1)
    assert np.array_equal(metrics.mean_distances(trajs, truth), np.mean(norms, axis=-1))
    assert np.array_equal(metrics.max_distances(trajs, truth), np.max(norms, axis=-1))
    assert np.array_equal(metrics.final_distances(trajs, truth), norms[..., -1])
    p = rng.random((5, 6))
    order = np.flip(p.argsort(axis=-1), axis=-1)
    expected = np.minimum.accumulate(np.take_along_axis(np.mean(norms, axis=-1), order, axis=-1), axis=-1)
    assert np.array_equal(metrics.min_ade_k(trajs, truth, p), expected)


def test_bad_input():
    stacked = metrics.stack_ground_truth(GROUND_TRUTH, 2)
    bad = MODES.copy()
    bad[1, 0, 1] = np.nan
    with pytest.raises(ValueError, match=r"stacked_trajs: element \[1, 0, 1\] is NaN"):
        metrics.mean_distances(bad, stacked)
    with pytest.raises(ValueError, match="do not broadcast"):
        metrics.mean_distances(MODES, np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"expected \(\.\.\., T, 2\)"):
        metrics.mean_distances(np.zeros((2, 12, 3)), np.zeros((2, 12, 3)))
    with pytest.raises(ValueError, match="Parameter ranking_func must be one of min or max. Received mean"):
        metrics.rank_metric_over_top_k_modes(np.zeros((1, 2)), np.zeros(2), "mean")
    with pytest.raises(ValueError, match="mode_probabilities"):
        metrics.min_ade_k(MODES, stacked, np.array([0.5, np.inf]))


def _devkit_metrics():
    devkit_on_path()
    try:
        return importlib.import_module("nuscenes.eval.prediction.metrics")
    except ImportError as error:
        pytest.skip(f"the devkit does not import here: {error}")


def test_equals_the_devkit():
    devkit = _devkit_metrics()
    rng = np.random.default_rng(5)
    for shape in ((25, 12, 2), (4, 7, 12, 2), (3, 1, 12, 2), (12, 2)):
        trajs = rng.normal(size=shape) * 20 + 500
        truth = rng.normal(size=shape) * 20 + 500
        for name in ("mean_distances", "max_distances", "final_distances"):
            ours, theirs = getattr(metrics, name)(trajs, truth), getattr(devkit, name)(trajs, truth)
            assert ours.shape == theirs.shape and np.array_equal(ours, theirs), (name, shape)
        if len(shape) < 3 or shape[-3] == 1:
            continue  # one mode in a batch: the devkit's final_distances squeeze makes its top-k [B, B]
        p = rng.random(shape[:-2])
        p[..., 0] = p[..., -1]  # a tie
        for name in ("min_ade_k", "min_fde_k"):
            ours, theirs = getattr(metrics, name)(trajs, truth, p), getattr(devkit, name)(trajs, truth, p)
            assert ours.shape == theirs.shape and np.array_equal(ours, theirs), (name, shape)
        for tolerance in (2.0, 40.0):
            ours = metrics.miss_rate_top_k(trajs, truth, p, tolerance)
            theirs = devkit.miss_rate_top_k(trajs, truth, p, tolerance)
            assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs)
    gt = rng.normal(size=(12, 2))
    assert np.array_equal(metrics.stack_ground_truth(gt, 5), devkit.stack_ground_truth(gt, 5))
