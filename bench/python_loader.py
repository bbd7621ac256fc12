#!/usr/bin/python3
"""bench/python_loader.py: a PyTorch-Python CoverNet training loop (ResNet-18 backbone,
CoverNet head over a fixed trajectory set, batch 32, CPU) fed in the same run by

  (a) the nuScenes devkit's InputRepresentation inside a torch DataLoader with 2 workers;
  (b) covernet.torch (AgentDataset + RasterBatchLoader: C++ threads draw each batch into
      preallocated buffers ahead of the step).

It prints, for each loader: training samples/s, the loader wait per step, and rasters/s
of the loader alone (no training). A program that prints figures, not a test.

  PYTHONPATH=build/python /usr/bin/python3 bench/python_loader.py \
      --devkit /tmp/py-devkit/python-sdk --dataroot ../shared/data/nuscenes-mini-real

The devkit runs from its source with ../shared/tools/devkit/shims on the path
(../shared/tools/devkit/README.md). torchvision is not needed: the ResNet-18 is written
out below (torchvision's layout: BasicBlock [2, 2, 2, 2]). --no-devkit measures covernet only.
Defaults keep a run near 3 minutes on 2 cores (a ResNet-18 step on 32 rasters of
500 x 500 takes tens of seconds there; --steps N times more of them).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

HERE = Path(__file__).resolve()
SHARED = HERE.parents[2] / "shared"


# ---- model ---------------------------------------------------------------------------------


class BasicBlock(nn.Module):
    def __init__(self, cin: int, cout: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.down = None
        if stride != 1 or cin != cout:
            self.down = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + (x if self.down is None else self.down(x)))


class ResNet18(nn.Module):
    """torchvision's resnet18 without its classifier: [B, 3, H, W] -> [B, 512]."""

    def __init__(self) -> None:
        super().__init__()
        self.stem = nn.Sequential(nn.Conv2d(3, 64, 7, 2, 3, bias=False), nn.BatchNorm2d(64), nn.ReLU(inplace=True),
                                  nn.MaxPool2d(3, 2, 1))
        layers, cin = [], 64
        for cout, stride in ((64, 1), (128, 2), (256, 2), (512, 2)):
            layers += [BasicBlock(cin, cout, stride), BasicBlock(cout, cout, 1)]
            cin = cout
        self.layers = nn.Sequential(*layers)

    def forward(self, x):
        return torch.flatten(F.adaptive_avg_pool2d(self.layers(self.stem(x)), 1), 1)


class CoverNet(nn.Module):
    """The devkit's CoverNet head: backbone features + agent state -> 4096 -> K logits."""

    def __init__(self, num_modes: int, state_dim: int = 6) -> None:
        super().__init__()
        self.backbone = ResNet18()
        self.head = nn.Sequential(nn.Linear(512 + state_dim, 4096), nn.ReLU(inplace=True), nn.Linear(4096, num_modes))

    def forward(self, image, state):
        return self.head(torch.cat([self.backbone(image), state], dim=1))


# ---- the devkit pipeline -------------------------------------------------------------------


class DevkitDataset(torch.utils.data.Dataset):
    """What a devkit training script feeds CoverNet: InputRepresentation's image as float32
    CHW / 255, the helper's velocity, acceleration, heading change rate (NaN as 0, with
    validity flags as covernet's state), the agent-frame future, and the closest element
    of the set (mean point-wise L2)."""

    def __init__(self, helper, tokens, trajectory_set: np.ndarray) -> None:
        from nuscenes.prediction.input_representation.agents import AgentBoxesWithFadedHistory
        from nuscenes.prediction.input_representation.combinators import Rasterizer
        from nuscenes.prediction.input_representation.interface import InputRepresentation
        from nuscenes.prediction.input_representation.static_layers import StaticLayerRasterizer

        self.helper = helper
        self.tokens = list(tokens)
        self.set = trajectory_set.astype(np.float64)
        self.input = InputRepresentation(StaticLayerRasterizer(helper),
                                         AgentBoxesWithFadedHistory(helper, seconds_of_history=1), Rasterizer())

    def __len__(self) -> int:
        return len(self.tokens)

    def __getitem__(self, index: int):
        instance, sample = self.tokens[index].split("_")
        image = self.input.make_input_representation(instance, sample)
        values = [self.helper.get_velocity_for_agent(instance, sample),
                  self.helper.get_acceleration_for_agent(instance, sample),
                  self.helper.get_heading_change_rate_for_agent(instance, sample)]
        state = [0.0 if np.isnan(v) else v for v in values] + [0.0 if np.isnan(v) else 1.0 for v in values]
        future = self.helper.get_future_for_agent(instance, sample, 6, in_agent_frame=True)[:12]
        closest = int(np.linalg.norm(self.set - future[None], axis=-1).mean(axis=-1).argmin())
        return {"image": torch.from_numpy(image.transpose(2, 0, 1).astype(np.float32) / 255.0),
                "agent_state": torch.tensor(state, dtype=torch.float32),
                "future": torch.from_numpy(future.astype(np.float32)),
                "closest": torch.tensor(closest, dtype=torch.int64)}


# ---- measuring -----------------------------------------------------------------------------


def step(model, optimizer, batch) -> None:
    logits = model(batch["image"], batch["agent_state"])
    loss = F.cross_entropy(logits, batch["closest"])
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    optimizer.step()


def train(model, optimizer, batches, steps: int):
    """`steps` training steps fed by `batches`. The first batch is taken before the clock
    starts (worker start-up, map loading: reported apart); then each step's compute and
    the wait for the batch after it are timed. Returns (samples/s, mean wait per step in
    s, mean step compute in s, seconds to the first batch)."""
    it = iter(batches)
    t0 = time.perf_counter()
    batch = next(it)
    first = time.perf_counter() - t0
    waits, computes, samples = [], [], 0
    for _ in range(steps):
        t1 = time.perf_counter()
        step(model, optimizer, batch)
        t2 = time.perf_counter()
        samples += len(batch["closest"])
        batch = next(it)
        waits.append(time.perf_counter() - t2)
        computes.append(t2 - t1)
    del it, batch
    return samples / (sum(waits) + sum(computes)), float(np.mean(waits)), float(np.mean(computes)), first


def rasters_alone(batches, limit: int) -> float:
    """Rasters/s of a loader iterated without training, over about `limit` samples (the
    first batch, which pays worker start-up and map loading, is not counted)."""
    it = iter(batches)
    first = next(it)
    n, t0 = 0, time.perf_counter()
    for batch in it:
        n += len(batch["closest"])
        if n >= limit:
            break
    elapsed = time.perf_counter() - t0
    del it, first
    return n / elapsed if n else float("nan")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataroot", default=str(SHARED / "data" / "nuscenes-mini-real"))
    parser.add_argument("--split", default="mini_train")
    parser.add_argument("--trajectory-set", default=str(SHARED / "data" / "trajsets" / "epsilon_8.pkl"))
    parser.add_argument("--devkit", default=os.environ.get("COVERNET_DEVKIT", "/tmp/py-devkit/python-sdk"),
                        help="the devkit's python-sdk folder")
    parser.add_argument("--no-devkit", action="store_true", help="measure covernet's loader only")
    parser.add_argument("--batch-size", type=int, default=32)
    parser.add_argument("--steps", type=int, default=1, help="timed training steps per loader")
    parser.add_argument("--devkit-rasters", type=int, default=64, help="rasters timed for the devkit loader alone")
    parser.add_argument("--covernet-rasters", type=int, default=320, help="rasters timed for covernet's loader alone")
    parser.add_argument("--workers", type=int, default=2, help="DataLoader workers of the devkit pipeline")
    parser.add_argument("--threads", type=int, default=0, help="covernet's C++ raster threads (0: every core)")
    parser.add_argument("--torch-threads", type=int, default=os.cpu_count(),
                        help="intra-op threads of the training step (Debian's torch may start with 1)")
    args = parser.parse_args()
    torch.set_num_threads(max(1, args.torch_threads))

    from covernet import nuscenes, trajset
    import covernet.torch as ctorch

    torch.manual_seed(0)
    cores = os.cpu_count()
    print(f"python_loader: {args.split} of {args.dataroot}; batch {args.batch_size}, {args.steps} timed steps; "
          f"{cores} cores, torch {torch.__version__} ({torch.get_num_threads()} intra-op threads); "
          f"load average {os.getloadavg()[0]:.2f}", flush=True)
    root = nuscenes.Dataroot(args.dataroot, "v1.0-mini")
    tset = trajset.read_set(args.trajectory_set)
    dataset = ctorch.AgentDataset(root, args.split, trajectory_set=tset)
    print(f"  {len(dataset)} agents, raster {dataset.image_shape}, set of {len(tset)} elements", flush=True)
    model = CoverNet(len(tset))
    optimizer = torch.optim.SGD(model.parameters(), lr=1e-4, momentum=0.9)
    # One untimed step on a full-size batch warms the allocator and oneDNN's kernels.
    _, rows, cols = dataset.image_shape
    t0 = time.perf_counter()
    step(model, optimizer, {"image": torch.zeros(args.batch_size, 3, rows, cols),
                            "agent_state": torch.zeros(args.batch_size, 6),
                            "closest": torch.zeros(args.batch_size, dtype=torch.int64)})
    print(f"  warm-up step {time.perf_counter() - t0:.1f} s", flush=True)

    results = {}
    loader = ctorch.RasterBatchLoader(dataset, args.batch_size, shuffle=True, threads=args.threads)
    trained = train(model, optimizer, loader, args.steps)
    loader.close()
    alone = ctorch.RasterBatchLoader(dataset, args.batch_size, threads=args.threads)
    results["covernet.torch"] = (trained, rasters_alone(alone, args.covernet_rasters))
    alone.close()
    del loader, alone

    if not args.no_devkit:
        for path in (str(SHARED / "tools" / "devkit" / "shims"), args.devkit):
            if path not in sys.path:
                sys.path.insert(0, path)
        from nuscenes import NuScenes
        from nuscenes.prediction import PredictHelper

        t0 = time.perf_counter()
        helper = PredictHelper(NuScenes("v1.0-mini", dataroot=args.dataroot, verbose=False))
        devkit_ds = DevkitDataset(helper, dataset.tokens, tset)
        print(f"  devkit tables and maps loaded in {time.perf_counter() - t0:.1f} s", flush=True)

        def devkit_loader(shuffle):
            return torch.utils.data.DataLoader(devkit_ds, batch_size=args.batch_size, shuffle=shuffle,
                                               num_workers=args.workers, persistent_workers=False)

        results[f"devkit DataLoader({args.workers} workers)"] = (
            train(model, optimizer, devkit_loader(True), args.steps),
            rasters_alone(devkit_loader(False), args.devkit_rasters))

    print(f"\n{'loader':32s} {'samples/s':>10s} {'wait/step':>10s} {'step':>8s} {'1st batch':>10s} "
          f"{'rasters/s alone':>16s}")
    for name, ((sps, wait, compute, first), rps) in results.items():
        print(f"{name:32s} {sps:10.2f} {wait * 1e3:8.1f}ms {compute:7.2f}s {first:9.2f}s {rps:16.1f}")
    if len(results) == 2:
        (_, ours), (_, theirs) = results.values()
        print(f"\ncovernet / devkit rasters/s alone: {ours / theirs:.1f}x")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
