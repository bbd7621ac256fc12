#!/usr/bin/env python3
"""The training step of bench/train_bench.cpp in PyTorch-Python (Debian python3-torch,
python3-torchvision 1.13 / 0.14), for comparison in the same run: torchvision's ResNet
(no weights) up to global pooling, the agent state concatenated, FC 4096, ReLU, FC to
MTP's M * (2T + 1) outputs; loss CE + smooth L1 of mode 0; SGD momentum 0.9, wd 5e-4.

usage: train_step.py BACKBONE SIZE BATCH STEPS THREADS  ->  one JSON line
"""
import json
import sys
import time

import torch

from trunk_model import TrunkModel

backbone_name, size, batch, steps, threads = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
torch.set_num_threads(threads)
torch.manual_seed(0)
modes, horizon = 3, 12
model = TrunkModel(backbone_name, modes * (2 * horizon + 1))  # MTP
model.train()
optimizer = torch.optim.SGD(model.parameters(), lr=1e-4, momentum=0.9, weight_decay=5e-4)
images = torch.rand(batch, 3, size, size)
state = torch.rand(batch, 6)
future = torch.rand(batch, horizon, 2)


def step():
    optimizer.zero_grad()
    out = model(images, state)
    coords = out[:, : modes * horizon * 2].reshape(batch, modes, horizon, 2)
    logits = out[:, modes * horizon * 2:]
    loss = torch.nn.functional.cross_entropy(logits, torch.zeros(batch, dtype=torch.long)) + \
        torch.nn.functional.smooth_l1_loss(coords[:, 0], future)
    loss.backward()
    optimizer.step()


step()  # warm-up
times = []
for _ in range(steps):
    t0 = time.perf_counter()
    step()
    times.append(time.perf_counter() - t0)
times.sort()
print(json.dumps({"backbone": backbone_name, "size": size, "batch": batch, "steps": steps,
                  "median_step_s": times[len(times) // 2], "torch": torch.__version__}))
