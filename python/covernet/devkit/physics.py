"""The devkit's ``nuscenes.prediction.models.physics`` (d9de17a): ``ConstantVelocityHeading``
and ``PhysicsOracle``, called on a token ``"<instance>_<sample>"`` and returning a
:class:`~covernet.devkit.data_classes.Prediction` of one mode (global frame), probability 1.

The steps are the devkit's, so that code (and the devkit's unit tests) that patch them
still work: ``_kinematics_from_tokens(helper, instance, sample)`` gives the
``KinematicsData`` tuple, which covernet's C++ motion models (covernet.physics) turn into
paths. With a :class:`covernet.devkit.PredictHelper` the tuple comes from the C++ agent
sample, so the predictions equal ``covernet predict``'s bit for bit; any other helper
object (the devkit's own, a mock) is asked as the devkit asks it.
"""

from __future__ import annotations

import abc
from typing import Any

import numpy as np

from covernet import physics as _physics
from covernet.devkit.data_classes import Prediction
from covernet.devkit.helper import PredictHelper

__all__ = ["Baseline", "ConstantVelocityHeading", "KinematicsData", "PhysicsOracle"]

KinematicsData = _physics.KinematicsData


def _quaternion_yaw(rotation: Any) -> float:
    # The devkit's quaternion_yaw: the rotated x axis' angle, of the normalised [w, x, y, z].
    w, x, y, z = np.asarray(rotation, dtype=np.float64) / np.linalg.norm(np.asarray(rotation, dtype=np.float64))
    return float(np.arctan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z)))


def _kinematics_from_tokens(helper: Any, instance: str, sample: str) -> KinematicsData:
    """The devkit's KinematicsData (x, y, vx, vy, ax, ay, velocity, yaw_rate, acceleration,
    yaw) of the agent, NaN speed, acceleration or yaw rate as 0. KeyError for an (instance,
    sample) pair without annotation."""
    if isinstance(helper, PredictHelper) and "_dataset" in vars(helper):  # not a mock of one
        helper.get_sample_annotation(instance, sample)  # KeyError first, as the devkit
        agent = helper._dataset.agent_sample(f"{instance}_{sample}", past_s=0.0, future_s=0.0)
        return _physics.kinematics(agent)
    annotation = helper.get_sample_annotation(instance, sample)
    x, y, _ = annotation["translation"]
    yaw = _quaternion_yaw(annotation["rotation"])
    values = []
    for get in (helper.get_velocity_for_agent, helper.get_acceleration_for_agent,
                helper.get_heading_change_rate_for_agent):
        v = get(instance, sample)
        values.append(0.0 if np.isnan(v) else float(v))
    velocity, acceleration, yaw_rate = values
    hx, hy = np.cos(yaw), np.sin(yaw)
    return (x, y, velocity * hx, velocity * hy, acceleration * hx, acceleration * hy, velocity, yaw_rate,
            acceleration, yaw)


class Baseline(abc.ABC):
    """``Baseline(sec_from_now, helper)``: ``sec_from_now`` must be divisible by 0.5
    (AssertionError otherwise, as the devkit); predictions are made at 2 Hz."""

    def __init__(self, sec_from_now: float, helper: Any) -> None:
        if sec_from_now % 0.5 != 0:
            raise AssertionError(f"Parameter sec from now must be divisible by 0.5. Received {sec_from_now}.")
        self.helper = helper
        self.sec_from_now = sec_from_now
        self.sampled_at = 2  # 2 Hz between annotations.

    @abc.abstractmethod
    def __call__(self, token: str) -> Prediction:
        pass


class ConstantVelocityHeading(Baseline):
    """Makes predictions according to the constant velocity and heading model."""

    def __call__(self, token: str) -> Prediction:
        instance, sample = token.split("_")
        kinematics = _kinematics_from_tokens(self.helper, instance, sample)
        path = _physics.constant_velocity_heading(kinematics, self.sec_from_now, self.sampled_at)
        return Prediction(instance, sample, np.expand_dims(path, 0), np.array([1]))


class PhysicsOracle(Baseline):
    """Of four physics models (constant acceleration and heading, constant acceleration
    magnitude and yaw rate, constant speed and yaw rate, constant velocity and heading),
    the one closest to the ground truth (smallest Frobenius norm of the difference)."""

    def __call__(self, token: str) -> Prediction:
        instance, sample = token.split("_")
        kinematics = _kinematics_from_tokens(self.helper, instance, sample)
        ground_truth = self.helper.get_future_for_agent(instance, sample, self.sec_from_now, in_agent_frame=False)
        if ground_truth.shape[0] != int(self.sec_from_now * self.sampled_at):
            raise AssertionError(f"Ground truth does not correspond to {self.sec_from_now} seconds.")
        _, oracle = _physics.physics_oracle(kinematics, ground_truth, self.sec_from_now, self.sampled_at)
        return Prediction(instance, sample, np.expand_dims(oracle, 0), np.array([1]))
