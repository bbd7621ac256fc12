"""The devkit's ``nuscenes.eval.prediction.data_classes`` (d9de17a): :class:`Prediction`,
what the physics models return and the metrics take."""

from __future__ import annotations

from typing import Any, Dict

import numpy as np

__all__ = ["MAX_NUMBER_OF_MODES", "Prediction"]

MAX_NUMBER_OF_MODES = 25


class Prediction:
    """``Prediction(instance, sample, prediction, probabilities)``: one agent's modes
    ``prediction`` [num_modes, n_timesteps, 2] (global frame) and ``probabilities``
    [num_modes], checked as the devkit checks them (ValueError with its messages)."""

    def __init__(self, instance: str, sample: str, prediction: np.ndarray, probabilities: np.ndarray) -> None:
        self.is_valid(instance, sample, prediction, probabilities)
        self.instance = instance
        self.sample = sample
        self.prediction = prediction
        self.probabilities = probabilities

    @property
    def number_of_modes(self) -> int:
        return self.prediction.shape[0]

    def serialize(self) -> Dict[str, Any]:
        """To json: the submission record."""
        return {"instance": self.instance, "sample": self.sample, "prediction": self.prediction.tolist(),
                "probabilities": self.probabilities.tolist()}

    @classmethod
    def deserialize(cls, content: Dict[str, Any]) -> "Prediction":
        return cls(instance=content["instance"], sample=content["sample"],
                   prediction=np.array(content["prediction"]), probabilities=np.array(content["probabilities"]))

    @staticmethod
    def is_valid(instance: Any, sample: Any, prediction: Any, probabilities: Any) -> None:
        if not isinstance(prediction, np.ndarray):
            raise ValueError(f"Error: prediction must be of type np.ndarray. Received {str(type(prediction))}.")
        if not isinstance(probabilities, np.ndarray):
            raise ValueError(f"Error: probabilities must be of type np.ndarray. Received {type(probabilities)}.")
        if not isinstance(instance, str):
            raise ValueError(f"Error: instance token must be of type string. Received {type(instance)}")
        if not isinstance(sample, str):
            raise ValueError(f"Error: sample token must be of type string. Received {type(sample)}.")
        if prediction.ndim != 3:
            raise ValueError("Error: prediction must have three dimensions (number of modes, number of timesteps, 2).\n"
                             f"Received {prediction.ndim}")
        if probabilities.ndim != 1:
            raise ValueError(f"Error: probabilities must be a single dimension. Received {probabilities.ndim}.")
        if len(probabilities) != prediction.shape[0]:
            raise ValueError("Error: there must be the same number of probabilities as predicted modes.\n"
                             f"Received {len(probabilities)} probabilities and {prediction.shape[0]} modes.")
        if prediction.shape[0] > MAX_NUMBER_OF_MODES:
            raise ValueError(f"Error: prediction contains more than {MAX_NUMBER_OF_MODES} modes.")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Prediction):
            return NotImplemented
        return (self.instance == other.instance and self.sample == other.sample
                and np.array_equal(self.prediction, other.prediction)
                and np.array_equal(self.probabilities, other.probabilities))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"Prediction(instance={self.instance}, sample={self.sample},"
                f" prediction={self.prediction}, probabilities={self.probabilities})")
