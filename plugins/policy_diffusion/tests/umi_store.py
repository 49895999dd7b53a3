#!/usr/bin/python3
"""A UMI replay buffer written by independent tools, for amflow's importer.

    umi_store.py OUT.zarr EXPECTED.json [--zip OUT.zarr.zip] [--lossy]

Lays the store out as UMI's released datasets are (its replay buffer:
`data/camera0_rgb` uint8 (N, H, W, 3) with one JPEG-XL image per chunk,
`data/robot0_eef_pos`, `data/robot0_eef_rot_axis_angle`,
`data/robot0_gripper_width`, `data/robot0_demo_start_pose`,
`data/robot0_demo_end_pose`, `meta/episode_ends`), with python3-zarr and
numcodecs' Blosc (lz4) for the arrays and libjxl's `cjxl` for the images
(lossless unless --lossy; zarr's "imagecodecs_jpegxl" codec id, as UMI's
imagecodecs registers it). Two episodes at 60 Hz. `--zip` also writes the
store as a zip (zarr's ZipStore layout: the keys at the zip's root, stored).
EXPECTED.json holds the values: every array, and the frames as cjxl's own
decoder `djxl` gives them back.
"""
import json
import os
import subprocess
import sys
import tempfile
import zipfile

import numcodecs
import numpy as np
import zarr


def write_ppm(path, img):
    h, w, _ = img.shape
    with open(path, "wb") as f:
        f.write(b"P6\n%d %d\n255\n" % (w, h))
        f.write(img.astype(np.uint8).tobytes())


def read_ppm(path):
    with open(path, "rb") as f:
        data = f.read()
    # P6\nW H\n255\n then the bytes
    parts = data.split(b"\n", 3)
    w, h = (int(v) for v in parts[1].split())
    return np.frombuffer(parts[3], dtype=np.uint8).reshape(h, w, 3)


def main():
    args = [a for a in sys.argv[1:]]
    lossy = "--lossy" in args
    if lossy:
        args.remove("--lossy")
    zip_path = None
    if "--zip" in args:
        i = args.index("--zip")
        zip_path = args[i + 1]
        del args[i:i + 2]
    if len(args) != 2:
        sys.exit(__doc__)
    out, expected_path = args
    rng = np.random.default_rng(3)
    lengths = [7, 5]
    n = sum(lengths)
    H, W = 24, 32
    # smooth images (a gradient and a moving disc), as a camera gives
    yy, xx = np.mgrid[0:H, 0:W]
    frames = []
    for t in range(n):
        img = np.zeros((H, W, 3), dtype=np.float64)
        img[..., 0] = 255 * xx / W
        img[..., 1] = 255 * yy / H
        cx, cy = 5 + 2 * t, 12
        img[..., 2] = 255 * (((xx - cx) ** 2 + (yy - cy) ** 2) < 30)
        frames.append(np.clip(img + rng.integers(0, 8, img.shape), 0, 255).astype(np.uint8))
    frames = np.stack(frames)
    pos = rng.normal(scale=0.3, size=(n, 3)).astype(np.float32)
    rot = rng.normal(scale=0.7, size=(n, 3)).astype(np.float32)
    width = rng.uniform(0.0, 0.08, size=(n, 1)).astype(np.float32)
    ends = np.cumsum(lengths).astype(np.int64)

    root = zarr.open_group(zarr.DirectoryStore(out), mode="w")
    data = root.create_group("data")
    meta = root.create_group("meta")
    blosc = numcodecs.Blosc(cname="lz4", clevel=5, shuffle=numcodecs.Blosc.NOSHUFFLE)
    data.create_dataset("robot0_eef_pos", data=pos, chunks=(4, 3), compressor=blosc)
    data.create_dataset("robot0_eef_rot_axis_angle", data=rot, chunks=(4, 3), compressor=blosc)
    data.create_dataset("robot0_gripper_width", data=width, chunks=(n, 1), compressor=blosc)
    start = np.concatenate([pos, rot], axis=1).astype(np.float64)
    data.create_dataset("robot0_demo_start_pose", data=start, chunks=(n, 6), compressor=blosc)
    data.create_dataset("robot0_demo_end_pose", data=start, chunks=(n, 6), compressor=blosc)
    meta.create_dataset("episode_ends", data=ends, chunks=(2,), compressor=None)
    # The images: an array whose chunks are JPEG-XL files made by cjxl.
    cam = data.create_dataset("camera0_rgb", shape=frames.shape, chunks=(1, H, W, 3),
                              dtype="uint8", compressor=None)
    zarray = os.path.join(out, "data", "camera0_rgb", ".zarray")
    with open(zarray) as f:
        spec = json.load(f)
    spec["compressor"] = {"id": "imagecodecs_jpegxl", "level": None if not lossy else 90,
                          "effort": None, "distance": None, "lossless": not lossy,
                          "decodingspeed": None, "photometric": None, "planar": None,
                          "usecontainer": None, "index": None, "keeporientation": None,
                          "numthreads": None}
    with open(zarray, "w") as f:
        json.dump(spec, f, indent=4)
    decoded = []
    with tempfile.TemporaryDirectory() as tmp:
        for t in range(n):
            ppm = os.path.join(tmp, "f.ppm")
            jxl = os.path.join(out, "data", "camera0_rgb", "%d.0.0.0" % t)
            write_ppm(ppm, frames[t])
            quality = ["-d", "1.0"] if lossy else ["-d", "0"]
            subprocess.run(["cjxl", ppm, jxl] + quality + ["--quiet"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            back = os.path.join(tmp, "b.ppm")
            subprocess.run(["djxl", jxl, back, "--quiet"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            decoded.append(read_ppm(back))
    del cam
    decoded = np.stack(decoded)
    if not lossy:
        assert (decoded == frames).all(), "cjxl -d 0 is not lossless"
    if zip_path:
        with zipfile.ZipFile(zip_path, "w", compression=zipfile.ZIP_STORED) as z:
            for dirpath, _, files in os.walk(out):
                for name in files:
                    full = os.path.join(dirpath, name)
                    z.write(full, os.path.relpath(full, out))
    # Read back with zarr itself (what UMI's loader sees), images excepted.
    check = zarr.open_group(zarr.DirectoryStore(out), mode="r")
    assert (check["data/robot0_eef_pos"][:] == pos).all()
    expected = {
        "rate_hz": 60.0, "episode_ends": ends.tolist(), "height": H, "width": W,
        "eef_pos": pos.tolist(), "eef_rot_axis_angle": rot.tolist(),
        "gripper_width": width[:, 0].tolist(), "frames": decoded.reshape(n, -1).tolist(),
        "lossy": lossy,
    }
    with open(expected_path, "w") as f:
        json.dump(expected, f)
    print("umi store: wrote %s (%d samples in %d episodes, %dx%d images, %s)" %
          (out, n, len(lengths), W, H, "lossy" if lossy else "lossless"))


if __name__ == "__main__":
    main()
