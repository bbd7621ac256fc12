"""The nuScenes prediction devkit's metric functions (nuscenes/eval/prediction/metrics.py
at d9de17a), under its names, arguments and return shapes, computed by covernet's C++
evaluation (covernet::eval, the numbers ``covernet evaluate`` reports) with the GIL
released.

Shapes as in the devkit: ``stacked_trajs`` is [batch, modes, T, 2] (or [modes, T, 2]) and
``stacked_ground_truth`` the same (``stack_ground_truth`` makes it from [T, 2]; any shape
that broadcasts against ``stacked_trajs`` is accepted, as numpy's subtraction in the
devkit accepts it). The per-mode functions return [batch, modes] (a 1-d result becomes
[1, modes], a scalar [[value]], as the devkit's ``returns_2d_array``); the top-k
functions return [batch, modes] where column j is the value over the j + 1 most probable
modes (ties rank the later mode first, as the devkit's ``np.flip(np.argsort(p))``).

Differences from the devkit, on purpose: coordinates are taken as float64 whatever their
dtype (the devkit computes float32 input in float32), the last axis must be 2 (x, y),
and NaN or infinite values raise ValueError instead of propagating.
"""

from __future__ import annotations

from typing import List, Sequence

import numpy as np

from covernet import _covernet

__all__ = [
    "desired_number_of_modes",
    "final_distances",
    "max_distances",
    "mean_distances",
    "min_ade_k",
    "min_fde_k",
    "miss_max_distances",
    "miss_rate_top_k",
    "rank_metric_over_top_k_modes",
    "stack_ground_truth",
]


def _finite(name: str, values: object) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64)
    bad = ~np.isfinite(array)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        what = "NaN" if np.isnan(array[index]) else "inf"
        raise ValueError(f"{name}: element [{', '.join(str(i) for i in index)}] is {what}")
    return array


def _two_d(result: np.ndarray) -> np.ndarray:
    # The devkit's returns_2d_array.
    if result.ndim == 0:
        return result.reshape(1, 1)
    if result.ndim == 1:
        return result[np.newaxis, :]
    return result


def _per_mode(function, stacked_trajs, stacked_ground_truth, squeeze: bool = False) -> np.ndarray:
    trajs = _finite("stacked_trajs", stacked_trajs)
    truth = _finite("stacked_ground_truth", stacked_ground_truth)
    try:
        a, b = np.broadcast_arrays(trajs, truth)
    except ValueError:
        raise ValueError(
            f"stacked_trajs has shape {trajs.shape}, stacked_ground_truth {truth.shape}: they do not broadcast"
        ) from None
    if a.ndim < 2 or a.shape[-1] != 2 or a.shape[-2] == 0:
        raise ValueError(f"stacked_trajs has shape {trajs.shape}, stacked_ground_truth {truth.shape}: "
                         "expected (..., T, 2) with T >= 1")
    lead = a.shape[:-2]
    horizon = a.shape[-2]
    rows = function(np.ascontiguousarray(a.reshape(-1, horizon, 2)), np.ascontiguousarray(b.reshape(-1, horizon, 2)))
    shape = lead
    if squeeze:
        # The devkit's final_distances squeezes each operand's [..., 1, 2] last points, so
        # every size-1 leading axis goes too (modes = 1 in a batch gives [1, batch]).
        squeezed = np.broadcast_shapes(tuple(d for d in trajs.shape[:-2] if d != 1),
                                       tuple(d for d in truth.shape[:-2] if d != 1))
        if int(np.prod(squeezed)) == rows.size:
            shape = squeezed
    return _two_d(rows.reshape(shape))


def mean_distances(stacked_trajs: np.ndarray, stacked_ground_truth: np.ndarray) -> np.ndarray:
    """Mean point-wise L2 distance of each mode to its ground truth (ADE): [batch, modes]
    float64, summed as numpy sums (pairwise) so it equals the devkit bit for bit."""
    return _per_mode(_covernet.mean_distances, stacked_trajs, stacked_ground_truth)


def max_distances(stacked_trajs: np.ndarray, stacked_ground_truth: np.ndarray) -> np.ndarray:
    """Max point-wise L2 distance of each mode to its ground truth: [batch, modes] float64."""
    return _per_mode(_covernet.max_distances, stacked_trajs, stacked_ground_truth)


def final_distances(stacked_trajs: np.ndarray, stacked_ground_truth: np.ndarray) -> np.ndarray:
    """L2 distance between each mode's last point and the ground truth's (FDE), float64.

    [batch, modes] as the devkit returns it, including its squeeze: size-1 leading axes
    are dropped before the 2-d rule, so [batch, 1, T, 2] gives [1, batch]."""
    return _per_mode(_covernet.final_distances, stacked_trajs, stacked_ground_truth, squeeze=True)


def miss_max_distances(stacked_trajs: np.ndarray, stacked_ground_truth: np.ndarray, tolerance: float) -> np.ndarray:
    """Per mode, True when its max point-wise distance is >= ``tolerance`` metres (a miss,
    the boundary included): bool [batch, modes]."""
    return max_distances(stacked_trajs, stacked_ground_truth) >= tolerance


def rank_metric_over_top_k_modes(metric_results: np.ndarray, mode_probabilities: np.ndarray,
                                 ranking_func: str) -> np.ndarray:
    """Column j: the min (``ranking_func`` "min") or max ("max") of ``metric_results`` over
    the j + 1 most probable modes. ``metric_results`` [batch, modes];
    ``mode_probabilities`` [batch, modes] or [modes]. Keeps a bool input's dtype."""
    if ranking_func not in ("min", "max"):
        raise ValueError(f"Parameter ranking_func must be one of min or max. Received {ranking_func}")
    original = np.asarray(metric_results)
    values = _finite("metric_results", original)
    if values.ndim != 2:
        raise ValueError(f"metric_results has shape {values.shape}, expected (batch, modes)")
    probabilities = _finite("mode_probabilities", mode_probabilities)
    try:
        probabilities = np.broadcast_to(probabilities, values.shape)
    except ValueError:
        raise ValueError(f"mode_probabilities has shape {probabilities.shape}, metric_results "
                         f"{values.shape}: expected (batch, modes) or (modes,)") from None
    sign = 1.0 if ranking_func == "min" else -1.0
    ranked = sign * _covernet.min_over_top_modes(np.ascontiguousarray(sign * values),
                                                 np.ascontiguousarray(probabilities))
    if original.dtype == np.bool_:
        return ranked.astype(np.bool_)
    return ranked


def miss_rate_top_k(stacked_trajs: np.ndarray, stacked_ground_truth: np.ndarray,
                    mode_probabilities: np.ndarray, tolerance: float) -> np.ndarray:
    """Column j: True when every one of the j + 1 most probable modes misses (max
    point-wise distance >= ``tolerance``): bool [batch, modes], the devkit's MissRateTopK
    before its mean over predictions."""
    miss = miss_max_distances(stacked_trajs, stacked_ground_truth, tolerance)
    return rank_metric_over_top_k_modes(miss, mode_probabilities, "min")


def min_ade_k(stacked_trajs: np.ndarray, stacked_ground_truth: np.ndarray,
              mode_probabilities: np.ndarray) -> np.ndarray:
    """Column j: the smallest ADE among the j + 1 most probable modes: float64 [batch, modes]."""
    return rank_metric_over_top_k_modes(mean_distances(stacked_trajs, stacked_ground_truth), mode_probabilities,
                                        "min")


def min_fde_k(stacked_trajs: np.ndarray, stacked_ground_truth: np.ndarray,
              mode_probabilities: np.ndarray) -> np.ndarray:
    """Column j: the smallest FDE among the j + 1 most probable modes: float64 [batch, modes]."""
    return rank_metric_over_top_k_modes(final_distances(stacked_trajs, stacked_ground_truth), mode_probabilities,
                                        "min")


def stack_ground_truth(ground_truth: np.ndarray, num_modes: int) -> np.ndarray:
    """``num_modes`` copies of ``ground_truth`` [T, 2]: [num_modes, T, 2] (a new array, as
    the devkit's np.repeat)."""
    return np.repeat(np.expand_dims(ground_truth, 0), num_modes, axis=0)


def desired_number_of_modes(results: np.ndarray, k_to_report: Sequence[int]) -> np.ndarray:
    """The columns of top-k ``results`` [batch, modes] for each k in ``k_to_report``, the
    last column when k exceeds the modes (the devkit's helper of MinADEK & co.)."""
    ks: List[int] = [int(k) for k in k_to_report]
    for k in ks:
        if k < 1:
            raise ValueError(f"k_to_report: {k} must be at least 1")
    return results[:, [min(k, results.shape[1]) - 1 for k in ks]]
