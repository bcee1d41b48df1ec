#include "sim/random_scene.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/random_objects.hpp"

namespace travd::sim {
namespace {

constexpr double kBaseZM = 0.40;      // deep enough for a ditch to the floor and 2-3 steps down
constexpr double kSlabMarginM = 7.0;  // beyond any ray that can still give a valid depth
constexpr int kDefaultFrames = 300;   // 10 s at 0.3 m/s and 30 Hz
constexpr int kAttemptsPerObject = 40;

double uniform(SimRandom& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform01(); }

struct Rect {
  Eigen::Vector2d min_m, max_m;
};

double distance_to_rect(const Eigen::Vector2d& p, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  return (p - p.cwiseMax(lo).cwiseMin(hi)).norm();
}

bool overlaps(const PlacedObject& a, const PlacedObject& b, double gap_m) {
  return (a.min_xy_m.array() < b.max_xy_m.array() + gap_m).all() &&
         (b.min_xy_m.array() < a.max_xy_m.array() + gap_m).all();
}

// A straight start, a turn of 40-100 deg either way, a straight, and half the
// time a turn back; straight after the segments.
void random_drive(SimRandom& rng, TrajectoryConfig& t) {
  t.start_heading_deg = uniform(rng, 0.0, 360.0);
  const double sign = rng.uniform01() < 0.5 ? -1.0 : 1.0;
  const double rate = uniform(rng, 10.0, 25.0);
  t.segments.push_back({uniform(rng, 1.0, 2.5), 0.0});
  t.segments.push_back({uniform(rng, 40.0, 100.0) / rate, sign * rate});
  t.segments.push_back({uniform(rng, 1.0, 2.5), 0.0});
  if (rng.uniform01() < 0.5) t.segments.push_back({uniform(rng, 30.0, 80.0) / rate, -sign * rate});
  t.turn_rate_deg_s = 0.0;
  t.ground_z_m = kBaseZM;
  t.camera_height_m = uniform(rng, 0.55, 0.95);
  t.camera_pitch_down_deg = uniform(rng, 20.0, 30.0);
}

// The slab over region minus the holes, as boxes: the region is cut into
// strips at every hole's x edges, and each strip into the y intervals that no
// hole overlapping the strip covers.
void add_slab(const Rect& region, const std::vector<PlacedObject>& holes, std::vector<Box>& boxes) {
  std::vector<double> xs = {region.min_m.x(), region.max_m.x()};
  for (const PlacedObject& h : holes) {
    xs.push_back(h.min_xy_m.x());
    xs.push_back(h.max_xy_m.x());
  }
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    const double mid = 0.5 * (xs[i] + xs[i + 1]);
    std::vector<std::pair<double, double>> cuts;
    for (const PlacedObject& h : holes) {
      if (h.min_xy_m.x() < mid && mid < h.max_xy_m.x()) cuts.emplace_back(h.min_xy_m.y(), h.max_xy_m.y());
    }
    std::sort(cuts.begin(), cuts.end());
    double y = region.min_m.y();
    cuts.emplace_back(region.max_m.y(), region.max_m.y());
    for (const auto& [lo, hi] : cuts) {
      if (lo > y) boxes.push_back(Box{Eigen::Vector3d(xs[i], y, 0.0), Eigen::Vector3d(xs[i + 1], lo, kBaseZM)});
      y = std::max(y, hi);
    }
  }
}

}  // namespace

const char* object_kind_name(ObjectKind kind) {
  static constexpr const char* kNames[kObjectKindCount] = {"box",   "curb",    "ramp",       "ditch",
                                                          "stairs_up", "stairs_down", "table", "counter",
                                                          "narrow_gap", "low_niche",   "rough_floor"};
  return kNames[static_cast<int>(kind)];
}

RandomScene make_random_scene(std::uint64_t seed) {
  SimRandom rng = SimRandom::for_stream(seed, 0x5CE7E, 0);
  RandomScene out;
  out.base_z_m = kBaseZM;
  SceneSetup& s = out.setup;
  s.scene.name = "random-" + std::to_string(seed);
  s.default_frames = kDefaultFrames;
  random_drive(rng, s.trajectory);
  const ObjectContext context{kBaseZM, s.trajectory.camera_height_m};

  std::vector<double> headings;
  for (int f = 0; f < kDefaultFrames; ++f) {
    const TrajectorySample p = trajectory_at(s.trajectory, frame_elapsed_s(s.trajectory, f));
    out.drive.push_back(p.camera_to_world.translation().head<2>());
    const Eigen::Vector3d forward = p.camera_to_world.linear().col(2);
    headings.push_back(std::atan2(forward.y(), forward.x()));
  }
  const double length_m = s.trajectory.speed_mps * frame_elapsed_s(s.trajectory, kDefaultFrames - 1);

  // Every kind once, in a random order, then three more of any kind.
  std::vector<ObjectKind> kinds;
  for (int k = 0; k < kObjectKindCount; ++k) kinds.push_back(static_cast<ObjectKind>(k));
  for (std::size_t i = kinds.size(); i > 1; --i) {
    std::swap(kinds[i - 1], kinds[static_cast<std::size_t>(rng.uniform01() * static_cast<double>(i))]);
  }
  for (int extra = 0; extra < 3; ++extra) {
    kinds.push_back(static_cast<ObjectKind>(static_cast<int>(rng.uniform01() * kObjectKindCount)));
  }

  std::vector<PlacedObject> holes;
  std::vector<Box> object_boxes;
  for (const ObjectKind kind : kinds) {
    for (int attempt = 0; attempt < kAttemptsPerObject; ++attempt) {
      // A station along the drive or up to 1.5 m beyond its end (still in view).
      const double station_m = uniform(rng, 0.1, 1.0) * (length_m + 1.5);
      const auto frame = static_cast<std::size_t>(
          std::min(station_m / length_m, 1.0) * static_cast<double>(kDefaultFrames - 1));
      const double h = headings[frame];
      const Eigen::Vector2d forward(std::cos(h), std::sin(h));
      const Eigen::Vector2d left(-forward.y(), forward.x());
      const double side = rng.uniform01() < 0.5 ? -1.0 : 1.0;
      const Eigen::Vector2d on_drive = out.drive[frame] + std::max(0.0, station_m - length_m) * forward;
      const Eigen::Vector2d away = side * left;
      ObjectFrame object_frame;
      object_frame.anchor_m = on_drive + (kCorridorHalfWidthM + uniform(rng, 0.05, 1.2)) * away;
      object_frame.axis = std::abs(away.x()) >= std::abs(away.y()) ? 0 : 1;
      object_frame.sign = away[object_frame.axis] >= 0.0 ? 1.0 : -1.0;
      BuiltObject built = build_object(kind, object_frame, context, rng);
      const PlacedObject& p = built.placed;
      const bool clear_of_drive = std::all_of(out.drive.begin(), out.drive.end(), [&](const Eigen::Vector2d& q) {
        return distance_to_rect(q, p.min_xy_m, p.max_xy_m) >= kCorridorHalfWidthM;
      });
      const bool clear_of_others = std::none_of(out.objects.begin(), out.objects.end(),
                                                [&](const PlacedObject& o) { return overlaps(o, p, kObjectGapM); });
      if (!clear_of_drive || !clear_of_others) continue;
      out.objects.push_back(p);
      holes.insert(holes.end(), built.holes.begin(), built.holes.end());
      object_boxes.insert(object_boxes.end(), built.boxes.begin(), built.boxes.end());
      s.scene.ramps.insert(s.scene.ramps.end(), built.ramps.begin(), built.ramps.end());
      s.scene.overhangs.insert(s.scene.overhangs.end(), built.overhangs.begin(), built.overhangs.end());
      break;
    }
  }

  Rect region{out.drive.front(), out.drive.front()};
  for (const Eigen::Vector2d& q : out.drive) {
    region.min_m = region.min_m.cwiseMin(q);
    region.max_m = region.max_m.cwiseMax(q);
  }
  region.min_m.array() -= kSlabMarginM;
  region.max_m.array() += kSlabMarginM;
  add_slab(region, holes, s.scene.boxes);
  s.scene.boxes.insert(s.scene.boxes.end(), object_boxes.begin(), object_boxes.end());

  s.description = "random scene, layout seed " + std::to_string(seed) + ":";
  for (const PlacedObject& o : out.objects) s.description += std::string(" ") + object_kind_name(o.kind);
  return out;
}

}  // namespace travd::sim
