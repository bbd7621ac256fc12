#!/usr/bin/env python3
"""The devkit's OffRoadRate for bench/off_road_bench.cpp, in its own process so that its
peak RSS is its own: OffRoadRate(helper, []) (which builds the whole drivable-area mask of
every map) and then its verdict on each mode of the given submission, one mode at a time.

Run with PYTHONPATH=<devkit>/python-sdk:../shared/tools/devkit/shims (see
../shared/tools/devkit/README.md).

usage: devkit_off_road.py DATAROOT SUBMISSION.json
  SUBMISSION.json: tests/eval/fixtures/offroad_edges_mini_val.json's layout
  ->  line 1: "tables_s masks_s modes_s peak_mib n_modes"
      line 2: the verdicts, one character per mode ("1" off-road, "0" not), in order
"""
import json
import resource
import sys
import time

import numpy as np

dataroot, submission = sys.argv[1], sys.argv[2]
from nuscenes import NuScenes  # noqa: E402
from nuscenes.eval.prediction.data_classes import Prediction  # noqa: E402
from nuscenes.eval.prediction.metrics import OffRoadRate  # noqa: E402
from nuscenes.prediction import PredictHelper  # noqa: E402

with open(submission) as f:
    predictions = json.load(f)["predictions"]

t = time.perf_counter()
helper = PredictHelper(NuScenes("v1.0-mini", dataroot=dataroot, verbose=False))
tables_s = time.perf_counter() - t
t = time.perf_counter()
off_road = OffRoadRate(helper, [])
masks_s = time.perf_counter() - t

verdicts = []
t = time.perf_counter()
for p in predictions:
    modes = [[q] * 12 for q in p["points"]] + p["paths"]
    for mode in modes:
        pred = Prediction(p["instance"], p["sample"], np.array([mode]), np.ones(1))
        verdicts.append("1" if float(np.asarray(off_road(None, pred)).reshape(-1)[0]) > 0 else "0")
modes_s = time.perf_counter() - t
peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(f"{tables_s:.3f} {masks_s:.3f} {modes_s:.3f} {peak_mib:.1f} {len(verdicts)}")
print("".join(verdicts))
