#include "sim/random_objects.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/angles.hpp"

namespace travd::sim {
namespace {

double uniform(SimRandom& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform01(); }
int uniform_int(SimRandom& rng, int lo, int hi) {  // inclusive
  return std::min(hi, lo + static_cast<int>(rng.uniform01() * (hi - lo + 1)));
}
double tan_deg(double deg) { return std::tan(travd::radians_from_degrees(deg)); }

// Heights below this are no box (a step or fill that reaches the floor).
constexpr double kMinBoxM = 1e-3;

struct Builder {
  const ObjectFrame& f;
  const ObjectContext& c;
  BuiltObject out;

  void footprint(double u0, double u1, double v0, double v1) { f.rect(u0, u1, v0, v1, out.placed.min_xy_m, out.placed.max_xy_m); }
  // A box from the floor up to top_m above the slab (negative: below it).
  void block(double u0, double u1, double v0, double v1, double top_m) {
    if (c.base_z_m + top_m > kMinBoxM) out.boxes.push_back(f.box(u0, u1, v0, v1, 0.0, c.base_z_m + top_m));
  }
  // A solid block centred across the drive direction, its depth, width and
  // top drawn in that order from the given ranges, and its footprint.
  void solid(SimRandom& rng, double d0, double d1, double w0, double w1, double top0, double top1) {
    const double d = uniform(rng, d0, d1), w = uniform(rng, w0, w1);
    block(0, d, -w / 2, w / 2, uniform(rng, top0, top1));
    footprint(0, d, -w / 2, w / 2);
  }
  void hole(double u0, double u1, double v0, double v1) {
    PlacedObject h{out.placed.kind, {}, {}};
    f.rect(u0, u1, v0, v1, h.min_xy_m, h.max_xy_m);
    out.holes.push_back(h);
  }
};

void build(Builder& b, ObjectKind kind, SimRandom& rng) {
  const double base = b.c.base_z_m;
  switch (kind) {
    case ObjectKind::kBox: {
      b.solid(rng, 0.2, 0.6, 0.2, 0.6, 0.15, 0.8);
      break;
    }
    case ObjectKind::kCurb: {
      b.solid(rng, 0.1, 0.3, 0.6, 1.5, 0.05, 0.20);
      break;
    }
    case ObjectKind::kRamp: {
      const double slope = tan_deg(uniform(rng, 5.0, 30.0));
      const double length = std::min(1.5, uniform(rng, 0.10, 0.30) / slope);
      const double rise = length * slope, landing = uniform(rng, 0.3, 0.6), w = uniform(rng, 0.5, 1.0);
      Ramp r;
      b.f.rect(0, length, -w / 2, w / 2, r.min_xy_m, r.max_xy_m);
      r.axis = b.f.axis == 0 ? RampAxis::kX : RampAxis::kY;
      // Rising away from the drive: the low end is the near edge.
      r.start_height_m = b.f.sign > 0 ? base : base + rise;
      r.end_height_m = b.f.sign > 0 ? base + rise : base;
      b.out.ramps.push_back(r);
      b.block(length, length + landing, -w / 2, w / 2, rise);
      b.footprint(0, length + landing, -w / 2, w / 2);
      break;
    }
    case ObjectKind::kDitch: {
      const double d = uniform(rng, 0.15, 0.5), w = uniform(rng, 0.6, 1.5);
      const double depth = std::min(base, uniform(rng, 0.05, base + 0.1));  // a share reach the floor
      b.hole(0, d, -w / 2, w / 2);
      b.block(0, d, -w / 2, w / 2, -depth);
      b.footprint(0, d, -w / 2, w / 2);
      break;
    }
    case ObjectKind::kStairsUp: {
      const int n = uniform_int(rng, 2, 4);
      const double rise = uniform(rng, 0.08, 0.18), tread = uniform(rng, 0.25, 0.35);
      const double landing = uniform(rng, 0.2, 0.4), w = uniform(rng, 0.6, 1.0);
      for (int k = 1; k <= n; ++k) {
        b.block((k - 1) * tread, k * tread + (k == n ? landing : 0.0), -w / 2, w / 2, k * rise);
      }
      b.footprint(0, n * tread + landing, -w / 2, w / 2);
      break;
    }
    case ObjectKind::kStairsDown: {
      const double rise = uniform(rng, 0.10, 0.18), tread = uniform(rng, 0.25, 0.35);
      const int n = std::clamp(uniform_int(rng, 2, 3), 1, static_cast<int>(std::floor(base / rise + 1e-9)));
      const double landing = uniform(rng, 0.3, 0.5), w = uniform(rng, 0.6, 1.0);
      const double end = (n - 1) * tread + landing;
      b.hole(0, end, -w / 2, w / 2);
      for (int k = 1; k <= n; ++k) {  // tread k at -k rise; the last one is the bottom landing
        b.block((k - 1) * tread, k == n ? end : k * tread, -w / 2, w / 2, -k * rise);
      }
      b.footprint(0, end, -w / 2, w / 2);
      break;
    }
    case ObjectKind::kTable: {
      const double d = uniform(rng, 0.5, 0.9), w = uniform(rng, 0.6, 1.2);
      const double top = uniform(rng, 0.7, 0.9), under = top - uniform(rng, 0.03, 0.05), leg = 0.05;
      b.out.overhangs.push_back(b.f.box(0, d, -w / 2, w / 2, base + under, base + top));
      for (const double u : {0.0, d - leg}) {
        for (const double v : {-w / 2, w / 2 - leg}) b.block(u, u + leg, v, v + leg, under);
      }
      b.footprint(0, d, -w / 2, w / 2);
      break;
    }
    case ObjectKind::kCounter: {
      b.solid(rng, 0.5, 0.7, 0.8, 2.0, 0.7, 0.9);
      break;
    }
    case ObjectKind::kNarrowGap: {
      const double d = uniform(rng, 0.15, 0.3), gap = uniform(rng, 0.12, 0.35), h = uniform(rng, 0.4, 1.0);
      const double w1 = uniform(rng, 0.4, 0.8), w2 = uniform(rng, 0.4, 0.8);
      b.block(0, d, -gap / 2 - w1, -gap / 2, h);
      b.block(0, d, gap / 2, gap / 2 + w2, h);
      b.footprint(0, d, -gap / 2 - w1, gap / 2 + w2);
      break;
    }
    case ObjectKind::kLowNiche: {
      const double rw = uniform(rng, 0.5, 0.9), rd = uniform(rng, 0.4, 0.7), side = uniform(rng, 0.2, 0.4);
      constexpr double kBack = 0.2;
      const double under = b.c.camera_above_base_m + uniform(rng, 0.05, 0.15);
      const double bench = under - uniform(rng, 0.25, 0.45), top = under + uniform(rng, 0.3, 0.6);
      b.block(0, rd + kBack, -rw / 2 - side, -rw / 2, top);
      b.block(0, rd + kBack, rw / 2, rw / 2 + side, top);
      b.block(rd, rd + kBack, -rw / 2, rw / 2, top);
      b.block(0, rd, -rw / 2, rw / 2, bench);
      b.out.overhangs.push_back(b.f.box(0, rd, -rw / 2, rw / 2, base + under, base + top));
      b.footprint(0, rd + kBack, -rw / 2 - side, rw / 2 + side);
      break;
    }
    case ObjectKind::kRoughFloor: {
      // Tiles laid like bricks (every other row shifted by half a tile), all
      // present: the truth's risers then meet in T junctions only, which the
      // slope rule's opening removes as the Kinect would never resolve them;
      // a grid's four-way junctions survive the opening as 5-cell crosses.
      const double tile = uniform(rng, 0.12, 0.2);
      const int nu = uniform_int(rng, 4, 7), nv = uniform_int(rng, 4, 7);
      for (int j = 0; j < nv; ++j) {
        const double v0 = (j - nv / 2.0) * tile, shift = (j % 2) * tile / 2;
        for (int i = 0; i <= nu; ++i) {
          const double u0 = std::max(0.0, i * tile - shift), u1 = std::min(nu * tile, (i + 1) * tile - shift);
          const double height = uniform(rng, 0.005, 0.02);
          if (u1 > u0 + 1e-9) b.block(u0, u1, v0, v0 + tile, height);
        }
      }
      b.footprint(0, nu * tile, -nv / 2.0 * tile, nv / 2.0 * tile);
      break;
    }
  }
}

}  // namespace

void ObjectFrame::rect(double u0, double u1, double v0, double v1, Eigen::Vector2d& min_m,
                       Eigen::Vector2d& max_m) const {
  const int other = 1 - axis;
  const double a = anchor_m[axis] + sign * u0, b = anchor_m[axis] + sign * u1;
  min_m[axis] = std::min(a, b);
  max_m[axis] = std::max(a, b);
  min_m[other] = anchor_m[other] + v0;
  max_m[other] = anchor_m[other] + v1;
}

Box ObjectFrame::box(double u0, double u1, double v0, double v1, double z0, double z1) const {
  Eigen::Vector2d lo, hi;
  rect(u0, u1, v0, v1, lo, hi);
  return Box{Eigen::Vector3d(lo.x(), lo.y(), z0), Eigen::Vector3d(hi.x(), hi.y(), z1)};
}

BuiltObject build_object(ObjectKind kind, const ObjectFrame& frame, const ObjectContext& context, SimRandom& rng) {
  Builder b{frame, context, {}};
  b.out.placed.kind = kind;
  build(b, kind, rng);
  return std::move(b.out);
}

}  // namespace travd::sim
