"""The devkit's ``nuscenes.eval.prediction.metrics`` (d9de17a): every public function and
class under its name and signature, computed by covernet.

- The functions (``mean_distances``, ``max_distances``, ``final_distances``,
  ``miss_max_distances``, ``rank_metric_over_top_k_modes``, ``miss_rate_top_k``,
  ``min_ade_k``, ``min_fde_k``, ``stack_ground_truth``, ``desired_number_of_modes``) are
  :mod:`covernet.metrics`'s (covernet::eval; equal to the devkit's on float64 input).
- ``returns_2d_array``, the aggregator ``RowMean``, the metrics ``MinADEK``, ``MinFDEK``,
  ``MissRateTopK``, ``OffRoadRate`` (with the abstract ``SerializableFunction``,
  ``Aggregator``, ``Metric``), ``deserialize_aggregator``, ``deserialize_metric`` and
  ``flatten_metrics`` behave as the devkit's: same names, ``serialize()`` dicts, shapes and
  errors.
- ``OffRoadRate`` tests the modes against the devkit's drivable-area mask, pixel for pixel,
  without building it: covernet's tiled drivable area (the one ``covernet evaluate`` uses),
  loaded per map on first use and shared by every OffRoadRate of the process, where the
  devkit renders every map's whole mask up front. ``load_drivable_area_masks`` therefore
  returns a lazy ``{map_name: DrivableArea}`` mapping instead of numpy masks.
"""

from __future__ import annotations

import abc
import os
import threading
from typing import Any, Dict, Iterator, List, Mapping, Tuple

import numpy as np

from covernet import _covernet
from covernet.devkit.data_classes import Prediction
from covernet.metrics import (
    desired_number_of_modes,
    final_distances,
    max_distances,
    mean_distances,
    min_ade_k,
    min_fde_k,
    miss_max_distances,
    miss_rate_top_k,
    rank_metric_over_top_k_modes,
    stack_ground_truth,
)

__all__ = [
    "Aggregator",
    "Metric",
    "MinADEK",
    "MinFDEK",
    "MissRateTopK",
    "OffRoadRate",
    "RowMean",
    "SerializableFunction",
    "desired_number_of_modes",
    "deserialize_aggregator",
    "deserialize_metric",
    "final_distances",
    "flatten_metrics",
    "max_distances",
    "mean_distances",
    "min_ade_k",
    "min_fde_k",
    "miss_max_distances",
    "miss_rate_top_k",
    "rank_metric_over_top_k_modes",
    "returns_2d_array",
    "stack_ground_truth",
]


def returns_2d_array(function):
    """Makes sure that the metric returns an array of shape [batch_size, num_modes]."""

    def _returns_array(*args, **kwargs):
        result = function(*args, **kwargs)
        if isinstance(result, (int, float)):
            result = np.array([[result]])
        elif result.ndim == 1:
            result = np.expand_dims(result, 0)
        return result

    return _returns_array


class SerializableFunction(abc.ABC):
    """Function that can be serialized/deserialized to/from json."""

    @abc.abstractmethod
    def serialize(self) -> Dict[str, Any]:
        pass

    @property
    @abc.abstractmethod
    def name(self) -> str:
        pass


class Aggregator(SerializableFunction):
    """Function that can aggregate many metrics across predictions."""

    @abc.abstractmethod
    def __call__(self, array: np.ndarray, **kwargs) -> List[float]:
        pass


class RowMean(Aggregator):
    """The mean over predictions (rows), as a list."""

    def __call__(self, array: np.ndarray, **kwargs) -> List[float]:
        return np.asarray(array).mean(axis=0).tolist()

    def serialize(self) -> Dict[str, Any]:
        return {"name": self.name}

    @property
    def name(self) -> str:
        return "RowMean"


class Metric(SerializableFunction):
    @abc.abstractmethod
    def __call__(self, ground_truth: np.ndarray, prediction: Prediction) -> np.ndarray:
        pass

    @property
    @abc.abstractmethod
    def aggregators(self) -> List[Aggregator]:
        pass

    @property
    @abc.abstractmethod
    def shape(self) -> Any:
        pass


class _TopK(Metric):
    _name = ""

    def __init__(self, k_to_report: List[int], aggregators: List[Aggregator]) -> None:
        super().__init__()
        self.k_to_report = k_to_report
        self._aggregators = aggregators

    def serialize(self) -> Dict[str, Any]:
        return {"k_to_report": self.k_to_report, "name": self.name,
                "aggregators": [agg.serialize() for agg in self.aggregators]}

    @property
    def aggregators(self) -> List[Aggregator]:
        return self._aggregators

    @property
    def name(self) -> str:
        return self._name

    @property
    def shape(self) -> int:
        return len(self.k_to_report)


class MinADEK(_TopK):
    """``MinADEK(k_to_report, aggregators)``: the minimum average displacement error over the
    top k modes, for each k; ``__call__(ground_truth [T, 2], prediction)`` -> [1, len(k)]."""

    _name = "MinADEK"

    def __call__(self, ground_truth: np.ndarray, prediction: Prediction) -> np.ndarray:
        ground_truth = stack_ground_truth(ground_truth, prediction.number_of_modes)
        results = min_ade_k(prediction.prediction, ground_truth, prediction.probabilities)
        return desired_number_of_modes(results, self.k_to_report)


class MinFDEK(_TopK):
    """``MinFDEK(k_to_report, aggregators)``: the minimum final displacement error over the
    top k modes, for each k."""

    _name = "MinFDEK"

    def __call__(self, ground_truth: np.ndarray, prediction: Prediction) -> np.ndarray:
        ground_truth = stack_ground_truth(ground_truth, prediction.number_of_modes)
        results = min_fde_k(prediction.prediction, ground_truth, prediction.probabilities)
        return desired_number_of_modes(results, self.k_to_report)


class MissRateTopK(_TopK):
    """``MissRateTopK(k_to_report, aggregators, tolerance=2.)``: 1 when every one of the top
    k modes has a point ``tolerance`` metres or more from the ground truth (a miss), for
    each k. Named ``MissRateTopK_<tolerance>``."""

    def __init__(self, k_to_report: List[int], aggregators: List[Aggregator], tolerance: float = 2.) -> None:
        super().__init__(k_to_report, aggregators)
        self.tolerance = tolerance

    def __call__(self, ground_truth: np.ndarray, prediction: Prediction) -> np.ndarray:
        ground_truth = stack_ground_truth(ground_truth, prediction.number_of_modes)
        results = miss_rate_top_k(prediction.prediction, ground_truth, prediction.probabilities, self.tolerance)
        return desired_number_of_modes(results, self.k_to_report)

    def serialize(self) -> Dict[str, Any]:
        return {"k_to_report": self.k_to_report, "name": "MissRateTopK",
                "aggregators": [agg.serialize() for agg in self.aggregators], "tolerance": self.tolerance}

    @property
    def name(self) -> str:
        return f"MissRateTopK_{self.tolerance}"


# ---- OffRoadRate ------------------------------------------------------------------------

_areas: Dict[Tuple[str, str], Any] = {}
_areas_lock = threading.Lock()


def _drivable_area(dataroot: str, map_name: str) -> Any:
    key = (os.path.realpath(dataroot), map_name)
    with _areas_lock:
        area = _areas.get(key)
    if area is None:
        area = _covernet.DrivableArea.load(key[0], map_name)  # GIL released while it loads
        with _areas_lock:
            area = _areas.setdefault(key, area)
    return area


class DrivableAreas(Mapping):
    """``{map_name: drivable area}`` of a dataroot's maps, each loaded on first access
    (``DIR/maps/expansion/<map>.json``; FileNotFoundError when missing). An area's
    ``contains(x, y)`` answers for a global point as the devkit's mask pixel
    ``[int(y * 10), int(x * 10)]`` does, points outside the mask included (False)."""

    def __init__(self, dataroot: str, map_names: List[str]) -> None:
        self.dataroot = dataroot
        self._names = list(map_names)

    def __getitem__(self, map_name: str) -> Any:
        if map_name not in self._names:
            raise KeyError(map_name)
        return _drivable_area(self.dataroot, map_name)

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)


def _map_names(dataroot: str) -> List[str]:
    folder = os.path.join(dataroot, "maps", "expansion")
    try:
        return sorted(f[:-5] for f in os.listdir(folder) if f.endswith(".json"))
    except FileNotFoundError:
        return []


class OffRoadRate(Metric):
    """``OffRoadRate(helper, aggregators)``: the fraction of a prediction's modes not
    entirely in the drivable area of the sample's map. Per mode, as the devkit: the
    distinct points in order; with more than 3 of them scipy's smoothing spline
    (splprep k=3, s=0.1) sampled at ``number_of_points`` (200) parameters, else the points
    themselves; each point's mask pixel at 10 px/m. ``__call__(ground_truth, prediction)``
    -> [1] (the ground truth is not used)."""

    def __init__(self, helper: Any, aggregators: List[Aggregator]) -> None:
        self._aggregators = aggregators
        self.helper = helper
        self.drivable_area_polygons = self.load_drivable_area_masks(helper)
        self.pixels_per_meter = 10
        self.number_of_points = 200

    @staticmethod
    def load_drivable_area_masks(helper: Any) -> Mapping[str, Any]:
        """The drivable area of each map of the helper's dataroot (``helper.data.dataroot``),
        a mapping that loads a map when first looked up (see the module's docstring)."""
        dataroot = os.fspath(helper.data.dataroot)
        return DrivableAreas(dataroot, _map_names(dataroot))

    @staticmethod
    def interpolate_path(mode: np.ndarray, number_of_points: int) -> Tuple[np.ndarray, np.ndarray]:
        """The (x, y) the devkit tests for ``mode`` [T, 2]: its distinct points in order
        when there are 3 or fewer, else ``number_of_points`` points of the smoothing
        spline through them (covernet's splprep/splev, eval/smoothing_spline.hpp)."""
        points = _covernet.off_road_test_points(np.ascontiguousarray(mode, dtype=np.float64), int(number_of_points),
                                                0.1)[0]
        return points[:, 0].copy(), points[:, 1].copy()

    def __call__(self, ground_truth: np.ndarray, prediction: Prediction) -> np.ndarray:
        if self.pixels_per_meter != 10:
            raise NotImplementedError("OffRoadRate: covernet tests the devkit's mask at 10 px/m only "
                                      f"(pixels_per_meter = {self.pixels_per_meter})")
        map_name = self.helper.get_map_name_from_sample_token(prediction.sample)
        area = self.drivable_area_polygons[map_name]
        modes = np.ascontiguousarray(prediction.prediction, dtype=np.float64)
        return np.array([area.off_road_rate(modes, int(self.number_of_points), 0.1)])

    def serialize(self) -> Dict[str, Any]:
        return {"name": self.name, "aggregators": [agg.serialize() for agg in self.aggregators]}

    @property
    def aggregators(self) -> List[Aggregator]:
        return self._aggregators

    @property
    def name(self) -> str:
        return "OffRoadRate"

    @property
    def shape(self) -> int:
        return 1


def deserialize_aggregator(config: Dict[str, Any]) -> Aggregator:
    """Helper for deserializing Aggregators."""
    if config["name"] == "RowMean":
        return RowMean()
    raise ValueError(f"Cannot deserialize Aggregator {config['name']}.")


def deserialize_metric(config: Dict[str, Any], helper: Any) -> Metric:
    """Helper for deserializing Metrics."""
    aggregators = lambda: [deserialize_aggregator(agg) for agg in config["aggregators"]]  # noqa: E731
    if config["name"] == "MinADEK":
        return MinADEK(config["k_to_report"], aggregators())
    if config["name"] == "MinFDEK":
        return MinFDEK(config["k_to_report"], aggregators())
    if config["name"] == "MissRateTopK":
        return MissRateTopK(config["k_to_report"], aggregators(), tolerance=config["tolerance"])
    if config["name"] == "OffRoadRate":
        return OffRoadRate(helper, aggregators())
    raise ValueError(f"Cannot deserialize function {config['name']}.")


def flatten_metrics(results: Dict[str, Any], metrics: List[Metric]) -> Dict[str, List[float]]:
    """Collapses ``{metric name: {"RowMean": values}}`` into ``{"<metric>_<k>": value}``
    (``{"<metric>": values}`` for a metric without ``k_to_report``)."""
    metric_names = {metric.name: metric for metric in metrics}
    flattened: Dict[str, Any] = {}
    for metric_name, values in results.items():
        metric_class = metric_names[metric_name]
        if hasattr(metric_class, "k_to_report"):
            for value, k in zip(values["RowMean"], metric_class.k_to_report):
                flattened[f"{metric_name}_{k}"] = value
        else:
            flattened[metric_name] = values["RowMean"]
    return flattened
