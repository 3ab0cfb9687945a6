"""Tests of the Python bindings (docs/host-api.md, "Python"): tiny phantoms, 64x64 images."""
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vpsim

ROOT = Path(os.environ.get("VPSIM_SOURCE_ROOT", Path(__file__).resolve().parents[3]))
BUILD = Path(os.environ.get("VPSIM_BINARY_DIR", ROOT / "build"))


def sphere_array(n=16, dtype=np.uint8):
    z, y, x = np.mgrid[0:n, 0:n, 0:n]
    r = np.sqrt((x - (n - 1) / 2) ** 2 + (y - (n - 1) / 2) ** 2 + (z - (n - 1) / 2) ** 2)
    return np.where(r < n / 3, 200, 0).astype(dtype)


def context_for(vol, size=64, **orbit):
    ctx = vpsim.Context()
    ctx.set_camera(vpsim.Camera.orbit(vol, size, size, **orbit))
    ctx.set_lookup_table(0, vpsim.LookupTable.from_points([[0, 0, 0, 0, 0], [1, 1, 0.5, 0.2, 0.8]],
                                                          256))
    return ctx


def test_render_every_tier_returns_numpy_image_depth_and_stats():
    vol = vpsim.volume_from_array(sphere_array())
    ctx = context_for(vol, azimuth=30, elevation=10)
    ctx.set_shading(True)
    ctx.set_lights([((-0.4, 0.5, 1.0), 1.0)])
    outs = {}
    for tier in ("golden", "raycast", "functional", "cycle"):
        out = vpsim.render(vol, ctx, tier=tier)
        assert out["image"].shape == (64, 64, 4) and out["image"].dtype == np.float32
        assert out["depth"].shape == (64, 64) and out["depth"].dtype == np.float32
        assert isinstance(out["stats"], dict) and out["stats"]["samples"] > 0
        outs[tier] = out
    assert outs["cycle"]["stats"]["cycles"] > 0
    # The chip is bit-identical to the functional tier (ARCHITECTURE.md, section 3).
    assert outs["functional"]["digest"] == outs["cycle"]["digest"] != ""
    assert np.array_equal(outs["functional"]["image"], outs["cycle"]["image"])
    # The sphere covers the image's centre and not its corner.
    img = outs["golden"]["image"]
    assert img[32, 32, 3] > 0.5 and img[0, 0, 3] == 0.0
    # Bit-true against golden within a loose 8-LSB bound of the 8-bit output (docs/functional.md
    # gives the budgets of a few LSB); a wrong image is off by far more.
    assert np.max(np.abs(outs["functional"]["image"] - img)) <= 8 / 255


def test_volume_from_array_keeps_axes_and_words():
    a = np.zeros((4, 5, 6), np.uint16)  # a[z, y, x]
    a[3, 4, 5] = 1000
    a[0, 0, 1] = 7
    vol = vpsim.volume_from_array(a, spacing=(1.0, 2.0, 3.0))
    assert vol.dims == [6, 5, 4] and vol.word_bits == 16 and vol.value_bits == 10
    assert np.array_equal(vol.words(), a)
    assert np.allclose(np.diag(vol.correction), [1, 2, 3, 1])
    # Other dtypes go through the .npy reader's coding (int16: offset binary).
    b = vpsim.volume_from_array(np.full((3, 3, 3), -5, np.int16))
    assert b.word_bits == 16 and "int16" in b.mapping


def test_errors_carry_the_status_name_and_code():
    vol = vpsim.volume_from_array(sphere_array())
    ctx = context_for(vol)
    ctx.set_z_sampling(9.0)
    with pytest.raises(vpsim.Error) as e:
        vpsim.render(vol, ctx)
    assert e.value.status == "BadArgument" and e.value.code == "BadSamplingFactor"
    assert "z_sampling = 9" in e.value.message
    with pytest.raises(vpsim.Error) as e:
        vpsim.volume_from_array(np.zeros((2, 2), np.uint8))
    assert e.value.status == "BadArgument"
    with pytest.raises(vpsim.Error) as e:
        vpsim.render(vol, context_for(vol), tier="fast")
    assert e.value.code == "BadValue"
    with pytest.raises(vpsim.Error) as e:
        vpsim.Volume.load("no/such/file.nrrd")
    assert e.value.status == "BadFile"
    assert set(vpsim.STATUS_NAMES) >= {"OK", "NotSupported", "CantSubsample", "TooLarge"}


def test_depth_tests_and_buffers_in_and_out():
    vol = vpsim.volume_from_array(sphere_array())
    ctx = context_for(vol)
    ctx.set_depth_tests("greater_equal", "less")
    ctx.set_depth_combine("and")
    ctx.set_depth_update_filter(1, "first_hit")
    y, x = np.mgrid[0:64, 0:64]
    near = np.zeros((64, 64), np.float32)
    far = (0.3 + 0.4 * x / 63).astype(np.float32)  # a far bound through the sphere
    outs = {t: vpsim.render(vol, ctx, tier=t, depth0=near, depth1=far)
            for t in ("functional", "cycle")}
    assert outs["functional"]["digest"] == outs["cycle"]["digest"]
    codes = outs["functional"]["depth1_written_codes"]
    assert codes.shape == (64, 64) and codes.dtype == np.uint32
    assert np.array_equal(codes, outs["cycle"]["depth1_written_codes"])
    assert outs["functional"]["depth0_written"] is None
    # the far bound changes the image: without it the sphere is whole
    whole = vpsim.render(vol, ctx, tier="functional", depth0=near)
    assert whole["digest"] != outs["functional"]["digest"]
    for kwargs, code, name in ((dict(depth1=np.ones((32, 64), np.float32)), "ImageSizeMismatch",
                                "depth1_in"),
                               (dict(depth0=np.full((64, 64), np.nan, np.float32)),
                                "ValueOutOfRange", "depth0_in"),
                               (dict(colour0=np.full((64, 64, 4), 2, np.float32)),
                                "ValueOutOfRange", "colour0_in")):
        with pytest.raises(vpsim.Error) as e:
            vpsim.render(vol, ctx, **kwargs)
        assert e.value.status == "BadArgument" and e.value.code == code
        assert name in e.value.message
    with pytest.raises(vpsim.Error) as e:
        ctx.set_depth_tests("sometimes", "pass")
    assert e.value.code == "BadValue"


def test_crop_presets_and_cut_planes_are_accepted_and_refused_by_name():
    vol = vpsim.volume_from_array(sphere_array())
    ctx = context_for(vol)
    ctx.set_crop((0, 0, 0), (8, 8, 8), preset="cross")
    for _ in range(4):
        ctx.add_cut_plane((0, 0, 1, -8), thickness=2.0, falloff=1.0)
    with pytest.raises(vpsim.Error) as e:
        ctx.add_cut_plane((0, 0, 1, -8))
    assert e.value.code == "TooManyCutPlanes"
    ctx.clear_cut_planes()
    with pytest.raises(vpsim.Error) as e:
        ctx.add_cut_plane((0, 0, 0, 1))
    assert e.value.code == "BadCutPlane"


def test_context_yaml_round_trip_renders_the_same():
    vol = vpsim.Volume.phantom("shepp-logan", (24, 24, 24), bits=8)
    ctx = context_for(vol, azimuth=20, elevation=-30)
    ctx.set_blend("mip")
    ctx.set_crop((2, 2, 2), (20, 18, 21))
    text = ctx.to_yaml(vol)
    back = vpsim.context_from_yaml(text, vol)
    assert back.to_yaml(vol) == text
    a = vpsim.render(vol, ctx)["digest"]
    assert vpsim.render(vol, back)["digest"] == a
    # with_volume: a scene file `vpsim render` renders to the same digest.
    scene = BUILD / "python" / "roundtrip_scene.yaml"
    scene.write_text(ctx.to_yaml(vol, with_volume=True))
    exr = BUILD / "python" / "roundtrip_scene.exr"
    log = subprocess.run([str(BUILD / "vpsim"), "render", str(scene), "--mode", "functional",
                          "--no-png", "-o", str(exr)], check=True, capture_output=True,
                         text=True).stdout
    assert re.search(r"^digest (\w+)$", log, re.M).group(1) == a


def test_last_blend_is_set_by_name_and_round_trips():
    vol = vpsim.Volume.phantom("shepp-logan", (16, 16, 16), bits=8)
    ctx = context_for(vol)
    ctx.set_last_blend("back_to_front_unweighted")
    text = ctx.to_yaml(vol)
    assert "last_blend: back_to_front_unweighted\n" in text
    assert vpsim.context_from_yaml(text, vol).to_yaml(vol) == text
    with pytest.raises(vpsim.Error) as e:
        ctx.set_last_blend("sideways")
    assert e.value.code == "BadValue" and "front_to_back_unweighted" in str(e.value)


def test_readme_example_runs():
    """The README's Python example, extracted from README.md and run as it is."""
    readme = (ROOT / "README.md").read_text()
    m = re.search(r"<!-- python-example -->\n```python\n(.*?)```", readme, re.S)
    assert m, "README.md has no python example block"
    env = dict(os.environ)
    r = subprocess.run([sys.executable, "-c", m.group(1)], cwd=ROOT, env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "image (64, 64, 4)" in r.stdout, r.stdout
    assert "BadArgument" in r.stdout, r.stdout  # the refusal the example's comment names
