#!/usr/bin/env python3
"""The inference of bench/inference_bench.cpp in PyTorch-Python (Debian python3-torch,
python3-torchvision 1.13 / 0.14), for comparison in the same run: CoverNet over K set
elements in eval mode without gradients, then what a caller does with its logits (softmax,
the 25 most probable elements looked up in the set, as the agent-frame modes).

With DEVKIT (the devkit's python-sdk folder), the model is the devkit's own class,
nuscenes.prediction.models.covernet.CoverNet(ResNetBackbone(BACKBONE), K); its state
vector has 3 columns. Without it, the same layers from torchvision: the ResNet up to
global pooling, the state (6 columns, as covernet's) concatenated, FC 4096, ReLU, FC K.

usage: inference_step.py BACKBONE SIZE K BATCH REPEATS THREADS [DEVKIT]  ->  one JSON line
"""
import json
import sys
import time

import torch

from trunk_model import TrunkModel

backbone_name, size, k, batch, repeats, threads = (sys.argv[1], int(sys.argv[2]), int(sys.argv[3]),
                                                   int(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6]))
devkit = sys.argv[7] if len(sys.argv) > 7 else None
torch.set_num_threads(threads)
torch.manual_seed(0)

if devkit:
    sys.path.insert(0, devkit)
    from nuscenes.prediction.models.backbone import ResNetBackbone
    from nuscenes.prediction.models.covernet import CoverNet

    model = CoverNet(ResNetBackbone(backbone_name), k, input_shape=(3, size, size))
    state_columns, which = 3, "devkit CoverNet"
else:
    model = TrunkModel(backbone_name, k)
    state_columns, which = 6, "torchvision CoverNet"

model.eval()
trajectories = torch.rand(k, 12, 2)
images = torch.zeros(batch, 3, size, size)
state = torch.zeros(batch, state_columns)


def infer():
    with torch.no_grad():
        probabilities = torch.softmax(model(images, state), dim=1)
        top = torch.topk(probabilities, 25, dim=1)
        return trajectories[top.indices], top.values / top.values.sum(dim=1, keepdim=True)


infer()  # warm-up
times = []
for _ in range(repeats):
    t0 = time.perf_counter()
    infer()
    times.append(time.perf_counter() - t0)
times.sort()
print(json.dumps({"seconds": times[len(times) // 2], "model": which}))
