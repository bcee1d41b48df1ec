// The scalar reference of the cell keys (cell_keys.hpp has the formula).

#include "grid/cell_keys.hpp"

#include <cmath>

namespace travd::grid_detail {
namespace {

// floor() for |v| < 2^31 without a libm call: baseline x86-64 has no SSE4.1
// round instruction, and std::floor per coordinate dominated the grid build.
std::int32_t floor_to_int(float v) {
  const auto t = static_cast<std::int32_t>(v);  // truncates towards zero
  return t - static_cast<std::int32_t>(v < static_cast<float>(t));
}

// The footprint test of cell_keys.hpp, in its order of operations, for a
// point whose normal n is finite (the caller's normal_ok bit).
bool spans_rows(const KeyTransform& t, const float* p, const float* n) {
  const float along = n[0] * p[0] + (n[1] * p[1] + n[2] * p[2]);
  const float range2 = p[0] * p[0] + (p[1] * p[1] + p[2] * p[2]);
  return std::fabs(along) * t.skip_scale >= range2 * t.skip_min_rows;
}

}  // namespace

void cell_keys_scalar(const KeyTransform& t, const float* points, const float* normals, std::size_t count,
                      const std::uint64_t* skippable, const KeyBlock& out) {
  const auto& r = t.rotation;
  const bool skip = skippable != nullptr && t.skip_min_rows > 0.0f;
  for (std::size_t w = 0; w < (count + 63) / 64; ++w) out.has_cell[w] = out.normal_ok[w] = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const float* p = points + 3 * i;
    float q[3] = {p[0], p[1], p[2]};
    if (t.transform) {
      for (int a = 0; a < 3; ++a) q[a] = r[a][0] * p[0] + (r[a][1] * p[1] + r[a][2] * p[2]) + t.translation[a];
    }
    const float sx = q[0] * t.inv_cell, sy = q[1] * t.inv_cell, sz = q[2] * t.inv_cell;
    const float* n = normals + 3 * i;
    const bool normal_ok = std::isfinite(n[0]) && std::isfinite(n[1]) && std::isfinite(n[2]);
    const bool dropped = skip && normal_ok && ((skippable[i / 64] >> (i % 64)) & 1u) != 0 && spans_rows(t, p, n);
    if (std::fabs(sx) < kMaxIndexF && std::fabs(sy) < kMaxIndexF && std::fabs(sz) < kMaxIndexF && !dropped) {
      out.keys[i] = pack_cell_key(floor_to_int(sx), floor_to_int(sy), floor_to_int(sz));
      out.has_cell[i / 64] |= std::uint64_t{1} << (i % 64);
    } else {
      out.keys[i] = kNoCell;
    }
    if (normal_ok) out.normal_ok[i / 64] |= std::uint64_t{1} << (i % 64);
  }
}

}  // namespace travd::grid_detail
