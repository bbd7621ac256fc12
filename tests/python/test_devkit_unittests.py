"""The devkit's own unit tests of the pure functions and classes that covernet.devkit
re-implements (its metrics tests, its physics-model tests, its Prediction test), run
unchanged against covernet.devkit: the test files are loaded from COVERNET_DEVKIT (the
devkit's python-sdk folder) while ``nuscenes.*`` names the covernet.devkit modules, so
that every ``from nuscenes... import`` and every ``patch("nuscenes....")`` in them reaches
covernet's code. Skipped, saying so, when COVERNET_DEVKIT is not set.

TestOffRoadRate (the devkit's four map cases) is skipped: its answers are those of the
full nuScenes maps, and ../shared/data's maps are clipped around the mini scenes (the
devkit gives other fractions there too; test_devkit_metrics.py compares with it)."""

import importlib.util
import os
import sys
import types
import unittest
from pathlib import Path

import pytest

import covernet.devkit
from covernet.devkit import data_classes, metrics, physics

_FILES = {
    "metrics": "nuscenes/eval/prediction/tests/test_metrics.py",
    "physics": "nuscenes/prediction/tests/test_physics_models.py",
    "data_classes": "nuscenes/eval/prediction/tests/test_dataclasses.py",
}


def _fake_nuscenes() -> dict:
    """sys.modules entries under which the devkit's names are covernet.devkit's."""
    mods = {name: types.ModuleType(name) for name in (
        "nuscenes", "nuscenes.eval", "nuscenes.eval.prediction", "nuscenes.prediction", "nuscenes.prediction.models")}
    mods["nuscenes"].NuScenes = covernet.devkit.NuScenes
    mods["nuscenes"].eval = mods["nuscenes.eval"]
    mods["nuscenes"].prediction = mods["nuscenes.prediction"]
    mods["nuscenes.eval"].prediction = mods["nuscenes.eval.prediction"]
    mods["nuscenes.eval.prediction"].metrics = metrics
    mods["nuscenes.eval.prediction"].data_classes = data_classes
    mods["nuscenes.prediction"].PredictHelper = covernet.devkit.PredictHelper
    mods["nuscenes.prediction"].models = mods["nuscenes.prediction.models"]
    mods["nuscenes.prediction.models"].physics = physics
    mods["nuscenes.eval.prediction.metrics"] = metrics
    mods["nuscenes.eval.prediction.data_classes"] = data_classes
    mods["nuscenes.prediction.models.physics"] = physics
    for name, module in list(mods.items()):
        if isinstance(module, types.ModuleType) and module.__name__ == name:
            module.__path__ = []  # a package, for importlib
    return mods


class _Swapped:
    """Installs the fake ``nuscenes`` package around each test."""

    def __enter__(self):
        self.saved = {k: v for k, v in sys.modules.items() if k == "nuscenes" or k.startswith("nuscenes.")}
        for k in self.saved:
            del sys.modules[k]
        sys.modules.update(_fake_nuscenes())
        return self

    def __exit__(self, *exc):
        for k in [k for k in sys.modules if k == "nuscenes" or k.startswith("nuscenes.")]:
            del sys.modules[k]
        sys.modules.update(self.saved)
        return False


def _load(key: str):
    root = os.environ.get("COVERNET_DEVKIT")
    if not root:
        return None
    path = Path(root) / _FILES[key]
    if not path.is_file():
        return None
    with _Swapped():
        spec = importlib.util.spec_from_file_location(f"covernet_devkit_unittests_{key}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return module


def _run_swapped(cls):
    """cls, run with the fake package installed."""

    class Swapped(cls):
        def run(self, result=None):
            with _Swapped():
                return super().run(result)

    Swapped.__name__ = Swapped.__qualname__ = cls.__name__
    return Swapped


_modules = {key: _load(key) for key in _FILES}

if all(m is None for m in _modules.values()):
    def test_devkit_unit_tests_need_the_devkit():
        pytest.skip("COVERNET_DEVKIT (the devkit's python-sdk folder) is not set: the devkit's own metrics, "
                    "physics and Prediction unit tests are not run against covernet.devkit")
else:
    for _key, _module in _modules.items():
        if _module is None:
            continue
        for _name in dir(_module):
            _obj = getattr(_module, _name)
            if isinstance(_obj, type) and issubclass(_obj, unittest.TestCase) and _obj.__module__ == _module.__name__:
                _wrapped = _run_swapped(_obj)
                if _name == "TestOffRoadRate":
                    # Its answers hold on the full nuScenes maps; ../shared/data's maps are
                    # clipped around the mini scenes, where the devkit itself fails them
                    # (test_devkit_metrics.py compares the two on these cases instead).
                    _wrapped = unittest.skip("the devkit's OffRoadRate answers are for the full maps; "
                                             "../shared/data's are clipped (the devkit itself gives other "
                                             "fractions there)")(_wrapped)
                globals()[f"{_name}_{_key}" if _name in globals() else _name] = _wrapped
