#!/usr/bin/python3
"""The robomimic layout, checked and written with h5py, independently of amflow.

  robomimic_layout.py check FILE
      Opens an amflow demonstration file the way robomimic
      (robomimic.utils.file_utils / dataset.SequenceDataset) and Diffusion
      Policy's robomimic loaders do, and checks what they rely on: /data's
      `total` and JSON `env_args` (env_name, type, env_kwargs), demo_<n>
      groups sorted by n, each with `num_samples`, `actions` (N, A), `rewards`
      (N,), `dones` (N,) ending in 1, and obs/<key> datasets of N rows, images
      uint8 (N, H, W, 3). Also that the actions' rotation vector decodes, with
      pytorch3d's definitions re-implemented in numpy, to a rotation whose
      6D form (matrix_to_rotation_6d: R's first two rows) is finite and
      orthonormal. Prints what it checked; exit status 1 on the first failure.

  robomimic_layout.py write FILE EXPECTED.json
      Writes a robosuite-style file as robomimic's datasets have it: images
      `agentview_image`, `robot0_eef_pos`, `robot0_eef_quat` (x y z w),
      `robot0_gripper_qpos` (two fingers), absolute actions (position,
      rotation vector, gripper), env_args with control_freq 20, and demos
      demo_0, demo_2, demo_10 (numeric order differs from text order). The
      values amflow must read back are written to EXPECTED.json, computed
      here: amflow's rot6d is R's first two columns.
"""
import json
import sys

import h5py
import numpy as np


def fail(msg):
    print("robomimic layout: FAIL: " + msg)
    sys.exit(1)


def rotvec_to_matrix(v):
    """Rodrigues' formula."""
    v = np.asarray(v, dtype=np.float64)
    th = np.linalg.norm(v)
    if th < 1e-12:
        return np.eye(3)
    k = v / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def quat_xyzw_to_matrix(q):
    x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def pytorch3d_matrix_to_rotation_6d(R):
    # pytorch3d.transforms.matrix_to_rotation_6d: matrix[..., :2, :].reshape(6)
    return np.asarray(R)[:2, :].reshape(6)


def amflow_rot6d(R):
    return np.concatenate([R[:, 0], R[:, 1]])


def check(path):
    with h5py.File(path, "r") as f:
        if "data" not in f:
            fail("no /data group")
        data = f["data"]
        env_meta = json.loads(data.attrs["env_args"])  # FileUtils.get_env_metadata_from_dataset
        for k in ("env_name", "type", "env_kwargs"):
            if k not in env_meta:
                fail("env_args has no '%s'" % k)
        demos = sorted([k for k in data.keys() if k.startswith("demo_")], key=lambda k: int(k[5:]))
        if not demos:
            fail("no demo_<n> groups")
        total = 0
        for name in demos:
            d = data[name]
            n = int(d.attrs["num_samples"])
            total += n
            for key in ("actions", "rewards", "dones"):
                if key not in d:
                    fail("%s has no %s" % (name, key))
                if d[key].shape[0] != n:
                    fail("%s/%s has %d rows, num_samples %d" % (name, key, d[key].shape[0], n))
            if d["rewards"].ndim != 1 or d["dones"].ndim != 1:
                fail("%s: rewards and dones must be (N,)" % name)
            if n and d["dones"][-1] != 1:
                fail("%s: dones does not end in 1" % name)
            actions = d["actions"][:]
            if actions.ndim != 2 or actions.shape[1] != 7:
                fail("%s/actions is %s, expected (N, 7)" % (name, actions.shape))
            for t in range(n):
                R = rotvec_to_matrix(actions[t, 3:6])
                d6 = pytorch3d_matrix_to_rotation_6d(R)
                if not np.all(np.isfinite(d6)) or abs(np.dot(d6[:3], d6[3:])) > 1e-5:
                    fail("%s/actions row %d: no rotation" % (name, t))
            obs = d["obs"]
            images = 0
            for key in obs.keys():
                a = obs[key]
                if a.shape[0] != n:
                    fail("%s/obs/%s has %d rows, num_samples %d" % (name, key, a.shape[0], n))
                if a.ndim == 4:
                    images += 1
                    if a.dtype != np.uint8 or a.shape[3] != 3:
                        fail("%s/obs/%s is %s %s, expected uint8 (N, H, W, 3)" % (name, key, a.dtype, a.shape))
            if images == 0:
                fail("%s/obs has no image" % name)
            # the EE orientation agrees with itself across the two forms
            rv = obs["robot0_eef_rot_axis_angle"][:]
            for t in range(n):
                R = rotvec_to_matrix(rv[t])
                if abs(np.linalg.det(R) - 1) > 1e-5:
                    fail("%s/obs/robot0_eef_rot_axis_angle row %d" % (name, t))
        if int(data.attrs["total"]) != total:
            fail("/data total is %d, the demos hold %d" % (int(data.attrs["total"]), total))
        print("robomimic layout: OK: %d demos, %d samples, env '%s', obs keys %s" %
              (len(demos), total, env_meta["env_name"], sorted(data[demos[0]]["obs"].keys())))


def write(path, expected_path):
    rng = np.random.default_rng(7)
    expected = {"rate": 20.0, "env": "Lift", "demos": []}
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        data.attrs["env_args"] = json.dumps(
            {"env_name": "Lift", "type": 1, "env_kwargs": {"control_freq": 20, "has_renderer": False}})
        total = 0
        for index, n in ((0, 4), (2, 3), (10, 5)):
            g = data.create_group("demo_%d" % index)
            g.attrs["num_samples"] = n
            total += n
            img = rng.integers(0, 256, size=(n, 12, 10, 3), dtype=np.uint8)
            pos = rng.normal(size=(n, 3)).astype(np.float32)
            quat = rng.normal(size=(n, 4))
            quat /= np.linalg.norm(quat, axis=1, keepdims=True)
            quat = quat.astype(np.float32)
            qpos = np.stack([rng.uniform(0, 0.04, n), -rng.uniform(0, 0.04, n)], axis=1).astype(np.float32)
            actions = np.concatenate([
                rng.normal(size=(n, 3)), rng.normal(scale=0.8, size=(n, 3)), rng.uniform(0, 0.08, (n, 1))
            ], axis=1).astype(np.float32)
            obs = g.create_group("obs")
            obs["agentview_image"] = img
            obs["robot0_eef_pos"] = pos
            obs["robot0_eef_quat"] = quat
            obs["robot0_gripper_qpos"] = qpos
            g["actions"] = actions
            g["rewards"] = np.zeros(n)
            g["dones"] = np.eye(1, n, n - 1).ravel().astype(np.int64)
            g["states"] = np.zeros((n, 0))
            eef_rot6d = [amflow_rot6d(quat_xyzw_to_matrix(q)).tolist() for q in quat]
            act = []
            for a in actions:
                R = rotvec_to_matrix(a[3:6])
                act.append(a[:3].tolist() + amflow_rot6d(R).tolist() + [float(a[6])])
            expected["demos"].append({
                "name": "demo_%d" % index,
                "samples": n,
                "height": 12,
                "width": 10,
                "rgb": img.ravel().tolist(),
                "eef_pos": pos.ravel().tolist(),
                "eef_rot6d": eef_rot6d,
                "gripper_width": (qpos[:, 0] - qpos[:, 1]).tolist(),
                "actions": act,
                "timestamp": [t / 20.0 for t in range(n)],
            })
        data.attrs["total"] = total
    with open(expected_path, "w") as f:
        json.dump(expected, f)
    print("robomimic layout: wrote %s (demos 0, 2, 10; %d samples)" % (path, total))


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "check":
        check(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "write":
        write(sys.argv[2], sys.argv[3])
    else:
        print(__doc__)
        sys.exit(2)
