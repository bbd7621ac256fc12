"""covernet.torch (skipped without torch): the Dataset's items against the rasterizer, the
agent samples and a brute-force matching; DataLoader with 0 and 2 workers; the C++-fed
batch loader against the Dataset, its buffers and its order."""

import pickle

import numpy as np
import pytest

torch = pytest.importorskip("torch")
ctorch = pytest.importorskip("covernet.torch")

from covernet.raster import Rasterizer  # noqa: E402

# Small rasters (0.5 m/px: 100 x 100) keep the suite quick; the conversion is the same.
RASTER = dict(resolution_m=0.5)


@pytest.fixture(scope="module")
def tokens(mini_val):
    return mini_val[:10]


@pytest.fixture(scope="module")
def trajectory_set():
    rng = np.random.default_rng(3)
    return (rng.normal(size=(40, 12, 2)) * [2.0, 8.0] + [0.0, 10.0]).astype(np.float32)


@pytest.fixture(scope="module")
def dataset(mini, tokens, trajectory_set):
    return ctorch.AgentDataset(mini, tokens, trajectory_set=trajectory_set, **RASTER)


def test_items_are_the_trainers_inputs(dataset, mini, tokens):
    assert len(dataset) == len(tokens) and dataset.skipped_short == 0 and dataset.image_shape == (3, 100, 100)
    raster = Rasterizer(mini, **RASTER)
    for i in (0, 7):
        item = dataset[i]
        assert item["token"] == tokens[i] and item["index"] == i
        image = item["image"]
        assert image.dtype == torch.float32 and tuple(image.shape) == (3, 100, 100)
        rgb = raster.render(tokens[i])
        # Channels first, byte / 255 in float32 (train/loader.cpp rgb_to_chw): every value
        # scales back to its byte exactly.
        assert np.array_equal(np.rint(image.numpy() * 255).astype(np.uint8), rgb.transpose(2, 0, 1))
        assert np.array_equal(image.numpy(), np.float32(rgb.transpose(2, 0, 1)) / np.float32(255))
        sample = mini.agent_sample(tokens[i])
        state = item["agent_state"].numpy()
        assert state.dtype == np.float32 and np.array_equal(state, sample.model_kinematics())
        for value, flag in ((sample.speed_mps, state[3]), (sample.acceleration_mps2, state[4]),
                            (sample.heading_change_rate_radps, state[5])):
            assert flag == (0.0 if np.isnan(value) else 1.0)
        assert state[0] == (0.0 if np.isnan(sample.speed_mps) else np.float32(sample.speed_mps))
        future = item["future"].numpy()
        assert future.dtype == np.float32 and future.shape == (12, 2)
        assert np.array_equal(future, np.float32(sample.future_agent[:12]))
    with pytest.raises(IndexError):
        dataset[len(tokens)]


def test_closest_element_by_brute_force(dataset, mini, tokens, trajectory_set):
    gaps = np.linalg.norm(trajectory_set[None].astype(np.float64) - dataset.futures[:, None].astype(np.float64), axis=-1)
    assert np.array_equal(dataset.closest, gaps.mean(axis=-1).argmin(axis=1))  # the trainer's default: mean
    by_max = ctorch.AgentDataset(mini, tokens, trajectory_set=trajectory_set, matching="max", **RASTER)
    assert np.array_equal(by_max.closest, gaps.max(axis=-1).argmin(axis=1))
    assert dataset[3]["closest"].dtype == torch.int64 and int(dataset[3]["closest"]) == dataset.closest[3]
    # Ties go to the lowest index, as model/matching.hpp.
    twice = np.concatenate([trajectory_set, trajectory_set])
    assert np.array_equal(ctorch.AgentDataset(mini, tokens, trajectory_set=twice, **RASTER).closest, dataset.closest)


def test_split_names_and_short_futures(mini):
    # The last annotation of an instance has no future: left out and counted.
    sample = mini.agent_sample(mini.split("mini_val")[0])
    ann = mini.record("sample_annotation", mini.annotation_token(sample.instance_token, sample.sample_token))
    while ann["next"]:
        ann = mini.record("sample_annotation", ann["next"])
    ds = ctorch.AgentDataset(mini, [sample.token, f"{ann['instance_token']}_{ann['sample_token']}"], **RASTER)
    assert ds.tokens == [sample.token] and ds.skipped_short == 1
    assert ctorch.AgentDataset(mini, "mini_val", **RASTER).tokens == mini.split("mini_val")


@pytest.mark.parametrize("workers", [0, 2])
def test_dataloader(dataset, workers):
    loader = torch.utils.data.DataLoader(dataset, batch_size=4, num_workers=workers)
    batches = list(loader)
    assert [len(b["token"]) for b in batches] == [4, 4, 2]
    assert sum((b["token"] for b in batches), []) == dataset.tokens
    first = batches[1]
    assert tuple(first["image"].shape) == (4, 3, 100, 100) and tuple(first["future"].shape) == (4, 12, 2)
    for j in range(4):
        item = dataset[4 + j]
        for key in ("image", "agent_state", "future", "closest"):
            assert torch.equal(first[key][j], item[key]), key


def test_pickles_for_spawned_workers(dataset):
    again = pickle.loads(pickle.dumps(dataset))
    assert again.tokens == dataset.tokens
    assert torch.equal(again[2]["image"], dataset[2]["image"])


def test_batch_loader_equals_the_dataset(dataset):
    loader = ctorch.RasterBatchLoader(dataset, batch_size=4, threads=2, prefetch=1)
    assert len(loader) == 3 and len(loader._slots) == 3  # prefetch + 2 buffer sets
    buffers = {s.image.data_ptr() for s in loader._slots}
    seen = []
    for batch in loader:
        n = len(batch["tokens"])
        idx = batch["indices"].tolist()
        assert batch["tokens"] == [dataset.tokens[i] for i in idx]
        for j, i in enumerate(idx):
            item = dataset[i]
            for key in ("image", "agent_state", "future", "closest"):
                assert torch.equal(batch[key][j], item[key]), key
        assert tuple(batch["image"].shape) == (n, 3, 100, 100)
        assert batch["image"].data_ptr() in buffers  # a view of a preallocated buffer
        seen += idx
    assert seen == list(range(len(dataset)))
    assert all(b["image"].data_ptr() in buffers for b in loader)  # again, nothing allocated
    assert loader.stats["batches"] == 6 and loader.stats["samples"] == 20


def test_batch_loader_uint8_shuffle_and_drop_last(dataset):
    loader = ctorch.RasterBatchLoader(dataset, batch_size=3, shuffle=True, seed=5, drop_last=True, image="uint8")
    assert len(loader) == 3
    order = []
    for batch in loader:
        assert batch["image"].dtype == torch.uint8 and tuple(batch["image"].shape) == (3, 100, 100, 3)
        rgb = dataset.rasterizer.render_batch(batch["tokens"])
        assert np.array_equal(batch["image"].numpy(), rgb)
        order += batch["indices"].tolist()
    assert order == np.random.default_rng([5, 0]).permutation(10)[:9].tolist()
    second = [i for b in loader for i in b["indices"].tolist()]
    assert second == np.random.default_rng([5, 1]).permutation(10)[:9].tolist() and second != order
    with pytest.raises(ValueError, match="image"):
        ctorch.RasterBatchLoader(dataset, image="half")


def test_batch_loader_raises_the_rasterizers_error(dataset):
    import copy

    broken = copy.copy(dataset)
    bad = "0" * 32 + "_" + "1" * 32
    broken.tokens = dataset.tokens[:5] + [bad] + dataset.tokens[6:]
    loader = ctorch.RasterBatchLoader(broken, batch_size=4)
    it = iter(loader)
    assert next(it)["tokens"] == dataset.tokens[:4]
    with pytest.raises(ValueError, match=bad):
        next(it)
    with pytest.raises(StopIteration):
        next(it)


def test_image_conversion_matches_torch(dataset):
    # What a GPU-side conversion of image="uint8" batches gives: the same floats.
    rgb = dataset.rasterizer.render_batch(dataset.tokens[:2])
    on_torch = torch.from_numpy(rgb).permute(0, 3, 1, 2).float().div(255)
    assert torch.equal(on_torch, torch.from_numpy(ctorch.rgb_to_chw(rgb)))


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA: pinned buffers not checked")
def test_pinned_buffers_on_cuda(dataset):
    loader = ctorch.RasterBatchLoader(dataset, batch_size=4)
    assert loader.pin_memory
    for batch in loader:
        assert batch["image"].is_pinned()
        on_gpu = batch["image"].to("cuda", non_blocking=True)
        assert torch.equal(on_gpu.cpu(), batch["image"])


def test_exit_mid_epoch_without_close(mini_root, tmp_path):
    # A loader left mid-epoch: its background thread is inside the C++ rasterizer when
    # the interpreter exits. That aborted the process ("terminate called without an active
    # exception", exit code 134) until an atexit hook stopped live iterations first.
    import os
    import subprocess
    import sys

    script = tmp_path / "exit_mid_epoch.py"
    script.write_text(
        "import sys\n"
        "from covernet import nuscenes\n"
        "import covernet.torch as ctorch\n"
        "root = nuscenes.Dataroot(sys.argv[1], 'v1.0-mini')\n"
        "ds = ctorch.AgentDataset(root, root.split('mini_train')[:200])\n"
        "loader = ctorch.RasterBatchLoader(ds, batch_size=16, threads=1, prefetch=2)\n"
        "print(tuple(next(iter(loader))['image'].shape))\n")
    done = subprocess.run([sys.executable, str(script), str(mini_root)], capture_output=True, text=True,
                          env=dict(os.environ), timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "(16, 3, 500, 500)"
