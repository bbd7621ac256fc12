#!/usr/bin/python3
"""examples/python/train_covernet.py: train a CoverNet head from Python and score it.

1. a world: `covernet synth` writes the built-in synthetic world as a nuScenes dataroot
   (docs/synth.md; its splits are "train" and "val"), or --dataroot names one (e.g. the
   real v1.0-mini, --version v1.0-mini --train-split mini_train --val-split mini_val);
2. a fixed trajectory set: covernet.trajset.fixed_cover of the training agents' futures at
   --epsilon metres (or --trajectory-set FILE, e.g. the published epsilon_4.pkl);
3. training inputs from covernet.torch: AgentDataset (raster, agent state, closest set
   element) and RasterBatchLoader (batches drawn ahead by C++ threads);
4. CoverNet: a backbone (a small CNN by default; --backbone resnet18 / resnet50 from
   torchvision) and the paper's head (features + state -> hidden -> one logit per set
   element), cross-entropy on the closest element (the paper's loss), Adam, CPU or CUDA;
5. the held-out split's predictions (the --top most probable elements, agent frame turned
   into the global frame) scored by covernet.metrics.evaluate, the numbers `covernet
   evaluate` reports, next to the constant-velocity baseline of covernet.physics.

The defaults run in a couple of minutes on 2 CPU cores (a 4-scene world, 0.5 m pixels,
a small CNN, 2 epochs). A real run: --scenes 40 --resolution-m 0.1 --backbone resnet50
--epochs 20 --batch-size 32 (and a GPU). The last stdout line is a JSON summary.

  PYTHONPATH=build/python /usr/bin/python3 examples/python/train_covernet.py --covernet build/covernet
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

import covernet
import covernet.torch as ctorch
from covernet import metrics, nuscenes, physics, trajset

HERE = Path(__file__).resolve()


# ---- model ------------------------------------------------------------------------------


class SmallBackbone(nn.Module):
    """Four strided conv blocks and a global average: [B, 3, H, W] -> [B, width * 4]."""

    def __init__(self, width: int = 16) -> None:
        super().__init__()
        layers: List[nn.Module] = []
        channels = 3
        for out in (width, width * 2, width * 4, width * 4):
            layers += [nn.Conv2d(channels, out, 3, stride=2, padding=1, bias=False), nn.BatchNorm2d(out),
                       nn.ReLU(inplace=True)]
            channels = out
        self.layers = nn.Sequential(*layers)
        self.features = channels

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return torch.flatten(F.adaptive_avg_pool2d(self.layers(image), 1), 1)


class TorchvisionBackbone(nn.Module):
    """torchvision's ResNet without its classifier (random weights: nothing is downloaded)."""

    def __init__(self, name: str) -> None:
        super().__init__()
        import torchvision

        net = getattr(torchvision.models, name)(weights=None)
        self.features = net.fc.in_features
        net.fc = nn.Identity()
        self.net = net

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.net(image)


class CoverNet(nn.Module):
    """The paper's head over a backbone: [features, agent state (6)] -> hidden -> K logits."""

    def __init__(self, backbone: nn.Module, num_modes: int, hidden: int, state_dim: int = 6) -> None:
        super().__init__()
        self.backbone = backbone
        self.head = nn.Sequential(nn.Linear(backbone.features + state_dim, hidden), nn.ReLU(inplace=True),
                                  nn.Linear(hidden, num_modes))

    def forward(self, image: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        return self.head(torch.cat([self.backbone(image), state], dim=1))


def make_model(args: argparse.Namespace, num_modes: int) -> CoverNet:
    backbone = SmallBackbone(args.width) if args.backbone == "small" else TorchvisionBackbone(args.backbone)
    return CoverNet(backbone, num_modes, args.hidden)


# ---- data -------------------------------------------------------------------------------


def find_cli(given: Optional[str]) -> str:
    """The covernet binary: --covernet, $COVERNET_CLI, `covernet` on PATH, or build/covernet."""
    for candidate in (given, os.environ.get("COVERNET_CLI"), shutil.which("covernet"),
                      str(HERE.parents[2] / "build" / "covernet")):
        if candidate and Path(candidate).is_file():
            return candidate
    raise SystemExit("train_covernet: no covernet binary to write the synthetic world (build it, pass "
                     "--covernet PATH, or give --dataroot)")


def make_world(args: argparse.Namespace, work: Path) -> Path:
    root = work / "synth"
    command = [find_cli(args.covernet), "synth", "--out", str(root), "--scenes", str(args.scenes), "--seed",
               str(args.seed), "--seconds", str(args.seconds), "--maps", str(args.maps), "--quiet"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"train_covernet: {' '.join(command)} failed: {done.stderr.strip()}")
    return root


def agent_to_global(points: np.ndarray, translation: np.ndarray, yaw_rad: np.ndarray) -> np.ndarray:
    """Agent-frame points [N, M, T, 2] (+y ahead, +x right) -> global [N, M, T, 2]: rotation by
    yaw - pi/2 about the agent's position (the devkit's convert_local_coords_to_global)."""
    angle = yaw_rad - math.pi / 2
    c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
    x, y = points[..., 0], points[..., 1]
    return np.stack([c * x - s * y + translation[:, None, None, 0], s * x + c * y + translation[:, None, None, 1]],
                    axis=-1)


def records(tokens: List[str], modes: np.ndarray, probabilities: np.ndarray) -> List[Dict[str, Any]]:
    """Submission records (covernet.metrics.evaluate takes them as they are)."""
    out = []
    for token, m, p in zip(tokens, modes, probabilities):
        instance, sample = token.split("_")
        out.append({"instance": instance, "sample": sample, "prediction": m, "probabilities": p})
    return out


# ---- training and prediction ---------------------------------------------------------------


def train(model: CoverNet, loader: ctorch.RasterBatchLoader, args: argparse.Namespace,
          device: torch.device) -> Dict[str, float]:
    optimizer = torch.optim.Adam(model.parameters(), lr=args.lr)
    model.train()
    steps, start, last_loss = 0, time.perf_counter(), float("nan")
    for epoch in range(args.epochs):
        losses = []
        for batch in loader:  # epoch e: the permutation of default_rng([seed, e])
            image = batch["image"].to(device, non_blocking=True)
            state = batch["agent_state"].to(device, non_blocking=True)
            target = batch["closest"].to(device, non_blocking=True)
            loss = F.cross_entropy(model(image, state), target)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            losses.append(float(loss))
            steps += 1
            if args.steps and steps >= args.steps:
                break
        last_loss = float(np.mean(losses)) if losses else float("nan")
        if not args.quiet:
            print(f"epoch {epoch + 1}/{args.epochs}: {len(losses)} steps, mean loss {last_loss:.4f}, "
                  f"{time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
        if args.steps and steps >= args.steps:
            break
    return {"steps": steps, "final_loss": last_loss, "seconds": time.perf_counter() - start}


@torch.no_grad()
def predict(model: CoverNet, loader: ctorch.RasterBatchLoader, trajectory_set: np.ndarray, top: int,
            device: torch.device):
    """(tokens, agent-frame modes [N, top, T, 2] float64, probabilities [N, top])."""
    model.eval()
    tokens: List[str] = []
    modes, probabilities = [], []
    for batch in loader:
        logits = model(batch["image"].to(device), batch["agent_state"].to(device))
        p, index = torch.softmax(logits, dim=1).topk(top, dim=1)
        tokens += list(batch["tokens"])
        modes.append(trajectory_set[index.cpu().numpy()].astype(np.float64))
        probabilities.append(p.cpu().double().numpy())
    return tokens, np.concatenate(modes), np.concatenate(probabilities)


def summary_of(result: Dict[str, Any]) -> Dict[str, float]:
    devkit, paper = result["devkit"], result["paper"]
    out = {f"minADE_{k}": paper[f"minADE_{k}"] for k in (1, 5, 10)}
    out.update({f"minFDE_{k}": v for k, v in zip((1, 5, 10), devkit["MinFDEK"]["RowMean"])})
    miss = next(key for key in devkit if key.startswith("MissRateTopK"))
    out.update({f"MissRate_{k}": v for k, v in zip((1, 5, 10), devkit[miss]["RowMean"])})
    if "OffRoadRate" in devkit:
        out["OffRoadRate"] = devkit["OffRoadRate"]["RowMean"][0]
    return out


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    world = parser.add_argument_group("world")
    world.add_argument("--dataroot", help="an existing dataroot instead of a synthetic world")
    world.add_argument("--version", default=None, help="its table folder (default v1.0-synth, or v1.0-mini with "
                       "--dataroot)")
    world.add_argument("--train-split", default=None, help="default train (synth) / mini_train (--dataroot)")
    world.add_argument("--val-split", default=None, help="default val (synth) / mini_val (--dataroot)")
    world.add_argument("--scenes", type=int, default=4, help="synthetic scenes (1 in 5 is held out)")
    world.add_argument("--seconds", type=float, default=20, help="seconds per synthetic scene")
    world.add_argument("--maps", type=int, default=4, help="synthetic maps")
    world.add_argument("--covernet", help="the covernet binary (writes the synthetic world)")
    world.add_argument("--work-dir", help="where the synthetic world goes (default: a temporary folder)")
    model_args = parser.add_argument_group("trajectory set and model")
    model_args.add_argument("--trajectory-set", help="a fixed set .npy / .pkl [K, 12, 2] instead of a cover")
    model_args.add_argument("--epsilon", type=float, default=4.0, help="the cover's tolerance, metres")
    model_args.add_argument("--backbone", default="small", choices=("small", "resnet18", "resnet50"))
    model_args.add_argument("--width", type=int, default=16, help="the small backbone's first channels")
    model_args.add_argument("--hidden", type=int, default=256, help="the head's hidden units (paper: 4096)")
    model_args.add_argument("--resolution-m", type=float, default=0.5, help="raster metres per pixel (paper 0.1)")
    model_args.add_argument("--history-s", type=float, default=1.0, help="raster history, seconds")
    run = parser.add_argument_group("training")
    run.add_argument("--epochs", type=int, default=4)
    run.add_argument("--steps", type=int, default=0, help="stop after this many steps in all (0: no limit)")
    run.add_argument("--batch-size", type=int, default=16)
    run.add_argument("--lr", type=float, default=1e-3)
    run.add_argument("--top", type=int, default=10, help="modes submitted per agent (<= 25)")
    run.add_argument("--max-val", type=int, default=0, help="score only the first N held-out agents (0: all)")
    run.add_argument("--seed", type=int, default=0, help="world, initial weights and batch order")
    run.add_argument("--device", default="cpu", help="cpu | cuda | cuda:N")
    run.add_argument("--threads", type=int, default=0, help="C++ raster and metric threads (0: every core)")
    run.add_argument("--torch-threads", type=int, default=0,
                     help="torch intra-op threads (0: every core but one, which draws the next batches)")
    run.add_argument("--no-off-road", action="store_true", help="skip OffRoadRate")
    run.add_argument("--out", help="write the metrics JSON here")
    run.add_argument("--quiet", action="store_true", help="no progress on stderr")
    args = parser.parse_args(argv)
    if not 1 <= args.top <= 25:
        parser.error("--top must be in [1, 25] (the submission's limit)")

    start = time.perf_counter()
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.torch_threads or max(1, (os.cpu_count() or 1) - 1))
    device = torch.device(args.device)
    with tempfile.TemporaryDirectory(prefix="covernet-example-") as temporary:
        if args.dataroot:
            root, version = Path(args.dataroot), args.version or "v1.0-mini"
            train_split, val_split = args.train_split or "mini_train", args.val_split or "mini_val"
        else:
            work = Path(args.work_dir) if args.work_dir else Path(temporary)
            root, version = make_world(args, work), args.version or "v1.0-synth"
            train_split, val_split = args.train_split or "train", args.val_split or "val"
        dataroot = nuscenes.Dataroot(root, version)

        # The trajectory set: a cover of the training futures (or a given file).
        if args.trajectory_set:
            trajectory_set = trajset.read_set(args.trajectory_set)
        else:
            futures = dataroot.futures(train_split).futures
            trajectory_set = futures[trajset.fixed_cover(futures, args.epsilon)]
        if len(trajectory_set) < args.top:
            args.top = len(trajectory_set)

        raster = {"resolution_m": args.resolution_m, "history_s": args.history_s}
        train_set = ctorch.AgentDataset(dataroot, train_split, trajectory_set=trajectory_set, **raster)
        val_tokens = dataroot.split(val_split)
        if args.max_val:
            val_tokens = val_tokens[: args.max_val]
        val_set = ctorch.AgentDataset(dataroot, val_tokens, trajectory_set=trajectory_set, **raster)
        pin = device.type == "cuda"
        train_loader = ctorch.RasterBatchLoader(train_set, args.batch_size, shuffle=True, seed=args.seed,
                                                drop_last=len(train_set) >= args.batch_size, threads=args.threads,
                                                pin_memory=pin)
        val_loader = ctorch.RasterBatchLoader(val_set, args.batch_size, threads=args.threads, pin_memory=pin)
        if not args.quiet:
            print(f"train_covernet: {root} ({version}): {len(train_set)} {train_split} agents, {len(val_set)} "
                  f"{val_split} agents; set of {len(trajectory_set)} trajectories; rasters {train_set.image_shape}",
                  file=sys.stderr, flush=True)

        model = make_model(args, len(trajectory_set)).to(device)
        fit = train(model, train_loader, args, device)

        # Held-out predictions, in the global frame, scored as `covernet evaluate` scores them.
        tokens, local, probabilities = predict(model, val_loader, trajectory_set, args.top, device)
        samples = dataroot.agent_samples(tokens)
        translation = np.array([s.translation[:2] for s in samples])
        yaw = np.array([s.yaw_rad for s in samples])
        modes = agent_to_global(local, translation, yaw)
        off_road = not args.no_off_road
        scored = metrics.evaluate(records(tokens, modes, probabilities), dataroot, off_road=off_road,
                                  threads=args.threads)
        baseline_paths = physics.predict(dataroot, tokens, "constant_velocity_heading")
        baseline = metrics.evaluate(records(tokens, baseline_paths[:, None], np.ones((len(tokens), 1))), dataroot,
                                    off_road=off_road, threads=args.threads)
        train_loader.close()
        val_loader.close()

    table = {"covernet": summary_of(scored), "constant_velocity_heading": summary_of(baseline)}
    if not args.quiet:
        names = list(table["covernet"])
        print(f"{'':28}" + "".join(f"{n:>13}" for n in names))
        for model_name, values in table.items():
            print(f"{model_name:28}" + "".join(f"{values.get(n, float('nan')):13.3f}" for n in names))
    result = {"command": "train_covernet", "dataroot": str(root), "version": version, "train_split": train_split,
              "val_split": val_split, "train_agents": len(train_set), "val_agents": len(tokens),
              "set_size": int(len(trajectory_set)), "image_shape": list(train_set.image_shape), **fit,
              "metrics": {"covernet": scored, "constant_velocity_heading": baseline},
              "covernet_version": covernet.__version__, "total_seconds": time.perf_counter() - start}
    if args.out:
        Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
