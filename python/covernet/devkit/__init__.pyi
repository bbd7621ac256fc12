from covernet.devkit.helper import (NuScenes as NuScenes, PredictHelper as PredictHelper,
                                    get_prediction_challenge_split as get_prediction_challenge_split)
from covernet.devkit.input_representation import (AgentBoxesWithFadedHistory as AgentBoxesWithFadedHistory,
                                                  InputRepresentation as InputRepresentation,
                                                  Rasterizer as Rasterizer,
                                                  StaticLayerRasterizer as StaticLayerRasterizer)

__all__: list
