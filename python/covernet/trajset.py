"""Trajectory sets: reading, the greedy fixed cover, coverage, state-dependent sets.

A trajectory set is a float32 numpy array [K, T, 2]: K trajectories of T points (x, y)
in the agent frame (+y forward, +x right), metres, the present excluded — the layout the
C++ library (covernet::trajset) holds and the ``covernet trajset`` CLI reads and writes.
Every function here computes what the CLI computes, bit for bit, with the GIL released.

Dynamic and hybrid sets (:class:`DynamicSet`) and speed-conditioned sets
(:class:`SpeedConditionedSet`) are read and written in the CLI's JSON formats
(docs/trajsets.md); they materialise for an agent at a given speed.
"""

from __future__ import annotations

import os
from typing import List, NamedTuple, Sequence, Union

import numpy as np

from covernet import _covernet

__all__ = [
    "Coverage",
    "DynamicSet",
    "SpeedConditionedSet",
    "StateCoverage",
    "coverage",
    "fixed_cover",
    "read_set",
    "write_set",
]

PathLike = Union[str, "os.PathLike[str]"]


class Coverage(NamedTuple):
    """How well a set covers trajectories (``covernet trajset coverage``)."""

    covered: np.ndarray
    """float64 [E]: per epsilon, the fraction of trajectories whose nearest element is within it."""
    distance_m: np.ndarray
    """float64 [N]: per trajectory, the distance to its nearest set element, metres."""
    element: np.ndarray
    """int64 [N]: per trajectory, that element's index (ties to the lowest)."""


class StateCoverage(NamedTuple):
    """Coverage of trajectories by a state-dependent set, each at its own speed."""

    covered: np.ndarray
    """float64 [E]: per epsilon, the fraction covered."""
    distance_m: np.ndarray
    """float64 [N]: per trajectory, the distance to its nearest element of the set at its speed."""
    element: np.ndarray
    """int64 [N]: that element's index in the set materialised at the trajectory's speed."""
    mean_elements: float
    """The mean size of the sets the trajectories were measured against."""
    max_elements: int
    """The largest of them."""


def _epsilons(epsilons: Union[float, Sequence[float], np.ndarray]) -> List[float]:
    values = np.atleast_1d(np.asarray(epsilons, dtype=np.float64))
    if values.ndim != 1:
        raise ValueError(f"epsilons: shape {values.shape}, expected one tolerance or a list of them")
    for e in values.tolist():
        if not (e > 0.0 and np.isfinite(e)):
            raise ValueError(f"epsilons: {e} is not a positive distance in metres")
    return values.tolist()


def read_set(path: PathLike) -> np.ndarray:
    """Reads a trajectory set: ``.npy`` (float32 or float64 [K, T, 2]) or ``.pkl`` (the
    published CoverNet sets, nested lists [K][T][2]).

    Returns float32 [K, T, 2], C order, owning the library's buffer (no copy).
    Raises ValueError for a malformed file (the message names the file and record) and
    FileNotFoundError for a missing one.
    """
    return _covernet.read_trajectory_set(os.fspath(path))


def write_set(path: PathLike, trajectory_set: np.ndarray) -> None:
    """Writes ``trajectory_set`` [K, T, 2] as a float32 ``.npy`` file atomically, byte for
    byte as the CLI writes sets (``covernet trajset fixed --out``)."""
    _covernet.write_trajectory_set(os.fspath(path), trajectory_set)


def fixed_cover(
    candidates: np.ndarray,
    epsilon: float,
    *,
    randomized: bool = False,
    seed: int = 0,
    repeats: int = 1,
    uncovered_only: bool = False,
    min_gain: int = 1,
) -> np.ndarray:
    """The greedy set cover of ``candidates`` at ``epsilon`` metres (paper §3.2):
    ``covernet trajset fixed``.

    Repeatedly picks the candidate covering the most not-yet-covered candidates (a covers
    b when their max point-wise L2 distance is <= epsilon, in float32), ties to the lowest
    index, until all are covered. ``uncovered_only`` restricts picks to uncovered
    candidates (the paper's wording); ``randomized`` is the appendix's weighted random
    variant (``seed``, best of ``repeats`` bags); ``min_gain`` > 1 stops the deterministic
    greedy when a pick would cover fewer new candidates.

    ``candidates``: [N, T, 2], converted to float32 (copied once). Returns int64 [K], the
    chosen candidate indices in pick order: the set is ``candidates[result]``.
    """
    return _covernet.fixed_cover(
        candidates, float(epsilon), bool(randomized), int(seed), int(repeats), bool(uncovered_only), int(min_gain)
    )


def coverage(
    trajectory_set: np.ndarray,
    trajectories: np.ndarray,
    epsilons: Union[float, Sequence[float], np.ndarray],
    metric: str = "max",
) -> Coverage:
    """Coverage of ``trajectories`` [N, T, 2] by the fixed set ``trajectory_set`` [K, T, 2]:
    ``covernet trajset coverage``.

    ``metric``: "max" (the paper's coverage metric), "mean" or "rms" of the point-wise L2
    distances. A trajectory is covered at epsilon when float32(distance) <=
    float32(epsilon), as the cover decides. Returns :class:`Coverage`.
    """
    return Coverage(*_covernet.coverage(trajectory_set, trajectories, _epsilons(epsilons), str(metric)))


class _StateSet:
    """What :class:`DynamicSet` and :class:`SpeedConditionedSet` share: a set that an agent
    gets according to its present speed, read from and written to the CLI's JSON files."""

    __slots__ = ("_impl",)
    _Impl: type = object  # the extension's class this one wraps

    def __init__(self, impl: object) -> None:
        if not isinstance(impl, self._Impl):
            name = type(self).__name__
            raise TypeError(f"{name} is read from a file: {name}.read(path)")
        self._impl = impl

    @classmethod
    def read(cls, path: PathLike):
        """Reads the set's JSON file (strict: ValueError naming the file and the field at
        fault, FileNotFoundError for a missing file)."""
        return cls(cls._Impl.read(os.fspath(path)))

    def save(self, path: PathLike) -> None:
        """Writes the set's JSON file atomically, byte for byte as the CLI writes it."""
        self._impl.save(os.fspath(path))

    def expand(self, speed: float) -> np.ndarray:
        """The set for an agent at ``speed`` m/s (>= 0, taken as float32): float32 [K, T, 2],
        as ``covernet trajset expand`` writes it."""
        return self._impl.expand(float(speed))

    def size_at(self, speed: float) -> int:
        """K, the elements of the set an agent at ``speed`` m/s gets."""
        return self._impl.size_at(float(speed))

    def coverage(
        self,
        trajectories: np.ndarray,
        speeds: np.ndarray,
        epsilons: Union[float, Sequence[float], np.ndarray],
        metric: str = "max",
    ) -> StateCoverage:
        """Coverage of ``trajectories`` [N, T, 2], each against the set at its own speed:
        ``covernet trajset coverage --states``. ``speeds``: [N] m/s, or states [N, 3]
        (speed, accel, yaw rate) as ``covernet trajset sample --states-out`` writes them."""
        return StateCoverage(*self._impl.coverage(trajectories, speeds, _epsilons(epsilons), str(metric)))

    @property
    def horizon(self) -> int:
        """T, points per trajectory."""
        return self._impl.horizon

    @property
    def epsilon_m(self) -> float:
        """The tolerance the set was built for (informational)."""
        return self._impl.epsilon_m


class DynamicSet(_StateSet):
    """A dynamic (control profiles only) or hybrid (profiles plus a fixed part) set, as
    ``covernet trajset dynamic`` / ``hybrid`` write it (format ``covernet.dynamic_set``).

    For an agent at speed v it materialises as float32 [K, T, 2]: the profiles' trajectories
    at v first, then the fixed trajectories; K is the same at every speed.
    """

    __slots__ = ()
    _Impl = _covernet.DynamicSet

    def expand_many(self, speeds: np.ndarray) -> np.ndarray:
        """The sets of B agents at once: float32 [B, K, T, 2]; slice b equals
        ``expand(speeds[b])`` bit for bit."""
        return self._impl.expand_many(speeds)

    @property
    def size(self) -> int:
        """K: profiles plus fixed trajectories."""
        return self._impl.size

    def __len__(self) -> int:
        return self._impl.size

    @property
    def hybrid(self) -> bool:
        """True for a hybrid set (one with a fixed part)."""
        return self._impl.hybrid

    @property
    def num_profiles(self) -> int:
        """P, the control profiles: elements 0 .. P-1 of every materialised set."""
        return self._impl.num_profiles

    @property
    def fixed(self) -> np.ndarray:
        """The fixed part, float32 [F, T, 2] (a copy; F = 0 for a dynamic set)."""
        return self._impl.fixed

    def __repr__(self) -> str:
        kind = "hybrid" if self.hybrid else "dynamic"
        return (
            f"DynamicSet({kind}, {self.num_profiles} profiles + {len(self) - self.num_profiles} fixed, "
            f"T={self.horizon}, epsilon_m={self.epsilon_m})"
        )


class SpeedConditionedSet(_StateSet):
    """A speed-conditioned set (``covernet trajset speed``, format
    ``covernet.speed_conditioned_set``): the speed axis cut into bins, each holding its own
    fixed or hybrid set. An agent at speed v gets the set of the bin [lo, hi) holding v,
    materialised at v.

    :meth:`read` also reads a plain dynamic or hybrid set file, as one bin.
    """

    __slots__ = ()
    _Impl = _covernet.SpeedConditionedSet

    @classmethod
    def from_dynamic_set(cls, dynamic_set: DynamicSet) -> "SpeedConditionedSet":
        """The one-bin set holding ``dynamic_set``."""
        return cls(_covernet.SpeedConditionedSet.from_dynamic_set(dynamic_set._impl))

    def bin_index(self, speed: float) -> int:
        """The bin holding ``speed`` m/s (taken as float32)."""
        return self._impl.bin_index(float(speed))

    @property
    def edges_mps(self) -> List[float]:
        """Interior bin edges, m/s: bins [0, e0), [e0, e1), ..., [e_last, inf)."""
        return self._impl.edges_mps

    @property
    def bins(self) -> List[DynamicSet]:
        """Each bin's set (copies), in speed order."""
        return [DynamicSet(b) for b in self._impl.bins]

    @property
    def family(self) -> str:
        """What each bin holds: "fixed" or "hybrid"."""
        return self._impl.family

    @property
    def max_size(self) -> int:
        """The largest bin's size."""
        return self._impl.max_size

    @property
    def overlap_mps(self) -> float:
        """How far each bin's candidates reached beyond it, m/s (informational)."""
        return self._impl.overlap_mps

    def __repr__(self) -> str:
        return (
            f"SpeedConditionedSet({self.family}, {len(self.edges_mps) + 1} bins, max_size={self.max_size}, "
            f"T={self.horizon})"
        )
