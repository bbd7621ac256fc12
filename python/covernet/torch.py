"""covernet's training inputs as PyTorch data (imported only when ``import torch`` works).

- :class:`AgentDataset`: a map-style ``torch.utils.data.Dataset`` over the agents of a
  prediction split (or of tokens) with a full future. Item ``i`` is a dict:

  - ``image``: float32 [3, H, W] in [0, 1], the raster's RGB bytes divided by 255, channels
    first: exactly what the C++ trainer feeds its models (train/loader.cpp ``rgb_to_chw``);
  - ``agent_state``: float32 [6], the models' state vector (speed, acceleration, yaw rate,
    then their validity flags; unknown values 0 with flag 0: train ``model_state``);
  - ``future``: float32 [horizon, 2], agent frame (+y ahead, +x right), metres;
  - ``closest`` (when a trajectory set is given): int64, the set element nearest the
    future by ``matching`` ("mean" point-wise L2 by default, the trainer's default; "max",
    "rms"), ties to the lowest index: model/matching.hpp ``closest_elements``;
  - ``token`` and ``index``.

  It works with ``torch.utils.data.DataLoader`` and its worker processes (the rasterizer
  and tables travel by fork, or are reloaded from the dataroot path when pickled).

- :class:`RasterBatchLoader`: an iterable of whole batches, drawn ahead of the training
  step by covernet's C++ threads (:meth:`covernet.raster.Rasterizer.render_batch_chw` /
  ``render_batch``, GIL released) straight into preallocated buffers (pinned when CUDA is
  available) that the yielded tensors share: no per-batch allocation or copy. Images come
  as float32 [B, 3, H, W] (``image="float"``, the default; the threads convert as they
  draw) or uint8 [B, H, W, 3] (``image="uint8"``: a quarter of the bytes to move, convert
  on the GPU). Values equal :class:`AgentDataset`'s items.
"""

from __future__ import annotations

import atexit
import os
import queue
import threading
import time
import weakref
from typing import Any, Dict, Iterator, List, Optional, Sequence, Union

import numpy as np

try:
    import torch
    import torch.utils.data
except ImportError as error:  # pragma: no cover - depends on the machine
    raise ImportError("covernet.torch needs PyTorch (Debian: python3-torch) for this interpreter") from error

from covernet import trajset as _trajset
from covernet.nuscenes import Dataroot
from covernet.raster import Rasterizer

__all__ = ["AgentDataset", "RasterBatchLoader", "rgb_to_chw"]

_INV = np.float32(255)


def rgb_to_chw(rgb: np.ndarray, out: Optional[np.ndarray] = None) -> np.ndarray:
    """uint8 [..., H, W, 3] -> float32 [..., 3, H, W], each byte / 255 in float32 (the C++
    trainer's rgb_to_chw, bit for bit)."""
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim < 3 or rgb.shape[-1] != 3:
        raise ValueError(f"rgb: expected uint8 [..., H, W, 3], got {rgb.dtype} {rgb.shape}")
    chw = np.moveaxis(rgb, -1, -3)
    return np.divide(chw, _INV, out=out, dtype=np.float32)


class AgentDataset(torch.utils.data.Dataset):
    """``AgentDataset(dataroot, split_or_tokens, *, version="v1.0-mini", horizon=12,
    trajectory_set=None, matching="mean", **raster_options)``.

    ``dataroot``: a :class:`covernet.nuscenes.Dataroot` or its path (then loaded with
    ``version``). ``split_or_tokens``: a split name (``"mini_train"``, ...) or
    ``"<instance>_<sample>"`` tokens; agents with fewer than ``horizon`` future points are
    left out (``skipped_short`` counts them), as the trainer leaves them out.
    ``trajectory_set``: a fixed set float32 [K, horizon, 2] (an array or a .npy/.pkl path),
    or a :class:`covernet.trajset.DynamicSet` / :class:`~covernet.trajset.SpeedConditionedSet`
    (the element then indexes the set expanded at the agent's ``agent_state[0]`` speed).
    ``raster_options``: :class:`covernet.raster.Rasterizer`'s keywords (``resolution_m``,
    ``meters_ahead``, ..., ``fade``, ``devkit_parity``); the defaults are the trainer's.

    Attributes: ``tokens`` (N), ``futures`` float32 [N, horizon, 2], ``states`` float32
    [N, 6], ``closest`` int64 [N] or None, ``rasterizer``, ``skipped_short``.
    """

    def __init__(self, dataroot: Union[Dataroot, str, "os.PathLike[str]"], split_or_tokens: Union[str, Sequence[str]],
                 *, version: str = "v1.0-mini", horizon: int = 12, trajectory_set: Any = None,
                 matching: str = "mean", **raster_options: Any) -> None:
        if not isinstance(dataroot, Dataroot):
            dataroot = Dataroot(os.fspath(dataroot), version)
        if horizon < 1:
            raise ValueError(f"horizon = {horizon}: must be >= 1")
        self._root = (dataroot.dataroot, dataroot.version)
        self._raster_options = dict(raster_options)
        self.horizon = int(horizon)
        self.matching = str(matching)
        self.split = split_or_tokens if isinstance(split_or_tokens, str) else None
        tokens = dataroot.split(split_or_tokens) if isinstance(split_or_tokens, str) else [str(t) for t in split_or_tokens]
        samples = dataroot.agent_samples(tokens)
        kept = [s for s in samples if len(s.future_agent) >= self.horizon]
        self.skipped_short = len(samples) - len(kept)
        self.tokens: List[str] = [s.token for s in kept]
        self.futures = np.zeros((len(kept), self.horizon, 2), dtype=np.float32)
        self.states = np.zeros((len(kept), 6), dtype=np.float32)
        for i, s in enumerate(kept):
            self.futures[i] = s.future_agent[: self.horizon]  # float64 -> float32, as the C++ loader casts
            self.states[i] = s.model_kinematics()
        self.closest = self._match(trajectory_set)
        self._dataroot: Optional[Dataroot] = dataroot
        self._rasterizer: Optional[Rasterizer] = Rasterizer(dataroot, **self._raster_options)

    def _match(self, trajectory_set: Any) -> Optional[np.ndarray]:
        if trajectory_set is None:
            return None
        if len(self.tokens) == 0:
            return np.zeros(0, dtype=np.int64)
        if isinstance(trajectory_set, (_trajset.DynamicSet, _trajset.SpeedConditionedSet)):
            found = trajectory_set.coverage(self.futures, self.states[:, 0].copy(), [1.0], self.matching)
            return np.asarray(found.element, dtype=np.int64)
        if isinstance(trajectory_set, (str, os.PathLike)):
            trajectory_set = _trajset.read_set(trajectory_set)
        found = _trajset.coverage(np.asarray(trajectory_set, dtype=np.float32), self.futures, [1.0], self.matching)
        return np.asarray(found.element, dtype=np.int64)

    # Pickling (DataLoader workers under "spawn"): the tables and maps are reloaded from
    # the dataroot's path in the worker.
    def __getstate__(self) -> Dict[str, Any]:
        state = self.__dict__.copy()
        state["_dataroot"] = None
        state["_rasterizer"] = None
        return state

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__dict__.update(state)

    @property
    def rasterizer(self) -> Rasterizer:
        if self._rasterizer is None:
            self._dataroot = Dataroot(*self._root)
            self._rasterizer = Rasterizer(self._dataroot, **self._raster_options)
        return self._rasterizer

    @property
    def image_shape(self) -> tuple:
        """(3, H, W)."""
        rows, cols, _ = self.rasterizer.shape
        return (3, rows, cols)

    def __len__(self) -> int:
        return len(self.tokens)

    def __getitem__(self, index: int) -> Dict[str, Any]:
        if index < 0:
            index += len(self.tokens)
        if not 0 <= index < len(self.tokens):
            raise IndexError(f"index {index} out of range for {len(self.tokens)} agents")
        image = rgb_to_chw(self.rasterizer.render(self.tokens[index]))
        item: Dict[str, Any] = {
            "image": torch.from_numpy(image),
            "agent_state": torch.from_numpy(self.states[index].copy()),
            "future": torch.from_numpy(self.futures[index].copy()),
            "token": self.tokens[index],
            "index": index,
        }
        if self.closest is not None:
            item["closest"] = torch.tensor(int(self.closest[index]), dtype=torch.int64)
        return item


class _Slot:
    """One batch's preallocated tensors and the numpy views C++ writes into."""

    def __init__(self, batch_size: int, rows: int, cols: int, horizon: int, float_image: bool, pin: bool) -> None:
        def empty(shape, dtype):
            return torch.empty(shape, dtype=dtype, pin_memory=pin)

        # The numpy views share the (pinned) tensors' memory: C++ writes, torch reads.
        self.rgb = None if float_image else empty((batch_size, rows, cols, 3), torch.uint8)
        self.rgb_np = None if float_image else self.rgb.numpy()
        self.image = empty((batch_size, 3, rows, cols), torch.float32) if float_image else None
        self.image_np = self.image.numpy() if float_image else None
        self.state = empty((batch_size, 6), torch.float32)
        self.future = empty((batch_size, horizon, 2), torch.float32)
        self.closest = empty((batch_size,), torch.int64)


class RasterBatchLoader:
    """``RasterBatchLoader(dataset, batch_size=32, *, shuffle=False, seed=0, drop_last=False,
    threads=0, prefetch=2, image="float", pin_memory=None)``: batches of an
    :class:`AgentDataset`, drawn ahead of the consumer on a background thread that calls
    the C++ batch rasterizer (``threads`` C++ threads, 0: every core).

    Each batch is a dict: ``image`` float32 [B, 3, H, W] (or uint8 [B, H, W, 3] with
    ``image="uint8"``), ``agent_state`` [B, 6], ``future`` [B, horizon, 2], ``closest`` [B]
    int64 (with a trajectory set), ``tokens``, ``indices`` int64 [B]. Its tensors are views
    of one of ``prefetch + 2`` preallocated buffer sets (pinned when ``pin_memory``, by
    default when CUDA is available, so ``.to("cuda", non_blocking=True)`` is a DMA): they
    stay valid until the consumer has taken two more batches; ``.clone()`` what must live
    longer. ``shuffle``: a permutation per epoch from ``numpy.random.default_rng([seed,
    epoch])`` (epoch = how many iterations began before). ``stats``: batches, samples,
    ``wait_s`` (time the consumer blocked for a batch not yet drawn), ``render_s`` (time
    spent drawing and converting). Starting a new iteration, or ``close()``, ends the
    previous one.
    """

    def __init__(self, dataset: AgentDataset, batch_size: int = 32, *, shuffle: bool = False, seed: int = 0,
                 drop_last: bool = False, threads: int = 0, prefetch: int = 2, image: str = "float",
                 pin_memory: Optional[bool] = None) -> None:
        if not isinstance(dataset, AgentDataset):
            raise TypeError(f"dataset: expected a covernet.torch.AgentDataset, got {type(dataset).__name__}")
        if batch_size < 1:
            raise ValueError(f"batch_size = {batch_size}: must be >= 1")
        if prefetch < 1:
            raise ValueError(f"prefetch = {prefetch}: must be >= 1")
        if threads < 0:
            raise ValueError(f"threads = {threads}: must be >= 0 (0: every core)")
        if image not in ("float", "uint8"):
            raise ValueError(f"image = {image!r}: must be 'float' or 'uint8'")
        self.dataset = dataset
        self.batch_size = int(batch_size)
        self.shuffle = bool(shuffle)
        self.seed = int(seed)
        self.drop_last = bool(drop_last)
        self.threads = int(threads)
        self.prefetch = int(prefetch)
        self.image = image
        self.pin_memory = torch.cuda.is_available() if pin_memory is None else bool(pin_memory)
        self.epoch = 0
        self.stats = {"batches": 0, "samples": 0, "wait_s": 0.0, "render_s": 0.0}
        _, rows, cols = dataset.image_shape
        self._slots = [_Slot(self.batch_size, rows, cols, dataset.horizon, image == "float", self.pin_memory)
                       for _ in range(self.prefetch + 2)]
        self._active: Optional[_Epoch] = None

    def __len__(self) -> int:
        n = len(self.dataset)
        return n // self.batch_size if self.drop_last else -(-n // self.batch_size)

    def batches(self, epoch: int) -> List[np.ndarray]:
        """The sample indices of each batch of ``epoch``."""
        n = len(self.dataset)
        order = np.random.default_rng([self.seed, epoch]).permutation(n) if self.shuffle else np.arange(n)
        return [order[i:i + self.batch_size] for i in range(0, len(self) * self.batch_size, self.batch_size)]

    def __iter__(self) -> Iterator[Dict[str, Any]]:
        if self._active is not None:
            self._active.close()
        self._active = _Epoch(self, self.batches(self.epoch))
        self.epoch += 1
        return self._active

    def close(self) -> None:
        """Ends the current iteration (its background thread stops; its batches' buffers
        are then reused by the next iteration)."""
        if self._active is not None:
            self._active.close()
            self._active = None


# Iterations whose background thread may still run. At interpreter exit a daemon thread
# that is inside the C++ rasterizer (GIL released) is ended by the interpreter when it
# takes the GIL back, which unwinds C++ frames that cannot be unwound and aborts the
# process ("terminate called without an active exception"): so every live iteration is
# stopped and joined first, by the atexit hook below (atexit runs before daemon threads
# are ended).
_live_epochs: "weakref.WeakSet[_Epoch]" = weakref.WeakSet()


@atexit.register
def _close_live_epochs() -> None:
    for epoch in list(_live_epochs):
        epoch.close()


class _Epoch:
    def __init__(self, loader: RasterBatchLoader, jobs: List[np.ndarray]) -> None:
        self.loader = loader
        self.jobs = jobs
        self.free: "queue.Queue[_Slot]" = queue.Queue()
        for slot in loader._slots:
            self.free.put(slot)
        self.ready: "queue.Queue[Any]" = queue.Queue()
        self.held: List[_Slot] = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._produce, name="covernet-raster-loader", daemon=True)
        _live_epochs.add(self)
        self.thread.start()

    def _produce(self) -> None:
        loader, ds = self.loader, self.loader.dataset
        rasterizer = ds.rasterizer
        try:
            for indices in self.jobs:
                slot = self._take_free()
                if slot is None:
                    return
                t0 = time.perf_counter()
                n = len(indices)
                tokens = [ds.tokens[i] for i in indices]
                if slot.image is not None:
                    # Drawn and converted (channels first, / 255 in float32: the trainer's
                    # rgb_to_chw) by the C++ threads straight into the slot's buffer.
                    rasterizer.render_batch_chw(tokens, threads=loader.threads, out=slot.image_np[:n])
                else:
                    rasterizer.render_batch(tokens, threads=loader.threads, out=slot.rgb_np[:n])
                slot.state.numpy()[:n] = ds.states[indices]
                slot.future.numpy()[:n] = ds.futures[indices]
                if ds.closest is not None:
                    slot.closest.numpy()[:n] = ds.closest[indices]
                loader.stats["render_s"] += time.perf_counter() - t0
                self.ready.put((slot, indices, tokens))
        except BaseException as error:  # handed to the consumer
            self.ready.put(error)
            return
        self.ready.put(None)

    def _take_free(self) -> Optional[_Slot]:
        while not self.stop.is_set():
            try:
                return self.free.get(timeout=0.1)
            except queue.Empty:
                continue
        return None

    def __iter__(self) -> "_Epoch":
        return self

    def __next__(self) -> Dict[str, Any]:
        if self.stop.is_set():
            raise StopIteration
        # The batch taken two before this one is done with: its buffers go back.
        if len(self.held) >= 2:
            self.free.put(self.held.pop(0))
        t0 = time.perf_counter()
        got = self.ready.get()
        self.loader.stats["wait_s"] += time.perf_counter() - t0
        if got is None:
            self.close()
            raise StopIteration
        if isinstance(got, BaseException):
            self.close()
            raise got
        slot, indices, tokens = got
        self.held.append(slot)
        n = len(indices)
        self.loader.stats["batches"] += 1
        self.loader.stats["samples"] += n
        batch: Dict[str, Any] = {
            "image": slot.image[:n] if slot.image is not None else slot.rgb[:n],
            "agent_state": slot.state[:n],
            "future": slot.future[:n],
            "tokens": tokens,
            "indices": torch.from_numpy(np.asarray(indices, dtype=np.int64)),
        }
        if self.loader.dataset.closest is not None:
            batch["closest"] = slot.closest[:n]
        return batch

    def close(self) -> None:
        self.stop.set()
        if self.thread.is_alive() and threading.current_thread() is not self.thread:
            self.thread.join()
