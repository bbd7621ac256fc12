"""covernet.trajset: hand-computed cases and the CLI's own outputs, bit for bit."""

import errno

import numpy as np
import pytest

from covernet import trajset


def points(*xs):
    """One-point trajectories (T = 1) at (x, 0)."""
    return np.array([[[x, 0.0]] for x in xs], dtype=np.float32)


# ---- hand-computed ----------------------------------------------------------------


def test_fixed_cover_by_hand():
    # At epsilon 1: 0 covers {0,1}, 1 covers {0,1,2}, 2 covers {1,2,3}, 3 covers {2,3},
    # 10 covers {10}. Greedy: 1 (3 new, ties to the lowest index), then 2 (covers 3; it is
    # already covered, which the default allows), then 10.
    candidates = points(0, 1, 2, 3, 10)
    chosen = trajset.fixed_cover(candidates, 1.0)
    assert chosen.dtype == np.int64
    assert chosen.tolist() == [1, 2, 4]
    # Only uncovered candidates may be picked: 3 instead of 2.
    assert trajset.fixed_cover(candidates, 1.0, uncovered_only=True).tolist() == [1, 3, 4]
    # Every candidate its own element below the smallest gap.
    assert trajset.fixed_cover(candidates, 0.5).tolist() == [0, 1, 2, 3, 4]


def test_fixed_cover_takes_float64_and_lists():
    as_list = [[[0.0, 0.0]], [[1.0, 0.0]], [[2.0, 0.0]], [[3.0, 0.0]], [[10.0, 0.0]]]
    assert trajset.fixed_cover(as_list, 1.0).tolist() == [1, 2, 4]
    assert trajset.fixed_cover(np.asarray(as_list, dtype=np.float64), 1.0).tolist() == [1, 2, 4]


def test_coverage_by_hand():
    the_set = np.array([[[0, 0]], [[3, 4]]], dtype=np.float32)
    trajectories = np.array([[[0, 1]], [[3, 6]], [[10, 0]]], dtype=np.float32)
    result = trajset.coverage(the_set, trajectories, [1.0, 2.0, 9.0])
    # Nearest: 1 m to element 0, 2 m to element 1, and sqrt(7^2 + 4^2) to element 1.
    assert result.element.tolist() == [0, 1, 1]
    assert result.distance_m.tolist() == [1.0, 2.0, float(np.float32(np.sqrt(np.float32(65.0))))]
    assert result.covered.tolist() == [1 / 3, 2 / 3, 1.0]
    covered, distance, element = result  # a NamedTuple
    assert covered.dtype == np.float64 and distance.dtype == np.float64 and element.dtype == np.int64
    # A single epsilon works too; within compares in float32, so 1.9999999999 m is 2 m.
    assert trajset.coverage(the_set, trajectories, 1.9999999999).covered.tolist() == [2 / 3]


def test_coverage_metrics_by_hand():
    the_set = np.array([[[0, 0], [0, 0]]], dtype=np.float32)
    trajectories = np.array([[[0, 3], [0, 4]]], dtype=np.float32)
    assert trajset.coverage(the_set, trajectories, 1, metric="max").distance_m.tolist() == [4.0]
    assert trajset.coverage(the_set, trajectories, 1, metric="mean").distance_m.tolist() == [3.5]
    rms = trajset.coverage(the_set, trajectories, 1, metric="rms").distance_m[0]
    assert rms == pytest.approx(np.sqrt(12.5), rel=1e-6)
    with pytest.raises(ValueError, match="metric: 'l1' is not one of max, mean, rms"):
        trajset.coverage(the_set, trajectories, 1, metric="l1")


def test_bad_input_is_value_error():
    with pytest.raises(ValueError, match=r"candidates: has shape \(2, 3\), expected \(K, T, 2\)"):
        trajset.fixed_cover(np.zeros((2, 3), np.float32), 1.0)
    with pytest.raises(ValueError, match="epsilon_m"):
        trajset.fixed_cover(points(0, 1), -1.0)
    bad = points(0, 1, 2)
    bad[1, 0, 1] = np.nan
    with pytest.raises(ValueError, match="candidates: trajectory 1, point 0, y is NaN"):
        trajset.fixed_cover(bad, 1.0)
    with pytest.raises(ValueError, match="holds no trajectories"):
        trajset.fixed_cover(np.zeros((0, 12, 2), np.float32), 1.0)
    with pytest.raises(ValueError, match="epsilons: -1.0 is not a positive distance in metres"):
        trajset.coverage(points(0), points(1), [-1.0])
    with pytest.raises(ValueError, match="trajectories: has 2 points per trajectory, the set has 1"):
        trajset.coverage(points(0), np.zeros((1, 2, 2), np.float32), [1.0])


def test_missing_file_is_file_not_found(tmp_path):
    missing = tmp_path / "absent.npy"
    with pytest.raises(FileNotFoundError) as error:
        trajset.read_set(missing)
    assert str(error.value) == f"{missing}: no such file"
    assert error.value.errno == errno.ENOENT
    with pytest.raises(FileNotFoundError):
        trajset.DynamicSet.read(tmp_path / "absent.json")
    with pytest.raises(FileNotFoundError):
        trajset.SpeedConditionedSet.read(tmp_path / "absent.json")


def test_read_set_round_trip_zero_copy(tmp_path):
    values = np.arange(2 * 3 * 2, dtype=np.float32).reshape(2, 3, 2) / 4
    trajset.write_set(tmp_path / "s.npy", values)
    back = trajset.read_set(tmp_path / "s.npy")
    assert back.dtype == np.float32 and back.shape == (2, 3, 2) and back.flags.c_contiguous
    assert np.array_equal(back, values)
    assert not back.flags.owndata  # the library's buffer, not a copy
    np.save(tmp_path / "f64.npy", values.astype(np.float64))
    assert np.array_equal(trajset.read_set(tmp_path / "f64.npy"), values)
    (tmp_path / "s.txt").write_text("0 0\n")
    with pytest.raises(ValueError, match="s.txt"):
        trajset.read_set(tmp_path / "s.txt")


def test_calls_release_the_gil(gil_probe):
    # A Python thread keeps running while the cover runs: it could not if the GIL were held.
    rng = np.random.default_rng(0)
    candidates = rng.normal(size=(6000, 12, 2)).astype(np.float32) * 10
    inside, seconds = gil_probe(lambda: trajset.coverage(candidates, candidates, [1.0], metric="mean"))
    assert inside > 0, f"no Python thread ran during {seconds:.3f} s of coverage"


# ---- against the CLI ----------------------------------------------------------------


def test_read_set_equals_numpy(data, futures):
    got = trajset.read_set(data / "futures.npy")
    assert got.dtype == np.float32
    assert np.array_equal(got, futures)


@pytest.mark.parametrize(
    "flags, kwargs",
    [
        ([], {}),
        (["--uncovered-only"], {"uncovered_only": True}),
        (["--randomized", "--seed", "3", "--repeats", "2"], {"randomized": True, "seed": 3, "repeats": 2}),
    ],
)
def test_fixed_cover_equals_cli(cli, data, futures, tmp_path, flags, kwargs):
    out = tmp_path / "cli.npy"
    summary = cli.run("trajset", "fixed", "--candidates", str(data / "futures.npy"), "--epsilon", "2.5",
                      "--out", str(out), "--quiet", *flags)
    chosen = trajset.fixed_cover(futures, 2.5, **kwargs)
    assert len(chosen) == summary["k"]
    trajset.write_set(tmp_path / "py.npy", futures[chosen])
    assert (tmp_path / "py.npy").read_bytes() == out.read_bytes()


def test_coverage_equals_cli(cli, data):
    the_set = trajset.read_set(data / "set.npy")
    held_out = trajset.read_set(data / "held_out.npy")
    for metric in ("max", "mean"):
        summary = cli.run("trajset", "coverage", "--set", str(data / "set.npy"), "--trajectories",
                          str(data / "held_out.npy"), "--epsilon", "1,2,4", "--metric", metric, "--quiet")
        result = trajset.coverage(the_set, held_out, [1, 2, 4], metric=metric)
        assert result.covered.tolist() == summary["covered"]
        d = summary["nearest_distance_m"]
        assert result.distance_m.min() == d["min"] and result.distance_m.max() == d["max"]
        assert np.quantile(result.distance_m, 0.5) == d["p50"]
        assert np.quantile(result.distance_m, 0.9) == d["p90"]
        plain_sum = 0.0
        for v in result.distance_m.tolist():
            plain_sum += v
        assert plain_sum / len(result.distance_m) == summary["mean_nearest_distance_m"]


def test_bad_input_message_equals_cli(cli, tmp_path):
    bad = np.zeros((2, 3, 2), np.float32)
    bad[1, 2, 0] = np.inf
    np.save(tmp_path / "bad.npy", bad)
    stderr = cli.error("trajset", "info", "--set", str(tmp_path / "bad.npy"))
    with pytest.raises(ValueError) as error:
        trajset.read_set(tmp_path / "bad.npy")
    assert f"covernet: error: {error.value}\n" in stderr
    missing = str(tmp_path / "absent.pkl")
    stderr = cli.error("trajset", "info", "--set", missing)
    with pytest.raises(FileNotFoundError) as error:
        trajset.read_set(missing)
    assert f"covernet: error: {error.value}\n" in stderr


@pytest.mark.parametrize("name, hybrid", [("dynamic", False), ("hybrid", True)])
def test_dynamic_set_equals_cli(cli, data, tmp_path, name, hybrid):
    path = data / f"{name}.json"
    the_set = trajset.DynamicSet.read(path)
    assert the_set.hybrid is hybrid
    assert the_set.horizon == 12 and the_set.epsilon_m == 3.0
    assert len(the_set) == the_set.size == the_set.num_profiles + the_set.fixed.shape[0]
    assert (the_set.fixed.shape[0] > 0) is hybrid
    # Written back byte for byte.
    the_set.save(tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == path.read_bytes()
    for speed in (0.0, 3.7, 12.25):
        summary = cli.run("trajset", "expand", "--set", str(path), "--speed", str(speed), "--out",
                          str(tmp_path / "cli.npy"))
        expanded = the_set.expand(speed)
        assert expanded.dtype == np.float32 and expanded.shape == (summary["k"], 12, 2)
        assert the_set.size_at(speed) == summary["k"]
        trajset.write_set(tmp_path / "py.npy", expanded)
        assert (tmp_path / "py.npy").read_bytes() == (tmp_path / "cli.npy").read_bytes()
    many = the_set.expand_many(np.array([0.0, 3.7, 12.25], np.float32))
    assert many.shape == (3, the_set.size, 12, 2)
    assert np.array_equal(many[1], the_set.expand(3.7))
    with pytest.raises(ValueError, match="speed"):
        the_set.expand(-1.0)
    with pytest.raises(ValueError, match="speed"):
        the_set.size_at(float("nan"))
    # Coverage at each trajectory's own speed, states [N, 3] or speeds [N].
    summary = cli.run("trajset", "coverage", "--set", str(path), "--trajectories", str(data / "held_out.npy"),
                      "--states", str(data / "held_out_states.npy"), "--epsilon", "2,4", "--quiet")
    held_out = np.load(data / "held_out.npy")
    states = np.load(data / "held_out_states.npy")
    result = the_set.coverage(held_out, states, [2, 4])
    assert result.covered.tolist() == summary["covered"]
    assert result.mean_elements == summary["elements_per_agent"]["mean"]
    assert result.max_elements == summary["elements_per_agent"]["max"]
    assert result.distance_m.max() == summary["nearest_distance_m"]["max"]
    assert np.array_equal(the_set.coverage(held_out, states[:, 0], [2, 4]).distance_m, result.distance_m)
    # Each nearest element is the nearest of the set at that trajectory's speed.
    for i in (0, 17, 123):
        at = the_set.expand(float(states[i, 0]))
        again = trajset.coverage(at, held_out[i:i + 1], [2.0])
        assert again.element[0] == result.element[i]
        assert again.distance_m[0] == result.distance_m[i]


def test_speed_conditioned_set_equals_cli(cli, data, tmp_path):
    path = data / "speed.json"
    the_set = trajset.SpeedConditionedSet.read(path)
    assert the_set.family == "fixed" and the_set.edges_mps == [4.0, 8.0] and len(the_set.bins) == 3
    assert the_set.max_size == max(len(b) for b in the_set.bins)
    the_set.save(tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == path.read_bytes()
    for speed, expected_bin in ((1.0, 0), (4.0, 1), (9.5, 2)):
        summary = cli.run("trajset", "expand", "--set", str(path), "--speed", str(speed), "--out",
                          str(tmp_path / "cli.npy"))
        assert the_set.bin_index(speed) == expected_bin == summary["bin"]
        assert the_set.size_at(speed) == summary["k"] == len(the_set.bins[expected_bin])
        assert np.array_equal(the_set.expand(speed), np.load(tmp_path / "cli.npy"))
    summary = cli.run("trajset", "coverage", "--set", str(path), "--trajectories", str(data / "held_out.npy"),
                      "--states", str(data / "held_out_states.npy"), "--epsilon", "2,3,5", "--quiet")
    result = the_set.coverage(np.load(data / "held_out.npy"), np.load(data / "held_out_states.npy"), [2, 3, 5])
    assert result.covered.tolist() == summary["covered"]
    assert result.mean_elements == summary["elements_per_agent"]["mean"]
    assert result.max_elements == summary["elements_per_agent"]["max"]


def test_speed_conditioned_set_reads_a_dynamic_set(data, tmp_path):
    one_bin = trajset.SpeedConditionedSet.read(data / "hybrid.json")
    hybrid = trajset.DynamicSet.read(data / "hybrid.json")
    assert one_bin.edges_mps == [] and len(one_bin.bins) == 1
    assert np.array_equal(one_bin.expand(5.5), hybrid.expand(5.5))
    made = trajset.SpeedConditionedSet.from_dynamic_set(hybrid)
    assert made.size_at(30.0) == len(hybrid)
    made.save(tmp_path / "one.json")
    assert np.array_equal(trajset.SpeedConditionedSet.read(tmp_path / "one.json").expand(2.0), hybrid.expand(2.0))
    with pytest.raises(ValueError, match="speed.json"):
        trajset.DynamicSet.read(data / "speed.json")
