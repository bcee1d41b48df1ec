#!/usr/bin/python3
"""The issue-8 anchor: Open3D frame-to-frame point-to-plane ICP on a TUM sequence.

Each depth frame becomes a point cloud (pinhole intrinsics, 5000 units per
metre unless calibration.txt says otherwise), downsampled to 2 cm voxels with
normals; it is registered against the previous frame's cloud (5 cm maximum
correspondence distance, point-to-plane), starting from the previous motion
(constant velocity). The trajectory starts at the first ground-truth pose and
is written in the TUM format; travd's own scorer scores it
(`travd odometry SEQ --score TRAJ`). Prints the median milliseconds per frame
(cloud, downsampling, normals and ICP; not the PNG decoding).

Usage: /usr/bin/python3 odometry_open3d.py SEQ_DIR OUT_TRAJ [--max-frames N]
Needs Debian's python3-open3d (0.16); use /usr/bin/python3, not a pyenv one.
"""
import argparse
import os
import statistics
import time

import numpy as np
import open3d as o3d

VOXEL_M = 0.02
MAX_CORRESPONDENCE_M = 0.05


def read_pairs(path):
    rows = []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if fields and not fields[0].startswith("#"):
                rows.append(fields)
    return rows


def pose_matrix(fields):
    tx, ty, tz, qx, qy, qz, qw = map(float, fields)
    rotation = o3d.geometry.get_rotation_matrix_from_quaternion([qw, qx, qy, qz])
    m = np.eye(4)
    m[:3, :3] = rotation
    m[:3, 3] = [tx, ty, tz]
    return m


def tum_line(timestamp, m):
    q = quaternion_xyzw(m[:3, :3])
    t = m[:3, 3]
    return "%.6f %.7f %.7f %.7f %.9f %.9f %.9f %.9f" % (timestamp, t[0], t[1], t[2], *q)


def quaternion_xyzw(r):
    w = np.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    x = np.copysign(np.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2.0, r[2, 1] - r[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2.0, r[0, 2] - r[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2.0, r[1, 0] - r[0, 1])
    return x, y, z, w


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sequence")
    parser.add_argument("out")
    parser.add_argument("--max-frames", type=int, default=0)
    args = parser.parse_args()

    frames = read_pairs(os.path.join(args.sequence, "depth.txt"))
    if args.max_frames > 0:
        frames = frames[: args.max_frames]
    fx, fy, cx, cy, scale = 525.0, 525.0, 319.5, 239.5, 5000.0
    calibration = os.path.join(args.sequence, "calibration.txt")
    if os.path.exists(calibration):
        values = list(map(float, read_pairs(calibration)[0]))
        fx, fy, cx, cy = values[:4]
        scale = values[4] if len(values) > 4 else scale
    first = o3d.io.read_image(os.path.join(args.sequence, frames[0][1]))
    height, width = np.asarray(first).shape
    intrinsic = o3d.camera.PinholeCameraIntrinsic(width, height, fx, fy, cx, cy)

    pose = np.eye(4)
    truth = os.path.join(args.sequence, "groundtruth.txt")
    if os.path.exists(truth):
        rows = read_pairs(truth)
        t0 = float(frames[0][0])
        pose = pose_matrix(min(rows, key=lambda r: abs(float(r[0]) - t0))[1:])

    estimation = o3d.pipelines.registration.TransformationEstimationPointToPlane()
    criteria = o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=30)
    previous, velocity = None, np.eye(4)
    lines, ms = [], []
    for timestamp, path in frames:
        depth = o3d.io.read_image(os.path.join(args.sequence, path))
        start = time.perf_counter()
        cloud = o3d.geometry.PointCloud.create_from_depth_image(depth, intrinsic, depth_scale=scale, depth_trunc=5.0)
        cloud = cloud.voxel_down_sample(VOXEL_M)
        cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=2.5 * VOXEL_M, max_nn=30))
        if previous is not None:
            result = o3d.pipelines.registration.registration_icp(
                cloud, previous, MAX_CORRESPONDENCE_M, velocity, estimation, criteria)
            velocity = result.transformation  # current -> previous camera
            pose = pose @ velocity
            ms.append(1000.0 * (time.perf_counter() - start))
        previous = cloud
        lines.append(tum_line(float(timestamp), pose))
    with open(args.out, "w") as f:
        f.write("# Open3D %s frame-to-frame point-to-plane ICP, %.0f cm voxels, %.0f cm max correspondence\n"
                % (o3d.__version__, 100 * VOXEL_M, 100 * MAX_CORRESPONDENCE_M))
        f.write("\n".join(lines) + "\n")
    print("open3d: %d frames, median %.1f ms per frame (cloud + voxels + normals + ICP); wrote %s"
          % (len(lines), statistics.median(ms) if ms else 0.0, args.out))


if __name__ == "__main__":
    main()
