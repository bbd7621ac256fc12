"""covernet.devkit: the nuScenes devkit's prediction API under its own names, computed by
covernet. A devkit script changes its imports and nothing else::

    from covernet.devkit import NuScenes, PredictHelper, get_prediction_challenge_split
    from covernet.devkit import (InputRepresentation, StaticLayerRasterizer,
                                 AgentBoxesWithFadedHistory, Rasterizer)

    nusc = NuScenes("v1.0-mini", dataroot=DATAROOT)
    helper = PredictHelper(nusc)
    tokens = get_prediction_challenge_split("mini_val", dataroot=DATAROOT)
    mtp_input = InputRepresentation(StaticLayerRasterizer(helper),
                                    AgentBoxesWithFadedHistory(helper, seconds_of_history=1),
                                    Rasterizer())
    image = mtp_input.make_input_representation(instance_token, sample_token)

The helper's numbers are those of the devkit at d9de17a (nuscenes/prediction/helper.py);
``make_input_representation`` gives its pixels exactly (covernet's devkit-parity raster,
value fade). What is not covered raises NotImplementedError saying so: docs/python.md.

The physics baselines (``ConstantVelocityHeading``, ``PhysicsOracle``: covernet.devkit.physics,
the devkit's nuscenes.prediction.models.physics), ``Prediction``
(covernet.devkit.data_classes) and the metrics module (covernet.devkit.metrics, the
devkit's nuscenes.eval.prediction.metrics) are computed by covernet's C++ library too.
"""

from covernet.devkit import data_classes, metrics, physics
from covernet.devkit.data_classes import Prediction
from covernet.devkit.helper import NuScenes, PredictHelper, get_prediction_challenge_split
from covernet.devkit.input_representation import (
    AgentBoxesWithFadedHistory,
    InputRepresentation,
    Rasterizer,
    StaticLayerRasterizer,
)
from covernet.devkit.physics import ConstantVelocityHeading, PhysicsOracle

__all__ = [
    "AgentBoxesWithFadedHistory",
    "ConstantVelocityHeading",
    "InputRepresentation",
    "NuScenes",
    "PhysicsOracle",
    "PredictHelper",
    "Prediction",
    "Rasterizer",
    "StaticLayerRasterizer",
    "data_classes",
    "get_prediction_challenge_split",
    "metrics",
    "physics",
]
