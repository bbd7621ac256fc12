from typing import Callable, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from covernet.devkit.helper import PredictHelper

Color = Tuple[int, int, int]

class StaticLayerRasterizer:
    helper: PredictHelper
    layer_names: List[str]
    colors: List[Color]
    resolution: float
    meters_ahead: float
    meters_behind: float
    meters_left: float
    meters_right: float
    def __init__(self, helper: PredictHelper, layer_names: Optional[List[str]] = ...,
                 colors: Optional[List[Color]] = ..., resolution: float = ..., meters_ahead: float = ...,
                 meters_behind: float = ..., meters_left: float = ..., meters_right: float = ...) -> None: ...
    def extent(self) -> Tuple[float, float, float, float, float]: ...
    def make_representation(self, instance_token: str, sample_token: str) -> npt.NDArray[np.uint8]: ...

class AgentBoxesWithFadedHistory:
    helper: PredictHelper
    seconds_of_history: float
    frequency_in_hz: float
    resolution: float
    meters_ahead: float
    meters_behind: float
    meters_left: float
    meters_right: float
    def __init__(self, helper: PredictHelper, seconds_of_history: float = ..., frequency_in_hz: float = ...,
                 resolution: float = ..., meters_ahead: float = ..., meters_behind: float = ...,
                 meters_left: float = ..., meters_right: float = ...,
                 color_mapping: Optional[Callable[[str], Color]] = ...) -> None: ...
    def extent(self) -> Tuple[float, float, float, float, float]: ...
    def make_representation(self, instance_token: str, sample_token: str) -> npt.NDArray[np.uint8]: ...

class Rasterizer:
    def combine(self, data: List[npt.NDArray[np.uint8]]) -> npt.NDArray[np.uint8]: ...

class InputRepresentation:
    static_layer_rasterizer: StaticLayerRasterizer
    agent_rasterizer: AgentBoxesWithFadedHistory
    combinator: Rasterizer
    def __init__(self, static_layer: StaticLayerRasterizer, agent: AgentBoxesWithFadedHistory,
                 combinator: Rasterizer) -> None: ...
    def make_input_representation(self, instance_token: str, sample_token: str) -> npt.NDArray[np.uint8]: ...
