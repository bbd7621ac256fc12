"""The CoverNet paper's physics baselines (§4.2) from Python, computed by covernet's C++
library (covernet::predict, predict/physics.hpp) with the nuScenes devkit's arithmetic
(nuscenes/prediction/models/physics.py at d9de17a).

- :func:`predict`: the predictions ``covernet predict --model MODEL`` writes, for any tokens
  of a loaded :class:`~covernet.nuscenes.Dataroot` (global frame, one mode each).
- :func:`kinematics`: the devkit's ``KinematicsData`` of an agent sample, the tuple
  ``(x, y, vx, vy, ax, ay, speed, yaw_rate, acceleration, yaw)`` with NaN as 0.
- The four motion models on such a tuple (:func:`constant_velocity_heading`,
  :func:`constant_acceleration_and_heading`, :func:`constant_speed_and_yaw_rate`,
  :func:`constant_magnitude_accel_and_yaw_rate`) and the oracle's choice among them
  (:func:`physics_oracle`).

Paths are float64 [T, 2] in the global frame, metres, the present excluded: T =
``len(np.arange(dt, seconds_ahead + dt, dt))`` points, dt = 1 / frequency_hz (12 for 6 s at
2 Hz). ``seconds_ahead`` must be a positive multiple of 0.5 s (ValueError otherwise), as
the devkit asserts. Everything runs with the GIL released.
"""

from __future__ import annotations

from typing import Sequence, Tuple

import numpy as np

from covernet import _covernet
from covernet.nuscenes import AgentSample, Dataroot

__all__ = [
    "MODELS",
    "MOTION_MODELS",
    "constant_acceleration_and_heading",
    "constant_magnitude_accel_and_yaw_rate",
    "constant_speed_and_yaw_rate",
    "constant_velocity_heading",
    "kinematics",
    "physics_oracle",
    "predict",
]

KinematicsData = Tuple[float, float, float, float, float, float, float, float, float, float]

#: The predictors ``covernet predict --model`` knows.
MODELS = ("constant_velocity_heading", "physics_oracle")

#: The four motion models in the devkit's oracle order (its ``path_funs``).
MOTION_MODELS = (
    "constant_acceleration_and_heading",
    "constant_magnitude_accel_and_yaw_rate",
    "constant_speed_and_yaw_rate",
    "constant_velocity_heading",
)


def kinematics(sample: AgentSample) -> KinematicsData:
    """The devkit's ``_kinematics_from_tokens`` for an agent sample: position, velocity and
    acceleration vectors along the heading, speed, yaw rate, acceleration, heading; NaN
    speed, acceleration or yaw rate become 0 (predict::kinematics_from_sample)."""
    return tuple(_covernet.physics_kinematics(sample))  # type: ignore[return-value]


def _tuple(kinematics_data: Sequence[float]) -> list:
    values = [float(v) for v in kinematics_data]
    if len(values) != 10:
        raise ValueError(f"kinematics: {len(values)} values, expected the devkit's 10 "
                         "(x, y, vx, vy, ax, ay, speed, yaw_rate, acceleration, yaw)")
    return values


def _path(model: str, kinematics_data: Sequence[float], seconds_ahead: float, frequency_hz: int) -> np.ndarray:
    return _covernet.physics_path(model, _tuple(kinematics_data), float(seconds_ahead), int(frequency_hz))[0]


def constant_velocity_heading(kinematics_data: Sequence[float], seconds_ahead: float = 6.0,
                              frequency_hz: int = 2) -> np.ndarray:
    """x + t vx, y + t vy: [T, 2] float64."""
    return _path("constant_velocity_heading", kinematics_data, seconds_ahead, frequency_hz)


def constant_acceleration_and_heading(kinematics_data: Sequence[float], seconds_ahead: float = 6.0,
                                      frequency_hz: int = 2) -> np.ndarray:
    """x + t vx + t^2 ax / 2, likewise y: [T, 2] float64."""
    return _path("constant_acceleration_and_heading", kinematics_data, seconds_ahead, frequency_hz)


def constant_speed_and_yaw_rate(kinematics_data: Sequence[float], seconds_ahead: float = 6.0,
                                frequency_hz: int = 2) -> np.ndarray:
    """Steps of speed dt along the heading, the heading turning by yaw_rate dt after each."""
    return _path("constant_speed_and_yaw_rate", kinematics_data, seconds_ahead, frequency_hz)


def constant_magnitude_accel_and_yaw_rate(kinematics_data: Sequence[float], seconds_ahead: float = 6.0,
                                          frequency_hz: int = 2) -> np.ndarray:
    """As :func:`constant_speed_and_yaw_rate`, the speed growing by acceleration dt per step."""
    return _path("constant_magnitude_accel_and_yaw_rate", kinematics_data, seconds_ahead, frequency_hz)


def physics_oracle(kinematics_data: Sequence[float], ground_truth: np.ndarray, seconds_ahead: float = 6.0,
                   frequency_hz: int = 2) -> Tuple[int, np.ndarray]:
    """``(index, path)``: of the four models (in :data:`MOTION_MODELS` order) the one whose
    path has the smallest Frobenius norm of ``path - ground_truth``, the first on a tie;
    ``ground_truth`` is [T, 2] global (ValueError for another shape)."""
    truth = np.ascontiguousarray(ground_truth, dtype=np.float64)
    index, path = _covernet.physics_oracle_path(_tuple(kinematics_data), truth, float(seconds_ahead),
                                                int(frequency_hz))
    return int(index), path[0]


def predict(dataroot: Dataroot, tokens: Sequence[str], model: str = "constant_velocity_heading", *,
            seconds_ahead: float = 6.0) -> np.ndarray:
    """float64 [N, T, 2], global frame: the single mode of ``model``
    (``"constant_velocity_heading"`` or ``"physics_oracle"``) for each ``"<instance>_<sample>"``
    token, as ``covernet predict --model MODEL`` computes it (the same numbers bit for bit).
    ValueError for an unknown model or token, or an oracle agent with too short a future."""
    if not isinstance(dataroot, Dataroot):
        raise TypeError(f"dataroot: expected a covernet.nuscenes.Dataroot, got {type(dataroot).__name__}")
    return _covernet.predict_physics(dataroot._impl, [str(t) for t in tokens], str(model), float(seconds_ahead))
