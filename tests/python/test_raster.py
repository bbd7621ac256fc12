"""covernet.raster on the real v1.0-mini dataroot: the CLI's rasters.npy and PNGs byte for
byte on both paths and both fades, the devkit's reference rasters pixel for pixel, and
facts of the picture (the target agent's colour and place, the image size)."""

import gc

import numpy as np
import pytest
from PIL import Image

from conftest import require_shared
from covernet import nuscenes, raster

PATHS = [(False, "saturation"), (False, "value"), (True, "saturation"), (True, "value")]


@pytest.fixture(scope="module")
def cli_rasters(cli, mini_root, tmp_path_factory):
    """(devkit_parity, fade) -> the rasters.npy `covernet raster --split mini_val --format npy` writes."""
    out = {}
    for parity, fade in PATHS:
        d = tmp_path_factory.mktemp(f"raster_{int(parity)}_{fade}")
        cli.run("raster", "--dataroot", str(mini_root), "--split", "mini_val", "--out-dir", str(d), "--format", "npy",
                "--fade", fade, "--threads", "2", "--quiet", *(["--devkit-parity"] if parity else []))
        out[(parity, fade)] = (np.load(d / "rasters.npy"), (d / "tokens.txt").read_text().split())
    return out


@pytest.mark.parametrize("parity,fade", PATHS)
def test_render_batch_equals_the_clis_npy(mini, mini_val, cli_rasters, parity, fade):
    theirs, tokens = cli_rasters[(parity, fade)]
    assert tokens == mini_val
    r = raster.Rasterizer(mini, fade=fade, devkit_parity=parity)
    ours = r.render_batch(mini_val, threads=2)
    assert ours.dtype == np.uint8 and ours.shape == theirs.shape == (61, 500, 500, 3)
    assert np.array_equal(ours, theirs)
    # One at a time, and on one thread, the same.
    assert np.array_equal(r.render(mini_val[5]), theirs[5])
    assert np.array_equal(r.render_batch(mini_val[:7], threads=1), theirs[:7])


def test_render_equals_the_clis_png(cli, mini, mini_root, mini_val, tmp_path):
    token = mini_val[20]
    cli.run("raster", "--dataroot", str(mini_root), "--token", token, "--out", str(tmp_path / "r.png"), "--quiet")
    png = np.asarray(Image.open(tmp_path / "r.png").convert("RGB"))
    assert np.array_equal(raster.Rasterizer(mini).render(token), png)


def test_other_sizes_equal_the_cli(cli, mini, mini_root, mini_val, tmp_path):
    flags = {"resolution_m": 0.2, "meters_ahead": 30.0, "meters_behind": 5.0, "meters_left": 12.5,
             "meters_right": 20.0, "history_s": 2.0}
    cli.run("raster", "--dataroot", str(mini_root), "--token", mini_val[3], "--out", str(tmp_path / "r.npy"),
            "--format", "npy", "--resolution-m", "0.2", "--meters-ahead", "30", "--meters-behind", "5",
            "--meters-left", "12.5", "--meters-right", "20", "--history-s", "2", "--quiet")
    r = raster.Rasterizer(mini, **flags)
    # Python int() of (ahead + behind) / resolution rows, (left + right) / resolution columns.
    assert r.shape == (int(35 / 0.2), int(32.5 / 0.2), 3) == (175, 162, 3)
    assert r.options == {**flags, "fade": "saturation", "devkit_parity": False}
    assert np.array_equal(r.render(mini_val[3]), np.load(tmp_path / "r.npy"))


def test_devkit_reference_rasters(mini):
    # The devkit's InputRepresentation(StaticLayerRasterizer, AgentBoxesWithFadedHistory(1 s),
    # Rasterizer()) on scene-0103, saved as PNG (../shared/data/reference/rasters).
    folder = require_shared("reference/rasters")
    pngs = sorted(folder.glob("*.png"))
    assert pngs
    r = raster.Rasterizer(mini, fade="value", devkit_parity=True, history_s=1.0)
    tokens = [p.stem for p in pngs]
    ours = r.render_batch(tokens, threads=2)
    for i, png in enumerate(pngs):
        assert np.array_equal(ours[i], np.asarray(Image.open(png).convert("RGB"))), png.stem


def test_the_target_agent_is_red_at_its_pixel(mini, mini_val):
    # Row 400, column 250 is the agent's position (40 m ahead, 25 m left at 0.1 m/px); the
    # devkit paints the target agent (255, 0, 0), present boxes unfaded.
    for parity, fade in PATHS:
        image = raster.Rasterizer(mini, fade=fade, devkit_parity=parity).render(mini_val[0])
        assert image.shape == (500, 500, 3) and image.flags.c_contiguous
        assert image[400, 250].tolist() == [255, 0, 0], (parity, fade)


def test_render_batch_fills_the_callers_array(mini, mini_val):
    r = raster.Rasterizer(mini)
    big = np.full((6,) + r.shape, 7, dtype=np.uint8)
    view = big[2:5]  # a C-contiguous slice of a larger buffer
    returned = r.render_batch(mini_val[:3], threads=2, out=view)
    assert returned is view
    assert np.array_equal(big[2:5], r.render_batch(mini_val[:3]))
    assert (big[:2] == 7).all() and (big[5:] == 7).all()


def test_render_batch_rejects_an_array_it_cannot_fill(mini, mini_val):
    r = raster.Rasterizer(mini)
    shape = (2,) + r.shape
    for bad in (np.zeros(shape, dtype=np.float32), np.zeros((3,) + r.shape, dtype=np.uint8),
                np.zeros((2, 500, 500, 6), dtype=np.uint8)[..., ::2]):
        with pytest.raises(ValueError, match="out: expected a writeable C-contiguous uint8 array"):
            r.render_batch(mini_val[:2], out=bad)
    frozen = np.zeros(shape, dtype=np.uint8)
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="writeable"):
        r.render_batch(mini_val[:2], out=frozen)
    with pytest.raises(ValueError, match="threads"):
        r.render_batch(mini_val[:2], threads=-1)


def test_render_batch_chw_is_the_trainers_layout(mini, mini_val):
    r = raster.Rasterizer(mini, resolution_m=0.25)
    rgb = r.render_batch(mini_val[:3], threads=2)
    chw = r.render_batch_chw(mini_val[:3], threads=2)
    assert chw.dtype == np.float32 and chw.shape == (3, 3, 200, 200)
    # Channels first, each byte / 255 in float32 (train/loader.cpp rgb_to_chw).
    assert np.array_equal(chw, rgb.transpose(0, 3, 1, 2).astype(np.float32) / np.float32(255))
    assert np.array_equal(np.rint(chw * 255).astype(np.uint8), rgb.transpose(0, 3, 1, 2))
    big = np.zeros((5, 3, 200, 200), dtype=np.float32)
    assert r.render_batch_chw(mini_val[:3], out=big[1:4]) is not None and np.array_equal(big[1:4], chw)
    assert not big[0].any() and not big[4].any()
    for bad in (np.zeros((3, 200, 200, 3), dtype=np.float32), np.zeros((3, 3, 200, 200), dtype=np.float64)):
        with pytest.raises(ValueError, match="out: expected a writeable C-contiguous float32 array"):
            r.render_batch_chw(mini_val[:3], out=bad)
    bad_token = "0" * 32 + "_" + "1" * 32
    with pytest.raises(ValueError, match=bad_token):
        r.render_batch_chw(mini_val[:2] + [bad_token], threads=2)


def test_a_bad_token_stops_the_batch_with_its_message(mini, mini_val):
    bad = "0" * 32 + "_" + "1" * 32
    r = raster.Rasterizer(mini)
    with pytest.raises(ValueError) as single:
        r.render(bad)
    with pytest.raises(ValueError) as batch:
        r.render_batch(mini_val[:4] + [bad] + mini_val[4:8], threads=2)
    assert str(batch.value) == str(single.value) and bad in str(single.value)


def test_options_are_checked_as_the_cli_checks_them(cli, mini, mini_root, mini_val, tmp_path):
    stderr = cli.error("raster", "--dataroot", str(mini_root), "--token", mini_val[0], "--out",
                       str(tmp_path / "r.png"), "--resolution-m", "0")
    with pytest.raises(ValueError) as error:
        raster.Rasterizer(mini, resolution_m=0.0)
    assert f"covernet: error: {error.value}\n" in stderr
    with pytest.raises(ValueError, match="fade 'hue': expected value or saturation"):
        raster.Rasterizer(mini, fade="hue")
    with pytest.raises(TypeError):
        raster.Rasterizer(str(mini_root))


def test_the_rasterizer_keeps_its_tables(mini_root, mini_val):
    d = nuscenes.Dataroot(mini_root, "v1.0-mini")
    r = raster.Rasterizer(d)
    expected = r.render(mini_val[1])
    del d
    gc.collect()
    assert np.array_equal(r.render(mini_val[1]), expected)
    maps = {r.dataroot.map_name(t.split("_")[1]) for t in mini_val}
    assert r.load_maps(mini_val) == len(maps) >= 1


def test_render_batch_releases_the_gil(mini, mini_val, gil_probe):
    r = raster.Rasterizer(mini, devkit_parity=True)
    r.load_maps(mini_val)
    inside, seconds = gil_probe(lambda: r.render_batch(mini_val, threads=1))
    assert inside > 0, f"no Python thread ran during {seconds:.3f} s of batches"


def test_the_four_paths_draw_differently(cli_rasters):
    # Else a fade or path option that did not reach the rasterizer would pass the tests above.
    images = [cli_rasters[p][0] for p in PATHS]
    for i in range(len(images)):
        for j in range(i + 1, len(images)):
            assert not np.array_equal(images[i], images[j]), (PATHS[i], PATHS[j])
