"""Fixtures of the covernet Python tests: the built CLI (COVERNET_CLI, set by CTest) and
inputs it wrote, so that the package's results can be compared with the CLI's."""

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest


class Cli:
    def __init__(self, binary: str) -> None:
        self.binary = binary

    def run(self, *args: str) -> dict:
        """Runs `covernet args...`; returns the summary JSON of its last stdout line."""
        done = subprocess.run([self.binary, *args], capture_output=True, text=True)
        if done.returncode != 0:
            raise AssertionError(f"covernet {' '.join(args)} exited {done.returncode}: {done.stderr}")
        return json.loads(done.stdout.strip().splitlines()[-1])

    def error(self, *args: str) -> str:
        """Runs a command that must fail with bad input (exit 1); returns its stderr."""
        done = subprocess.run([self.binary, *args], capture_output=True, text=True)
        assert done.returncode == 1, (done.returncode, done.stdout, done.stderr)
        return done.stderr


@pytest.fixture(scope="session")
def cli() -> Cli:
    binary = os.environ.get("COVERNET_CLI")
    if not binary or not Path(binary).is_file():
        pytest.skip("COVERNET_CLI (the built covernet binary) is not set: CLI comparisons skipped")
    return Cli(binary)


@pytest.fixture(scope="session")
def data(cli: Cli, tmp_path_factory) -> Path:
    """Futures and states from `covernet trajset sample`, and the sets the CLI builds from
    them: fixed (set.npy), dynamic, hybrid and speed-conditioned (JSON)."""
    d = tmp_path_factory.mktemp("cli")
    cli.run("trajset", "sample", "--count", "400", "--seed", "7", "--out", str(d / "futures.npy"),
            "--states-out", str(d / "states.npy"))
    cli.run("trajset", "sample", "--count", "300", "--seed", "8", "--out", str(d / "held_out.npy"),
            "--states-out", str(d / "held_out_states.npy"))
    cli.run("trajset", "fixed", "--candidates", str(d / "futures.npy"), "--epsilon", "2",
            "--out", str(d / "set.npy"), "--quiet")
    grid = "lat=-2:2:0.5,lon=-2:2:0.5"
    common = ["--candidates", str(d / "futures.npy"), "--states", str(d / "states.npy"), "--grid", grid, "--quiet"]
    cli.run("trajset", "dynamic", "--epsilon", "3", "--out", str(d / "dynamic.json"), *common)
    cli.run("trajset", "hybrid", "--epsilon", "3", "--out", str(d / "hybrid.json"), *common)
    cli.run("trajset", "speed", "--epsilon", "3", "--edges", "4,8", "--min-candidates", "20",
            "--out", str(d / "speed.json"), *common)
    return d


@pytest.fixture(scope="session")
def futures(data: Path) -> np.ndarray:
    return np.load(data / "futures.npy")


# ---- nuScenes data ------------------------------------------------------------------


def shared_data() -> Path:
    """../shared/data beside the repository (COVERNET_SHARED_DATA overrides), as the C++
    tests find it (tests/support/test_paths.hpp)."""
    env = os.environ.get("COVERNET_SHARED_DATA")
    return Path(env) if env else Path(__file__).resolve().parents[3] / "shared" / "data"


def require_shared(relative: str) -> Path:
    path = shared_data() / relative
    if not path.exists():
        pytest.skip(f"shared data absent: {path} (tests that need ../shared/data skip without it)")
    return path


@pytest.fixture(scope="session")
def mini_root() -> Path:
    """The real nuScenes v1.0-mini dataroot of ../shared/data (read in place)."""
    return require_shared("nuscenes-mini-real")


@pytest.fixture(scope="session")
def mini(mini_root: Path):
    from covernet import nuscenes

    return nuscenes.Dataroot(mini_root, "v1.0-mini")


@pytest.fixture(scope="session")
def mini_val(mini) -> list:
    return mini.split("mini_val")



def ticks_inside_calls(call, *, min_inside_s: float = 0.3, max_calls: int = 200) -> tuple[int, float]:
    """Whether `call` releases the GIL: a Python thread appends a tick every millisecond
    while `call` runs again and again, until the calls' interiors (each call's span less
    a fifth at either end) add up to `min_inside_s`. Returns (ticks inside the interiors,
    their total seconds). A call that holds the GIL gets 0 ticks however long it runs; one
    that releases it gets one about every few milliseconds of interior. Repeating the call
    instead of asserting that one call is slow enough keeps the test independent of the
    machine's speed and load."""
    ticks: list[float] = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    thread = threading.Thread(target=tick)
    thread.start()
    spans = []
    try:
        time.sleep(0.01)
        for _ in range(max_calls):
            start = time.perf_counter()
            call()
            end = time.perf_counter()
            margin = 0.2 * (end - start)
            spans.append((start + margin, end - margin))
            if sum(b - a for a, b in spans) >= min_inside_s:
                break
    finally:
        stop.set()
        thread.join()
    inside = sum(1 for t in ticks if any(a < t < b for a, b in spans))
    return inside, sum(b - a for a, b in spans)


@pytest.fixture
def gil_probe():
    """ticks_inside_calls, for the tests that check a call releases the GIL."""
    return ticks_inside_calls


def devkit_on_path() -> None:
    """Puts the nuScenes devkit (COVERNET_DEVKIT: its python-sdk folder) and the shared
    shims it imports (../shared/tools/devkit/shims) on sys.path; skips the test when
    COVERNET_DEVKIT is not set."""
    root = os.environ.get("COVERNET_DEVKIT")
    if not root:
        pytest.skip("COVERNET_DEVKIT (the devkit's python-sdk folder) is not set")
    shims = Path(__file__).resolve().parents[3] / "shared" / "tools" / "devkit" / "shims"
    for path in (str(shims), root):
        if path not in sys.path:
            sys.path.insert(0, path)
