"""The devkit's input representation (nuscenes/prediction/input_representation/) under
its names: ``InputRepresentation(StaticLayerRasterizer(helper),
AgentBoxesWithFadedHistory(helper, seconds_of_history=...), Rasterizer())``.

``make_input_representation(instance, sample)`` is covernet's devkit-parity raster with
the devkit's value fade, pixel for pixel the devkit's image (uint8 [H, W, 3], RGB). The
C++ rasterizer draws map and agents in one pass, so the layers alone
(``StaticLayerRasterizer.make_representation``, ``AgentBoxesWithFadedHistory.make_representation``)
and options it does not draw (other layer names or colours, a colour mapping, another
history frequency, static and agent layers of different extents) raise
NotImplementedError naming what is missing, rather than giving a different image.
"""

from __future__ import annotations

from typing import Any, Callable, List, Optional, Tuple

import numpy as np

from covernet import raster as _raster
from covernet.devkit.helper import PredictHelper

Color = Tuple[int, int, int]

_DEFAULT_LAYERS = ["drivable_area", "ped_crossing", "walkway"]
_DEFAULT_COLORS = [(255, 255, 255), (119, 136, 153), (0, 0, 255)]


def _extent(resolution: float, meters_ahead: float, meters_behind: float, meters_left: float,
            meters_right: float) -> Tuple[float, float, float, float, float]:
    return (float(resolution), float(meters_ahead), float(meters_behind), float(meters_left), float(meters_right))


def _check_helper(helper: Any) -> PredictHelper:
    if not isinstance(helper, PredictHelper):
        raise TypeError(f"helper: expected a covernet.devkit.PredictHelper, got {type(helper).__name__}")
    return helper


class StaticLayerRasterizer:
    """The devkit's ``StaticLayerRasterizer(helper, layer_names=None, colors=None,
    resolution=0.1, meters_ahead=40, meters_behind=10, meters_left=25, meters_right=25)``."""

    def __init__(self, helper: PredictHelper, layer_names: Optional[List[str]] = None,
                 colors: Optional[List[Color]] = None, resolution: float = 0.1, meters_ahead: float = 40,
                 meters_behind: float = 10, meters_left: float = 25, meters_right: float = 25) -> None:
        self.helper = _check_helper(helper)
        self.layer_names = list(layer_names) if layer_names else list(_DEFAULT_LAYERS)
        self.colors = [tuple(c) for c in colors] if colors else list(_DEFAULT_COLORS)
        if self.layer_names != _DEFAULT_LAYERS or self.colors != _DEFAULT_COLORS:
            raise NotImplementedError(
                f"StaticLayerRasterizer: covernet draws the devkit's default layers {_DEFAULT_LAYERS} in "
                f"{_DEFAULT_COLORS}; got layer_names={self.layer_names}, colors={self.colors}")
        self.resolution = resolution
        self.meters_ahead = meters_ahead
        self.meters_behind = meters_behind
        self.meters_left = meters_left
        self.meters_right = meters_right

    def extent(self) -> Tuple[float, float, float, float, float]:
        return _extent(self.resolution, self.meters_ahead, self.meters_behind, self.meters_left, self.meters_right)

    def make_representation(self, instance_token: str, sample_token: str) -> np.ndarray:
        raise NotImplementedError(
            "StaticLayerRasterizer.make_representation: covernet draws map and agents in one pass; "
            "use InputRepresentation(...).make_input_representation, or covernet.raster.Rasterizer")


class AgentBoxesWithFadedHistory:
    """The devkit's ``AgentBoxesWithFadedHistory(helper, seconds_of_history=2,
    frequency_in_hz=2, resolution=0.1, meters_ahead=40, meters_behind=10, meters_left=25,
    meters_right=25, color_mapping=None)``."""

    def __init__(self, helper: PredictHelper, seconds_of_history: float = 2, frequency_in_hz: float = 2,
                 resolution: float = 0.1, meters_ahead: float = 40, meters_behind: float = 10,
                 meters_left: float = 25, meters_right: float = 25,
                 color_mapping: Optional[Callable[[str], Color]] = None) -> None:
        self.helper = _check_helper(helper)
        if not resolution > 0:
            raise ValueError(f"Resolution must be positive. Received {resolution}.")
        if frequency_in_hz != 2:
            raise NotImplementedError(f"AgentBoxesWithFadedHistory: frequency_in_hz={frequency_in_hz}; covernet "
                                      "draws nuScenes' 2 Hz keyframes (the devkit's default)")
        if color_mapping is not None:
            raise NotImplementedError("AgentBoxesWithFadedHistory: covernet draws the devkit's default_colors; "
                                      "a color_mapping is not supported")
        self.seconds_of_history = seconds_of_history
        self.frequency_in_hz = frequency_in_hz
        self.resolution = resolution
        self.meters_ahead = meters_ahead
        self.meters_behind = meters_behind
        self.meters_left = meters_left
        self.meters_right = meters_right
        self.color_mapping = None

    def extent(self) -> Tuple[float, float, float, float, float]:
        return _extent(self.resolution, self.meters_ahead, self.meters_behind, self.meters_left, self.meters_right)

    def make_representation(self, instance_token: str, sample_token: str) -> np.ndarray:
        raise NotImplementedError(
            "AgentBoxesWithFadedHistory.make_representation: covernet draws map and agents in one pass; "
            "use InputRepresentation(...).make_input_representation, or covernet.raster.Rasterizer")


class Rasterizer:
    """The devkit's combinator ``Rasterizer()`` (agents over the map layers)."""

    def combine(self, data: List[np.ndarray]) -> np.ndarray:
        raise NotImplementedError(
            "Rasterizer.combine: covernet combines inside make_input_representation; the layers are not drawn apart")


class InputRepresentation:
    """The devkit's ``InputRepresentation(static_layer, agent, combinator)``."""

    def __init__(self, static_layer: StaticLayerRasterizer, agent: AgentBoxesWithFadedHistory,
                 combinator: Rasterizer) -> None:
        if not isinstance(static_layer, StaticLayerRasterizer) or not isinstance(agent, AgentBoxesWithFadedHistory) \
                or not isinstance(combinator, Rasterizer):
            raise NotImplementedError(
                "InputRepresentation: covernet draws covernet.devkit's StaticLayerRasterizer, "
                "AgentBoxesWithFadedHistory and Rasterizer; other representations are not supported")
        if static_layer.extent() != agent.extent():
            raise NotImplementedError(
                f"InputRepresentation: the static layers (resolution, ahead, behind, left, right = "
                f"{static_layer.extent()}) and the agents ({agent.extent()}) differ; covernet draws both alike")
        if agent.helper.data is not static_layer.helper.data:
            raise NotImplementedError("InputRepresentation: the two layers' helpers read different NuScenes objects")
        self.static_layer_rasterizer = static_layer
        self.agent_rasterizer = agent
        self.combinator = combinator
        resolution, ahead, behind, left, right = agent.extent()
        self._rasterizer = _raster.Rasterizer(
            agent.helper.data.dataset, resolution_m=resolution, meters_ahead=ahead, meters_behind=behind,
            meters_left=left, meters_right=right, history_s=float(agent.seconds_of_history), fade="value",
            devkit_parity=True)

    def make_input_representation(self, instance_token: str, sample_token: str) -> np.ndarray:
        """uint8 [H, W, 3], RGB: the devkit's image, pixel for pixel."""
        self.agent_rasterizer.helper.get_sample_annotation(instance_token, sample_token)  # KeyError, as the devkit
        return self._rasterizer.render(f"{instance_token}_{sample_token}")
