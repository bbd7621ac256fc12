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

:func:`evaluate` scores a whole submission as ``covernet evaluate`` does (the devkit's
``compute_metrics`` with its ``predict_2020_icra.json`` config, plus the paper's numbers)
and returns the METRICS.json object.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from covernet import _covernet

__all__ = [
    "DEFAULT_CONFIG",
    "desired_number_of_modes",
    "evaluate",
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


# ---- whole submissions ----------------------------------------------------------------

#: The devkit's ``nuscenes/eval/prediction/configs/predict_2020_icra.json``: what
#: :func:`evaluate` and ``covernet evaluate`` compute by default.
DEFAULT_CONFIG: Dict[str, Any] = {
    "seconds": 6,
    "metrics": [
        {"k_to_report": [1, 5, 10], "name": "MinFDEK", "aggregators": [{"name": "RowMean"}]},
        {"k_to_report": [1, 5, 10], "name": "MinADEK", "aggregators": [{"name": "RowMean"}]},
        {"k_to_report": [1, 5, 10], "name": "MissRateTopK", "aggregators": [{"name": "RowMean"}], "tolerance": 2},
        {"name": "OffRoadRate", "aggregators": [{"name": "RowMean"}]},
    ],
}

_TOP_K = ("MinFDEK", "MinADEK", "MissRateTopK")


def _config_dict(config: Any) -> Mapping[str, Any]:
    if config is None:
        return DEFAULT_CONFIG
    if isinstance(config, (str, os.PathLike)):
        path = os.fspath(config)
        try:
            with open(path, encoding="utf-8") as file:
                return json.load(file)
        except FileNotFoundError:
            raise FileNotFoundError(2, f"{path}: no such file", path) from None
        except json.JSONDecodeError as error:
            raise ValueError(f"{path}: not JSON: {error}") from None
    if hasattr(config, "serialize"):  # the devkit's PredictionConfig
        return config.serialize()
    if isinstance(config, Mapping):
        return config
    raise TypeError(f"config: expected None, a path, a dict or a PredictionConfig, got {type(config).__name__}")


def _parse_config(config: Any) -> Dict[str, Any]:
    """The devkit config's metrics as the C++ evaluation's options: one k list (the ks of
    every top-k metric, in order of first appearance), the miss tolerance, whether
    OffRoadRate is asked for, the points per mode, and what to report per metric."""
    content = _config_dict(config)
    try:
        metrics = list(content["metrics"])
    except (KeyError, TypeError):
        raise ValueError("config: expected {'metrics': [...], 'seconds': N} (the devkit's PredictionConfig)") from None
    seconds = content.get("seconds", 6)
    if not isinstance(seconds, (int, float)) or seconds <= 0 or float(seconds * 2) != int(seconds * 2):
        raise ValueError(f"config: seconds = {seconds!r}: must be a positive multiple of 0.5 (2 Hz samples)")
    frequency = content.get("frequency", 2)
    if frequency != 2:
        raise ValueError(f"config: frequency = {frequency!r}: nuScenes annotations are 2 Hz")
    ks: List[int] = []
    tolerance: Optional[float] = None
    report = []  # (metric name, its ks or None), in the config's order
    for i, metric in enumerate(metrics):
        name = metric.get("name") if isinstance(metric, Mapping) else None
        for aggregator in metric.get("aggregators", []) if isinstance(metric, Mapping) else []:
            if aggregator.get("name") != "RowMean":
                raise ValueError(f"Cannot deserialize Aggregator {aggregator.get('name')}.")
        if name in _TOP_K:
            metric_ks = [int(k) for k in metric["k_to_report"]]
            for k in metric_ks:
                if k < 1:
                    raise ValueError(f"config: metrics[{i}] ({name}): k_to_report holds {k}, every k must be >= 1")
                if k not in ks:
                    ks.append(k)
            if name == "MissRateTopK":
                if tolerance is not None and float(metric["tolerance"]) != tolerance:
                    raise ValueError("config: MissRateTopK given twice with different tolerances: "
                                     "call evaluate once per tolerance")
                tolerance = float(metric["tolerance"])
            report.append((name, metric_ks))
        elif name == "OffRoadRate":
            report.append((name, None))
        else:
            raise ValueError(f"Cannot deserialize function {name}.")
    return {"k_to_report": ks or [1], "tolerance": 2.0 if tolerance is None else tolerance,
            "off_road": any(name == "OffRoadRate" for name, _ in report), "timesteps": int(seconds * 2),
            "report": report}


def _records_text(predictions: Iterable[Any]) -> str:
    records = []
    for prediction in predictions:
        record = prediction.serialize() if hasattr(prediction, "serialize") else prediction
        if not isinstance(record, Mapping):
            raise TypeError("submission: expected a path, or Prediction objects or submission dicts "
                            f"(instance, sample, prediction, probabilities), got {type(prediction).__name__}")
        records.append(record)
    # Python floats print as their shortest round trip, so the C++ parser reads the same
    # doubles; numpy arrays and scalars go through tolist().
    return json.dumps(records, default=lambda value: value.tolist() if hasattr(value, "tolist") else str(value))


SubmissionLike = Union[str, "os.PathLike[str]", Iterable[Any]]


def evaluate(submission: SubmissionLike, dataroot: Any, *, version: str = "v1.0-mini", config: Any = None,
             off_road: bool = True, threads: int = 0) -> Dict[str, Any]:
    """Scores a whole submission as ``covernet evaluate --dataroot DIR --version V
    --predictions FILE --out METRICS.json`` does, and returns the METRICS.json object::

        {"n": N,
         "devkit": {"MinFDEK": {"RowMean": [...]}, "MinADEK": {"RowMean": [...]},
                    "MissRateTopK_2": {"RowMean": [...]}, "OffRoadRate": {"RowMean": [x]}},
         "paper": {"minADE_1": ..., "minADE_5": ..., "minADE_10": ..., "minADE_15": ...,
                   "FDE_1": ..., "HitRate_5_2m": ...}}

    With the default config the dict equals the CLI's file exactly (the same numbers, bit
    for bit, and keys in the same order).

    - ``submission``: the submission JSON's path (the challenge's format: a list of
      ``{"instance", "sample", "prediction" [M, T, 2] global, "probabilities" [M]}``), or
      the records themselves: ``covernet.devkit.Prediction`` objects (anything with the
      devkit's ``serialize()``) or dicts, numpy arrays allowed; messages then name the
      record of ``"submission"``.
    - ``dataroot``: the nuScenes dataroot's folder (its ``version`` tables are loaded) or a
      loaded :class:`covernet.nuscenes.Dataroot` (``version`` is then its own).
    - ``config``: the devkit's prediction config (None: ``predict_2020_icra.json``,
      :data:`DEFAULT_CONFIG`), as a dict, a JSON file or a devkit ``PredictionConfig``.
      Its metrics (MinFDEK, MinADEK, MissRateTopK, OffRoadRate; RowMean aggregators) make
      the ``"devkit"`` block, in its order; ``seconds`` sets the points per mode and of the
      ground truth (2 Hz). One tolerance for MissRateTopK.
    - ``off_road=False`` leaves OffRoadRate out (the CLI's ``--no-off-road``): no map
      expansion is read.
    - ``threads``: C++ threads for OffRoadRate (0: every core); the numbers do not depend
      on it.

    Runs with the GIL released. Raises ``ValueError`` with the CLI's message (the
    submission's file, the record and its token, what is wrong: a malformed record, an
    unknown token, more than 25 modes, ...) and ``FileNotFoundError`` for a missing
    submission, dataroot, table or map expansion file.
    """
    from covernet import nuscenes

    parsed = _parse_config(config)
    if isinstance(dataroot, nuscenes.Dataroot):
        dataset = dataroot._impl
    else:
        dataset = nuscenes.Dataroot(dataroot, version)._impl
    threads = int(threads)
    if isinstance(submission, (str, os.PathLike)):
        path, text = os.fspath(submission), None
    elif isinstance(submission, (bytes, Mapping)):
        raise TypeError("submission: expected a path or a list of predictions, not one "
                        f"{type(submission).__name__}")
    else:
        path, text = None, _records_text(submission)
    result = json.loads(_covernet.evaluate_submission(
        dataset, path, text, "submission", bool(off_road) and parsed["off_road"], parsed["k_to_report"],
        parsed["tolerance"], parsed["timesteps"], threads))
    if config is None:
        return result  # the CLI's object as it is
    ks = parsed["k_to_report"]
    computed = result["devkit"]
    devkit: Dict[str, Any] = {}
    for name, metric_ks in parsed["report"]:
        if name == "OffRoadRate":
            if "OffRoadRate" in computed:
                devkit[name] = computed[name]
            continue
        key = next(k for k in computed if k.startswith("MissRateTopK")) if name == "MissRateTopK" else name
        values = computed[key]["RowMean"]
        devkit[key] = {"RowMean": [values[ks.index(k)] for k in metric_ks]}
    result["devkit"] = devkit
    return result
