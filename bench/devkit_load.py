#!/usr/bin/env python3
"""The devkit's table load for bench/nuscenes_bench.cpp, timed in its own process so
that the peak RSS is the devkit's alone: NuScenes(version, dataroot, verbose=False),
which reads every table, builds its token maps and reverse indexes.

Run with PYTHONPATH=<devkit>/python-sdk:../shared/tools/devkit/shims (see
../shared/tools/devkit/README.md).

usage: devkit_load.py DATAROOT VERSION
  ->  one line "wall_s cpu_s peak_mib import_peak_mib annotations" (import_peak_mib: the
      peak before the load, i.e. the interpreter and the devkit's imports)
"""
import resource
import sys
import time

dataroot, version = sys.argv[1], sys.argv[2]
# The import (numpy, cv2, matplotlib, ...) is not part of the load: timed from here.
from nuscenes.nuscenes import NuScenes  # noqa: E402

import_peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB

start_wall, start_cpu = time.perf_counter(), time.process_time()
nusc = NuScenes(version=version, dataroot=dataroot, verbose=False)
wall, cpu = time.perf_counter() - start_wall, time.process_time() - start_cpu
peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB
print(f"{wall:.3f} {cpu:.3f} {peak_mib:.1f} {import_peak_mib:.1f} {len(nusc.sample_annotation)}")
