import abc
from typing import Any, Tuple

from covernet.devkit.data_classes import Prediction

KinematicsData = Tuple[float, float, float, float, float, float, float, float, float, float]

def _kinematics_from_tokens(helper: Any, instance: str, sample: str) -> KinematicsData: ...

class Baseline(abc.ABC):
    helper: Any
    sec_from_now: float
    sampled_at: int
    def __init__(self, sec_from_now: float, helper: Any) -> None: ...
    @abc.abstractmethod
    def __call__(self, token: str) -> Prediction: ...

class ConstantVelocityHeading(Baseline):
    def __call__(self, token: str) -> Prediction: ...

class PhysicsOracle(Baseline):
    def __call__(self, token: str) -> Prediction: ...
