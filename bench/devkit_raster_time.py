#!/usr/bin/env python3
"""The devkit's input rasters with cv2.imwrite each, timed for bench/raster_bench.cpp.

Runs the devkit itself (nutonomy/nuscenes-devkit d9de17a, python-sdk) as
../shared/tools/devkit/README.md describes:

  PYTHONPATH=<devkit>/python-sdk:<shared>/tools/devkit/shims /usr/bin/python3 \\
      bench/devkit_raster_time.py DATAROOT TOKENS_FILE OUT_DIR

TOKENS_FILE: one "<instance>_<sample>" a line (raster_bench writes the ones it times).
The one-off loading (tables, PredictHelper, InputRepresentation(StaticLayerRasterizer,
AgentBoxesWithFadedHistory(seconds_of_history=1), Rasterizer()), whose StaticLayerRasterizer
loads every map) is timed apart; then, per token, make_input_representation and
cv2.imwrite of it as OUT_DIR/<token>.png (RGB to BGR as the devkit's own figures do).
Prints one JSON line: load_s, n, and mean and median ms of render, write and both.
"""
import json
import os
import statistics
import sys
import time

import cv2
from nuscenes import NuScenes
from nuscenes.prediction import PredictHelper
from nuscenes.prediction.input_representation.agents import AgentBoxesWithFadedHistory
from nuscenes.prediction.input_representation.combinators import Rasterizer
from nuscenes.prediction.input_representation.interface import InputRepresentation
from nuscenes.prediction.input_representation.static_layers import StaticLayerRasterizer


def main():
    dataroot, tokens_file, out_dir = sys.argv[1], sys.argv[2], sys.argv[3]
    with open(tokens_file) as f:
        tokens = [line.strip() for line in f if line.strip()]
    start = time.perf_counter()
    nusc = NuScenes('v1.0-mini', dataroot, verbose=False)
    helper = PredictHelper(nusc)
    rep = InputRepresentation(StaticLayerRasterizer(helper), AgentBoxesWithFadedHistory(helper, seconds_of_history=1),
                              Rasterizer())
    load_s = time.perf_counter() - start
    render, write = [], []
    for tok in tokens:
        instance, sample = tok.split('_')
        t0 = time.perf_counter()
        img = rep.make_input_representation(instance, sample)
        t1 = time.perf_counter()
        if not cv2.imwrite(os.path.join(out_dir, tok + '.png'), img[:, :, ::-1]):
            sys.exit('devkit_raster_time.py: cv2.imwrite failed in ' + out_dir)
        t2 = time.perf_counter()
        render.append(t1 - t0)
        write.append(t2 - t1)
    both = [r + w for r, w in zip(render, write)]

    def ms(values, f):
        return 1e3 * f(values)

    print(json.dumps({'load_s': load_s, 'n': len(tokens),
                      'render_mean_ms': ms(render, statistics.fmean), 'render_median_ms': ms(render, statistics.median),
                      'write_mean_ms': ms(write, statistics.fmean), 'write_median_ms': ms(write, statistics.median),
                      'total_mean_ms': ms(both, statistics.fmean), 'total_median_ms': ms(both, statistics.median)}))


if __name__ == '__main__':
    main()
