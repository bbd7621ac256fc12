"""The devkit's ``NuScenes`` table object, ``PredictHelper`` and
``get_prediction_challenge_split``, over :class:`covernet.nuscenes.Dataroot`.

Return conventions are the devkit's (nuscenes/prediction/helper.py at d9de17a): points
as float64 arrays [n, 2] — an empty ``np.array([])`` of shape (0,) when there are none —
records as dicts, NaN kinematics as ``np.nan``, a missing (instance, sample) pair as
KeyError. The numbers are covernet's C++ helper's, the ones ``covernet nuscenes helper``
writes.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Dict, List, Union

import numpy as np

from covernet import nuscenes as _ns

Record = Dict[str, Any]

# The tables covernet keeps (the prediction task reads no other).
_TABLES = ("category", "log", "scene", "sample", "instance", "sample_annotation")


def get_prediction_challenge_split(split: str, dataroot: str = "/data/sets/nuscenes") -> List[str]:
    """The devkit's ``nuscenes.eval.prediction.splits.get_prediction_challenge_split``."""
    return _ns.get_prediction_challenge_split(split, dataroot)


class NuScenes:
    """``NuScenes(version, dataroot, verbose=True)``: the devkit's table object for what the
    prediction API reads. ``get(table, token)`` returns a record dict with the fields
    covernet keeps (:meth:`covernet.nuscenes.Dataroot.record`); the table attributes
    (``nusc.sample``, ``nusc.sample_annotation``, ...) are lists of those records, made on
    first use. Tables covernet does not load (sample_data, ego_pose, calibrated_sensor,
    sensor, attribute, visibility, map) are not offered: AttributeError saying so.
    """

    def __init__(
        self, version: str = "v1.0-mini", dataroot: str = "/data/sets/nuscenes", verbose: bool = True,
        map_resolution: float = 0.1,
    ) -> None:
        self.version = version
        self.dataroot = os.fspath(dataroot)
        self.verbose = verbose
        self.map_resolution = map_resolution  # for signature parity; the map mask is not read
        self.table_names = list(_TABLES)
        self.dataset = _ns.Dataroot(self.dataroot, version)
        self._tables: Dict[str, List[Record]] = {}
        if verbose:
            c = self.dataset.counts
            print(f"covernet: {version} from {self.dataroot}: {c['scenes']} scenes, {c['samples']} samples, "
                  f"{c['sample_annotations']} sample_annotations, {c['instances']} instances", file=sys.stderr)

    def get(self, table_name: str, token: str) -> Record:
        """The record of ``table_name`` with ``token`` (KeyError when there is none)."""
        if table_name not in _TABLES:
            raise AttributeError(_not_loaded(table_name))
        return self.dataset.record(table_name, token)

    def __getattr__(self, name: str) -> List[Record]:
        if name in _TABLES:
            if name not in self._tables:
                self._tables[name] = [self.dataset.record(name, t) for t in self.dataset.tokens(name)]
            return self._tables[name]
        if name in ("attribute", "visibility", "sensor", "calibrated_sensor", "ego_pose", "sample_data", "map"):
            raise AttributeError(_not_loaded(name))
        raise AttributeError(name)


def _not_loaded(table: str) -> str:
    return (f"table '{table}': covernet.devkit.NuScenes keeps {', '.join(_TABLES)} "
            "(the prediction task reads no other)")


class PredictHelper:
    """``PredictHelper(nusc)``: the devkit's helper over a :class:`NuScenes`."""

    def __init__(self, nusc: NuScenes) -> None:
        if not isinstance(nusc, NuScenes):
            raise TypeError(f"nusc: expected a covernet.devkit.NuScenes, got {type(nusc).__name__}")
        self.data = nusc
        self._dataset = nusc.dataset

    # ---- records -----------------------------------------------------------------------
    def get_sample_annotation(self, instance_token: str, sample_token: str) -> Record:
        token = self._dataset.annotation_token(instance_token, sample_token)
        if token is None:
            raise KeyError((sample_token, instance_token))  # the devkit's inst_sample_to_ann lookup
        return self._dataset.record("sample_annotation", token)

    def get_annotations_for_sample(self, sample_token: str) -> List[Record]:
        sample = self._dataset.record("sample", sample_token)
        return [self._dataset.record("sample_annotation", a) for a in sample["anns"]]

    def get_map_name_from_sample_token(self, sample_token: str) -> str:
        self._dataset.record("sample", sample_token)  # KeyError for an unknown sample, as the devkit
        return self._dataset.map_name(sample_token)

    # ---- past and future ----------------------------------------------------------------
    def _agent(self, instance_token: str, sample_token: str, past_s: float, future_s: float) -> _ns.AgentSample:
        self.get_sample_annotation(instance_token, sample_token)  # KeyError first, as the devkit
        for name, seconds in (("past", past_s), ("future", future_s)):
            if seconds < 0:
                raise ValueError(f"Parameter seconds must be non-negative. Received {seconds}.")
        return self._dataset.agent_sample(f"{instance_token}_{sample_token}", past_s=past_s, future_s=future_s)

    def _sequence(self, instance_token: str, sample_token: str, seconds: float, in_agent_frame: bool,
                  direction: str, just_xy: bool) -> Union[np.ndarray, List[Record]]:
        past = direction == "prev"
        s = self._agent(instance_token, sample_token, seconds if past else 0.0, 0.0 if past else seconds)
        if not just_xy:
            # The records of the annotations the C++ helper kept: the first n links.
            n = len(s.past_global if past else s.future_global)
            record = self.get_sample_annotation(instance_token, sample_token)
            out = []
            for _ in range(n):
                record = self._dataset.record("sample_annotation", record[direction])
                out.append(record)
            return out
        points = (s.past_agent if in_agent_frame else s.past_global) if past else (
            s.future_agent if in_agent_frame else s.future_global)
        if len(points) == 0:
            return np.array([])  # the devkit: np.array of no rows, shape (0,)
        return np.array(points)  # a writeable copy, as the devkit's arrays are

    def get_future_for_agent(self, instance_token: str, sample_token: str, seconds: float, in_agent_frame: bool,
                             just_xy: bool = True) -> Union[np.ndarray, List[Record]]:
        """[n, 2] future x, y, oldest first (or the records with ``just_xy=False``)."""
        return self._sequence(instance_token, sample_token, seconds, in_agent_frame, "next", just_xy)

    def get_past_for_agent(self, instance_token: str, sample_token: str, seconds: float, in_agent_frame: bool,
                           just_xy: bool = True) -> Union[np.ndarray, List[Record]]:
        """[n, 2] past x, y, newest first (or the records with ``just_xy=False``)."""
        return self._sequence(instance_token, sample_token, seconds, in_agent_frame, "prev", just_xy)

    def _for_sample(self, sample_token: str, seconds: float, in_agent_frame: bool, direction: str,
                    just_xy: bool) -> Dict[str, Union[np.ndarray, List[Record]]]:
        return {a["instance_token"]: self._sequence(a["instance_token"], a["sample_token"], seconds, in_agent_frame,
                                                    direction, just_xy)
                for a in self.get_annotations_for_sample(sample_token)}

    def get_future_for_sample(self, sample_token: str, seconds: float, in_agent_frame: bool,
                              just_xy: bool = True) -> Dict[str, Union[np.ndarray, List[Record]]]:
        """{instance_token: future} for every agent annotated in the sample."""
        return self._for_sample(sample_token, seconds, in_agent_frame, "next", just_xy)

    def get_past_for_sample(self, sample_token: str, seconds: float, in_agent_frame: bool,
                            just_xy: bool = True) -> Dict[str, Union[np.ndarray, List[Record]]]:
        """{instance_token: past} for every agent annotated in the sample."""
        return self._for_sample(sample_token, seconds, in_agent_frame, "prev", just_xy)

    # ---- kinematics --------------------------------------------------------------------
    def _kinematics(self, instance_token: str, sample_token: str, max_time_diff: float) -> _ns.AgentSample:
        self.get_sample_annotation(instance_token, sample_token)
        return self._dataset.agent_sample(f"{instance_token}_{sample_token}", past_s=0.0, future_s=0.0,
                                          max_time_diff_s=max_time_diff)

    def get_velocity_for_agent(self, instance_token: str, sample_token: str, max_time_diff: float = 1.5) -> float:
        """m/s from this and the previous annotation; np.nan as the devkit gives it."""
        return self._kinematics(instance_token, sample_token, max_time_diff).speed_mps

    def get_acceleration_for_agent(self, instance_token: str, sample_token: str, max_time_diff: float = 1.5) -> float:
        """m/s^2, the change of the speed above; np.nan as the devkit gives it."""
        return self._kinematics(instance_token, sample_token, max_time_diff).acceleration_mps2

    def get_heading_change_rate_for_agent(self, instance_token: str, sample_token: str,
                                          max_time_diff: float = 1.5) -> float:
        """rad/s; np.nan as the devkit gives it."""
        return self._kinematics(instance_token, sample_token, max_time_diff).heading_change_rate_radps
