from covernet.devkit.helper import (NuScenes as NuScenes, PredictHelper as PredictHelper,
                                    get_prediction_challenge_split as get_prediction_challenge_split)
from covernet.devkit.input_representation import (AgentBoxesWithFadedHistory as AgentBoxesWithFadedHistory,
                                                  InputRepresentation as InputRepresentation,
                                                  Rasterizer as Rasterizer,
                                                  StaticLayerRasterizer as StaticLayerRasterizer)
from covernet.devkit import data_classes as data_classes, metrics as metrics, physics as physics
from covernet.devkit.data_classes import Prediction as Prediction
from covernet.devkit.physics import (ConstantVelocityHeading as ConstantVelocityHeading,
                                     PhysicsOracle as PhysicsOracle)

__all__: list
