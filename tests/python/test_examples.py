"""examples/python: the CoverNet training example runs end to end with tiny settings (a
2-scene synthetic world, 50 x 50 rasters, 2 steps: seconds), so it cannot rot; its frame
conversion is checked against the agent samples' own global futures."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "python"

TINY = ["--scenes", "2", "--seconds", "10", "--maps", "1", "--epochs", "1", "--steps", "2", "--batch-size", "4",
        "--resolution-m", "1.0", "--max-val", "8", "--top", "3", "--width", "4", "--hidden", "16", "--threads", "1",
        "--torch-threads", "1"]


@pytest.fixture(scope="module")
def example():
    pytest.importorskip("torch", reason="the example trains with PyTorch (python3-torch)")
    sys.path.insert(0, str(EXAMPLES))
    try:
        import train_covernet
    finally:
        sys.path.remove(str(EXAMPLES))
    return train_covernet


def test_train_covernet_runs(example, cli, tmp_path):
    out = tmp_path / "metrics.json"
    done = subprocess.run([sys.executable, str(EXAMPLES / "train_covernet.py"), "--covernet", cli.binary,
                           "--work-dir", str(tmp_path), "--out", str(out), *TINY],
                          capture_output=True, text=True, cwd=tmp_path, env=dict(os.environ))
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary == json.loads(out.read_text())
    assert summary["steps"] == 2 and summary["val_agents"] == 8 and summary["train_agents"] > 0
    assert summary["image_shape"] == [3, 50, 50]
    assert np.isfinite(summary["final_loss"])
    for name in ("covernet", "constant_velocity_heading"):
        scored = summary["metrics"][name]
        assert scored["n"] == 8
        assert list(scored["devkit"]) == ["MinFDEK", "MinADEK", "MissRateTopK_2", "OffRoadRate"]
        assert all(np.isfinite(v) for v in scored["paper"].values())
    # The table names both models.
    assert "covernet" in done.stdout and "constant_velocity_heading" in done.stdout


def test_agent_to_global_is_the_samples_frame(example, mini, mini_val):
    samples = mini.agent_samples(mini_val[:20])
    local = np.stack([s.future_agent[:12] for s in samples])[:, None]
    translation = np.array([s.translation[:2] for s in samples])
    yaw = np.array([s.yaw_rad for s in samples])
    expected = np.stack([s.future_global[:12] for s in samples])[:, None]
    np.testing.assert_allclose(example.agent_to_global(local, translation, yaw), expected, atol=1e-6)
