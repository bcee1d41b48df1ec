// The anchor side by side (issue 10): PCL's IntegralImageNormalEstimation and
// travd on the same real Kinect v1 frames (TUM fr1_xyz), in the same run, one
// thread. Prints the medians and the ratios the targets are stated in:
//   normals              PCL normals / travd normals           (target >= 20)
//   whole frame          PCL normals / travd frame             (target >= 12)
//   frame + odometry     PCL normals / travd frame + odometry  (target >= 8)
//
// PCL's settings are the ones the issue quotes: COVARIANCE_MATRIX, normal
// smoothing size 10, max depth change factor 0.02. PCL gets an organised
// cloud already built from the depth (not timed); travd's normals start from
// the depth image, as its normals stage does. travd's frame runs as the
// daemon's does with pose.source = "icp": Engine::compute_normals, the depth
// odometry tracking the frames in recorded order, Engine::label_and_fuse at
// the tracked pose. "whole frame" is that without the odometry's share.
//
// Usage: bench_pcl_anchor [SEQ_DIR] [--frames N] [--first I] [--rounds R]
// (defaults: the configured fr1_xyz, 60 frames from frame 200, 5 rounds; run
// it pinned: taskset -c 1). Without PCL (libpcl-dev) it times travd alone and
// says the anchor was skipped; without the data it says so; both exit 0.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "acquire/tum_sequence.hpp"
#include "app/timing.hpp"
#include "odometry/depth_odometry.hpp"
#include "pipeline/engine.hpp"

#if TRAVD_HAVE_PCL
#include <pcl/features/integral_image_normal.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#endif

namespace {

using travd::app::Clock;
using travd::app::median;
using travd::app::ms_between;

struct Options {
  std::string sequence_dir = TRAVD_TUM_FR1_XYZ_DIR;
  std::size_t frames = 60, first = 200, rounds = 5;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto number = [&] { return i + 1 < argc ? std::strtoul(argv[++i], nullptr, 10) : 0ul; };
    if (a == "--frames") {
      o.frames = number();
    } else if (a == "--first") {
      o.first = number();
    } else if (a == "--rounds") {
      o.rounds = number();
    } else {
      o.sequence_dir = a;
    }
  }
  return o;
}

// The map frame's vertical: fr1_xyz has no accelerometer.txt in the optical
// frame, only the Kinect's own readings, in axes (-x, -y, z) of the optical
// frame (README, Kinect calibration), so gravity = (ax, ay, -az). The first
// sample places the start; the odometry carries the rest.
std::optional<Eigen::Vector3d> first_gravity(const std::string& dir) {
  std::ifstream in(dir + "/accelerometer_kinect.txt");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double t = 0, ax = 0, ay = 0, az = 0;
    if (fields >> t >> ax >> ay >> az) return Eigen::Vector3d(ax, ay, -az);
  }
  return std::nullopt;
}

#if TRAVD_HAVE_PCL
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

Cloud::Ptr organised_cloud(const travd::DepthImage& depth, const travd::Intrinsics& k) {
  Cloud::Ptr cloud(new Cloud(static_cast<std::uint32_t>(depth.width_px), static_cast<std::uint32_t>(depth.height_px)));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < depth.height_px; ++v) {
    for (int u = 0; u < depth.width_px; ++u) {
      const auto i = static_cast<std::size_t>(v * depth.width_px + u);
      const float z = depth.depth_m[i];
      pcl::PointXYZ& p = (*cloud)[i];
      if (!(z > 0.0f)) {
        p.x = p.y = p.z = nan;
        continue;
      }
      p.x = static_cast<float>((u - k.cx_px) / k.fx_px) * z;
      p.y = static_cast<float>((v - k.cy_px) / k.fy_px) * z;
      p.z = z;
    }
  }
  cloud->is_dense = false;
  return cloud;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  if (!std::filesystem::exists(o.sequence_dir + "/depth.txt")) {
    std::printf("anchor: TUM fr1_xyz not found at %s: skipped (set -DTRAVD_TUM_FR1_XYZ_DIR=... or pass SEQ_DIR)\n",
                o.sequence_dir.c_str());
    return 0;
  }
  const travd::TumSequence sequence = travd::TumSequence::open(o.sequence_dir);
  const std::size_t first = std::min(o.first, sequence.size() - 1);
  const std::size_t count = std::min(o.frames, sequence.size() - first);
  std::vector<travd::DepthImage> depths(count);
  travd::TumSequence::LoadScratch raw;
  for (std::size_t i = 0; i < count; ++i) sequence.load_depth(first + i, depths[i], raw);
  const travd::Intrinsics& k = sequence.intrinsics();
  const auto gravity = first_gravity(o.sequence_dir);
  const travd::CameraToMap start =
      (gravity ? travd::camera_to_map_from_gravity(*gravity) : std::nullopt).value_or(travd::CameraToMap::Identity());

  travd::Engine engine(travd::EngineConfig{}, k);
  travd::DepthOdometry odometry(travd::OdometryConfig{}, k, start);
  std::vector<double> normals_ms, odometry_ms, frame_ms, frame_odometry_ms, pcl_ms;
#if TRAVD_HAVE_PCL
  std::vector<Cloud::Ptr> clouds;
  for (const auto& d : depths) clouds.push_back(organised_cloud(d, k));
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> pcl_normals;
  pcl_normals.setNormalEstimationMethod(pcl_normals.COVARIANCE_MATRIX);
  pcl_normals.setMaxDepthChangeFactor(0.02f);
  pcl_normals.setNormalSmoothingSize(10.0f);
  pcl::PointCloud<pcl::Normal> pcl_out;
#endif
  // Round 0 warms up (caches, the map's tiles, the odometry's model) and is not counted.
  for (std::size_t round = 0; round <= o.rounds; ++round) {
    odometry.reset(start);
    for (std::size_t i = 0; i < count; ++i) {
      travd::OdometryInput input;
      input.timestamp_s = sequence.frame(first + i).timestamp_s;
      const Clock::time_point t0 = Clock::now();
      const travd::NormalImage& normals = engine.compute_normals(depths[i]);
      const Clock::time_point t1 = Clock::now();
      const travd::OdometryResult pose = odometry.track(normals, input);
      const Clock::time_point t2 = Clock::now();
      (void)engine.label_and_fuse(pose.camera_to_map);
      const Clock::time_point t3 = Clock::now();
#if TRAVD_HAVE_PCL
      pcl_normals.setInputCloud(clouds[i]);
      pcl_normals.compute(pcl_out);
      const Clock::time_point t4 = Clock::now();
#endif
      if (round == 0) continue;
      normals_ms.push_back(ms_between(t0, t1));
      odometry_ms.push_back(ms_between(t1, t2));
      frame_ms.push_back(ms_between(t0, t1) + ms_between(t2, t3));
      frame_odometry_ms.push_back(ms_between(t0, t3));
#if TRAVD_HAVE_PCL
      pcl_ms.push_back(ms_between(t3, t4));
#endif
    }
  }
  const double normals = median(normals_ms), odom = median(odometry_ms);
  const double frame = median(frame_ms), frame_odom = median(frame_odometry_ms);
  std::printf("anchor: %zu real frames of %s from frame %zu, %zu rounds, medians over %zu frame-runs\n", count,
              o.sequence_dir.c_str(), first, o.rounds, normals_ms.size());
  const std::string normals_label =
      std::string("travd normals (") + engine.normals_kernel_name() + " build, from the depth image)";
  std::printf("  %-52s %9.3f ms\n", normals_label.c_str(), normals);
  std::printf("  %-52s %9.3f ms\n", "travd odometry (frames in recorded order)", odom);
  std::printf("  %-52s %9.3f ms\n", "travd whole frame (normals, grid, rules, labels, fuse)", frame);
  std::printf("  %-52s %9.3f ms\n", "travd whole frame + odometry", frame_odom);
#if TRAVD_HAVE_PCL
  const double pcl = median(pcl_ms);
  std::printf("  %-52s %9.3f ms\n", "PCL IntegralImageNormalEstimation (COVARIANCE_MATRIX)", pcl);
  std::printf("  ratios: normals %.1fx (target >= 20), whole frame %.1fx (>= 12), frame + odometry %.1fx (>= 8)\n",
              pcl / normals, pcl / frame, pcl / frame_odom);
  std::printf("anchor: pcl_normals_ms=%.3f travd_normals_ms=%.3f frame_ms=%.3f odometry_ms=%.3f "
              "frame_odometry_ms=%.3f normals_ratio=%.2f frame_ratio=%.2f frame_odometry_ratio=%.2f\n",
              pcl, normals, frame, odom, frame_odom, pcl / normals, pcl / frame, pcl / frame_odom);
#else
  std::printf("anchor: PCL not installed: skipped (apt-get install libpcl-dev, then reconfigure); travd alone: "
              "travd_normals_ms=%.3f frame_ms=%.3f odometry_ms=%.3f frame_odometry_ms=%.3f\n",
              normals, frame, odom, frame_odom);
#endif
  return 0;
}
