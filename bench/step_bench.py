#!/usr/bin/env python3
"""The training step of bench/step_bench.cpp in PyTorch-Python, on the same device in the
same run: torchvision's ResNet (no weights) up to global pooling, the agent state (6 values)
concatenated, FC 4096, ReLU, FC to |K| logits (CoverNet, paper section 3, without the
devkit's ReLU on the logits); the loss is the cross-entropy to the set element closest to
the ground truth by mean point-wise L2 (covernet's default matching); SGD momentum 0.9,
lr 1e-4, weight decay 5e-4; autocast over the forward pass and the loss as
torch.autocast(device_type, dtype) does; fp16 with torch's GradScaler.

usage: step_bench.py --device D --backbone B --size PX --batch N --precision P --set S.npy
                     --steps N --warmup N [--channels-last]   ->  one JSON line, last
"""
import argparse
import contextlib
import json
import statistics
import time

import numpy as np
import torch

from trunk_model import TrunkModel

p = argparse.ArgumentParser()
p.add_argument("--device", default="cpu")
p.add_argument("--backbone", default="resnet50")
p.add_argument("--size", type=int, default=500)
p.add_argument("--batch", type=int, default=64)
p.add_argument("--precision", choices=["none", "bf16", "fp16"], default="bf16")
p.add_argument("--set", required=True)
p.add_argument("--steps", type=int, default=20)
p.add_argument("--warmup", type=int, default=5)
p.add_argument("--channels-last", action="store_true")
a = p.parse_args()

device = torch.device(a.device)
torch.manual_seed(0)
trajectory_set = torch.from_numpy(np.load(a.set)).float().to(device)  # [K, 12, 2]
k = trajectory_set.shape[0]
model = TrunkModel(a.backbone, k).to(device)  # CoverNet: |K| logits
images = torch.rand(a.batch, 3, a.size, a.size, device=device)
if a.channels_last:
    model = model.to(memory_format=torch.channels_last)
    images = images.contiguous(memory_format=torch.channels_last)
model.train()
optimizer = torch.optim.SGD(model.parameters(), lr=1e-4, momentum=0.9, weight_decay=5e-4)
state = torch.cat([torch.rand(a.batch, 3), torch.ones(a.batch, 3)], 1).to(device)
future = (torch.rand(a.batch, 12, 2) * 20.0).to(device)
dtype = {"bf16": torch.bfloat16, "fp16": torch.float16}.get(a.precision)
scaler = torch.cuda.amp.GradScaler() if a.precision == "fp16" else None


def step():
    optimizer.zero_grad()
    with torch.autocast(device.type, dtype=dtype) if dtype is not None else contextlib.nullcontext():
        logits = model(images, state)
        probabilities = torch.softmax(logits, 1)  # as covernet's forward returns them
        distance = (trajectory_set.unsqueeze(0) - future.unsqueeze(1)).norm(dim=3).mean(dim=2)  # [B, K]
        target = distance.argmin(dim=1)
        loss = torch.nn.functional.cross_entropy(logits, target)
    del probabilities
    loss = loss.float()
    if scaler is not None:
        scaler.scale(loss).backward()
        scaler.step(optimizer)
        scaler.update()
    else:
        loss.backward()
        optimizer.step()
    if device.type == "cuda":
        torch.cuda.synchronize()


for _ in range(a.warmup):
    step()
times = []
for _ in range(a.steps):
    t0 = time.perf_counter()
    step()
    times.append(time.perf_counter() - t0)
median = statistics.median(times)
print(json.dumps({"median_step_s": median, "samples_per_s": a.batch / median, "device": str(device),
                  "torch": torch.__version__}))
