from typing import Sequence, Tuple

import numpy as np
import numpy.typing as npt

from covernet.nuscenes import AgentSample, Dataroot

KinematicsData = Tuple[float, float, float, float, float, float, float, float, float, float]
MODELS: Tuple[str, ...]
MOTION_MODELS: Tuple[str, ...]

def kinematics(sample: AgentSample) -> KinematicsData: ...
def constant_velocity_heading(kinematics_data: Sequence[float], seconds_ahead: float = ...,
                              frequency_hz: int = ...) -> npt.NDArray[np.float64]: ...
def constant_acceleration_and_heading(kinematics_data: Sequence[float], seconds_ahead: float = ...,
                                      frequency_hz: int = ...) -> npt.NDArray[np.float64]: ...
def constant_speed_and_yaw_rate(kinematics_data: Sequence[float], seconds_ahead: float = ...,
                                frequency_hz: int = ...) -> npt.NDArray[np.float64]: ...
def constant_magnitude_accel_and_yaw_rate(kinematics_data: Sequence[float], seconds_ahead: float = ...,
                                          frequency_hz: int = ...) -> npt.NDArray[np.float64]: ...
def physics_oracle(kinematics_data: Sequence[float], ground_truth: npt.ArrayLike, seconds_ahead: float = ...,
                   frequency_hz: int = ...) -> Tuple[int, npt.NDArray[np.float64]]: ...
def predict(dataroot: Dataroot, tokens: Sequence[str], model: str = ..., *,
            seconds_ahead: float = ...) -> npt.NDArray[np.float64]: ...
