"""nuScenes from covernet: a loaded dataroot, the prediction splits, agent samples.

A :class:`Dataroot` holds the tables of ``DIR/VERSION/`` (category, log, map, scene,
sample, instance, sample_annotation; ego_pose on request), read by the C++ data layer
(covernet::data::nuscenes) that the ``covernet nuscenes`` commands use, with the GIL
released. Its :meth:`Dataroot.agent_sample` gives what the devkit's ``PredictHelper``
computes for ``"<instance>_<sample>"`` — past and future points, velocity, acceleration,
heading change rate — with the devkit's arithmetic and NaN rules; the numbers equal those
``covernet nuscenes helper`` writes.

Bad input raises ``ValueError`` with the message the CLI prints for it; a missing dataroot,
version folder or table file raises ``FileNotFoundError``.
"""

from __future__ import annotations

import json
import os
from typing import Dict, Iterable, List, NamedTuple, Optional, Sequence, Union

import numpy as np

from covernet import _covernet

__all__ = [
    "AgentSample",
    "Dataroot",
    "Futures",
    "PredictionSplit",
    "get_prediction_challenge_split",
    "prediction_split",
    "split_names",
]

PathLike = Union[str, "os.PathLike[str]"]

AgentSample = _covernet.AgentSample
AgentSample.__doc__ = """One agent at one sample (token ``"<instance>_<sample>"``): the devkit
PredictHelper's quantities, as ``covernet nuscenes helper`` writes them.

Attributes (arrays are read-only float64 views into the C++ sample, no copy):

- ``instance_token``, ``sample_token``, ``token``, ``category`` (e.g. ``"vehicle.car"``),
  ``map_name`` (the log's location, e.g. ``"boston-seaport"``);
- ``translation`` [3] global x, y, z (m); ``rotation`` [4] global quaternion w, x, y, z;
  ``yaw_rad``;
- ``past_agent``, ``past_global`` [P, 2]: annotations strictly before the sample, newest
  first (``get_past_for_agent(..., in_agent_frame=True/False)``); ``future_agent``,
  ``future_global`` [F, 2]: strictly after, oldest first. Agent frame: +y ahead, +x right.
  An agent without past has shape (0, 2) (the devkit returns an empty array then);
- ``speed_mps``, ``acceleration_mps2``, ``heading_change_rate_radps``: the devkit's
  ``get_velocity_for_agent``, ``get_acceleration_for_agent``,
  ``get_heading_change_rate_for_agent``; NaN exactly where the devkit gives NaN (no
  previous annotation, or one more than ``max_time_diff_s`` back).

Methods: ``model_kinematics()`` float32 [6] (the three above with NaN as 0, then their
validity flags, as models see them); ``helper_record_json()`` the CLI's JSON record.
"""


class PredictionSplit(NamedTuple):
    """A prediction-challenge split (``covernet nuscenes helper --split``)."""

    name: str
    source: str
    """"official" (the devkit's scene lists) or the path of the dataroot's splits.json."""
    scenes: List[str]
    """Its scene names, in order."""
    tokens: List[str]
    """Its ``"<instance>_<sample>"`` tokens, in scene order (prediction_scenes.json)."""


class Futures(NamedTuple):
    """The agent-frame futures of some agents and their present states
    (``covernet nuscenes futures --out --states-out``)."""

    tokens: List[str]
    """The N agents kept, in the order given."""
    futures: np.ndarray
    """float32 [N, horizon, 2]: agent frame, metres, oldest first."""
    states: np.ndarray
    """float32 [N, 3]: speed (m/s), acceleration (m/s^2), yaw rate (rad/s); NaN as 0."""
    skipped_short: int
    """Agents left out for a future of fewer than ``horizon`` points."""
    skipped_map: int
    """Agents left out by ``maps`` / ``except_maps``."""
    unknown_states: Dict[str, int]
    """Per state column, how many NaN became 0 (speed, acceleration, yaw_rate)."""


def prediction_split(dataroot: PathLike, name: str) -> PredictionSplit:
    """The prediction split ``name`` of ``dataroot``: mini_train, mini_val, train,
    train_val, val (the devkit's scene lists), or a name of ``DIR/maps/prediction/splits.json``.
    Its tokens come from ``DIR/maps/prediction/prediction_scenes.json``. No tables are read."""
    return PredictionSplit(*_covernet.load_prediction_split(os.fspath(dataroot), str(name)))


def get_prediction_challenge_split(split: str, dataroot: PathLike = "/data/sets/nuscenes") -> List[str]:
    """The devkit's ``nuscenes.eval.prediction.splits.get_prediction_challenge_split``:
    the ``"<instance>_<sample>"`` tokens of ``split``, in the devkit's order."""
    return prediction_split(dataroot, split).tokens


def split_names(dataroot: PathLike) -> List[str]:
    """The split names ``dataroot`` offers: the official ones plus those of its splits.json."""
    return _covernet.available_split_names(os.fspath(dataroot))


def _names(maps: Optional[Union[str, Iterable[str]]]) -> List[str]:
    if maps is None:
        return []
    if isinstance(maps, str):
        return [maps]
    return [str(m) for m in maps]


class Dataroot:
    """The tables of a nuScenes dataroot, loaded once: ``Dataroot(dataroot, version)``
    as ``covernet nuscenes info --dataroot DIR --version V`` loads them.

    ``dataroot`` holds ``VERSION/*.json`` and ``maps/`` (``maps/expansion/*.json`` for
    rasters, ``maps/prediction/prediction_scenes.json`` for the splits). ``load_ego_pose``
    also reads ego_pose.json, which the prediction task does not need.
    """

    __slots__ = ("_impl",)

    def __init__(self, dataroot: PathLike, version: str = "v1.0-mini", *, load_ego_pose: bool = False) -> None:
        self._impl = _covernet.Dataset.load(os.fspath(dataroot), str(version), bool(load_ego_pose))

    def __repr__(self) -> str:
        return f"Dataroot({self.dataroot!r}, {self.version!r})"

    @property
    def dataroot(self) -> str:
        return self._impl.dataroot

    @property
    def version(self) -> str:
        return self._impl.version

    @property
    def counts(self) -> Dict[str, int]:
        """Records per table: scenes, samples, sample_annotations, instances, categories,
        logs, ego_poses (0 unless loaded)."""
        return self._impl.counts()

    @property
    def maps(self) -> List[str]:
        """The map names (log locations) of the dataroot's logs, sorted."""
        return self._impl.maps()

    @property
    def scene_names(self) -> List[str]:
        """Scene names in scene.json's order."""
        return self._impl.scene_names()

    def info(self) -> dict:
        """What ``covernet nuscenes info`` prints, without its timing: dataroot, version,
        table sizes, maps and, when the dataroot has prediction_scenes.json, the tokens
        per split (``split_tokens``)."""
        c = self.counts
        out = {
            "dataroot": self.dataroot,
            "version": self.version,
            "scenes": c["scenes"],
            "samples": c["samples"],
            "sample_annotations": c["sample_annotations"],
            "instances": c["instances"],
            "categories": c["categories"],
            "logs": c["logs"],
            "maps": self.maps,
        }
        if os.path.exists(os.path.join(self.dataroot, "maps", "prediction", "prediction_scenes.json")):
            out["split_tokens"] = {name: len(self.split(name)) for name in self.split_names()}
        return out

    # ---- splits ----------------------------------------------------------------------
    def split_names(self) -> List[str]:
        """See :func:`split_names`."""
        return split_names(self.dataroot)

    def prediction_split(self, name: str) -> PredictionSplit:
        """See :func:`prediction_split`."""
        return prediction_split(self.dataroot, name)

    def split(self, name: str) -> List[str]:
        """The ``"<instance>_<sample>"`` tokens of split ``name``
        (:func:`get_prediction_challenge_split`)."""
        return self.prediction_split(name).tokens

    # ---- agents --------------------------------------------------------------------
    def agent_sample(
        self, token: str, *, past_s: float = 2.0, future_s: float = 6.0, max_time_diff_s: float = 1.5
    ) -> AgentSample:
        """The :class:`AgentSample` of ``token`` (``"<instance>_<sample>"``), with
        ``past_s`` seconds of past and ``future_s`` of future (the devkit's ``seconds``:
        at most ``int(2 * seconds)`` annotations, each less than ``seconds + 0.15`` s away)
        and the devkit's ``max_time_diff`` for the kinematics. ValueError naming the
        token when it is malformed or not in the tables."""
        return self._impl.agent_sample(str(token), float(past_s), float(future_s), float(max_time_diff_s))

    def agent_samples(
        self, tokens: Sequence[str], *, past_s: float = 2.0, future_s: float = 6.0, max_time_diff_s: float = 1.5
    ) -> List[AgentSample]:
        """:meth:`agent_sample` of each token, in one call (GIL released throughout)."""
        return self._impl.agent_samples(list(tokens), float(past_s), float(future_s), float(max_time_diff_s))

    def helper_records(self, tokens: Sequence[str]) -> Dict[str, dict]:
        """``{token: record}`` as ``covernet nuscenes helper --out`` writes it (the keys of
        the devkit reference: past_2s_agent, velocity, ...; None where the devkit gives NaN)."""
        return {s.token: json.loads(s.helper_record_json()) for s in self.agent_samples(tokens)}

    def futures(
        self,
        split_or_tokens: Union[str, Sequence[str]],
        *,
        horizon: int = 12,
        future_s: float = 6.0,
        max_time_diff_s: float = 1.5,
        maps: Optional[Union[str, Iterable[str]]] = None,
        except_maps: Optional[Union[str, Iterable[str]]] = None,
    ) -> Futures:
        """The agent-frame futures of a split's agents (a split name) or of the tokens
        given, and their present states: ``covernet nuscenes futures --split NAME
        [--maps A,B | --except-maps C]`` (the same arrays, bit for bit). Agents with fewer
        than ``horizon`` future points are left out and counted."""
        tokens = self.split(split_or_tokens) if isinstance(split_or_tokens, str) else list(split_or_tokens)
        t, f, s, short, skipped_map, unknown = self._impl.futures(
            tokens, int(horizon), float(future_s), float(max_time_diff_s), _names(maps), _names(except_maps)
        )
        return Futures(t, f, s, short, skipped_map, dict(zip(("speed", "acceleration", "yaw_rate"), unknown)))

    # ---- records, for the devkit drop-in -------------------------------------------
    def map_name(self, sample_token: str) -> str:
        """The map (log location) ``sample_token`` was recorded on (the devkit's
        ``get_map_name_from_sample_token``)."""
        return self._impl.map_name_of_sample(str(sample_token))

    def record(self, table: str, token: str) -> dict:
        """The record of ``table`` with ``token``, as the devkit's ``NuScenes.get`` returns
        it, with the fields covernet keeps (sample_annotation: token, sample_token,
        instance_token, translation, size, rotation, prev, next, category_name; sample:
        token, timestamp, scene_token, prev, next, anns; instance, scene, log, category).
        KeyError when the token is not in the table, as a dict lookup."""
        found = self._impl.record(str(table), str(token))
        if found is None:
            raise KeyError(token)
        return found

    def tokens(self, table: str) -> List[str]:
        """Every token of ``table``, in file order."""
        return self._impl.tokens(str(table))

    def annotation_token(self, instance_token: str, sample_token: str) -> Optional[str]:
        """The sample_annotation of ``instance_token`` in ``sample_token``, None if none."""
        return self._impl.annotation_token(str(instance_token), str(sample_token))
