from typing import Any, Dict

import numpy as np

MAX_NUMBER_OF_MODES: int

class Prediction:
    instance: str
    sample: str
    prediction: np.ndarray
    probabilities: np.ndarray
    def __init__(self, instance: str, sample: str, prediction: np.ndarray, probabilities: np.ndarray) -> None: ...
    @property
    def number_of_modes(self) -> int: ...
    def serialize(self) -> Dict[str, Any]: ...
    @classmethod
    def deserialize(cls, content: Dict[str, Any]) -> Prediction: ...
    @staticmethod
    def is_valid(instance: Any, sample: Any, prediction: Any, probabilities: Any) -> None: ...
