#include "fuse/traversability_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace travd {
namespace {

float logit(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

std::uint64_t tile_key(std::int32_t tx, std::int32_t ty) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(tx)) << 32) | static_cast<std::uint32_t>(ty);
}

// A cheap, well-mixing hash (splitmix64 finaliser): tile keys are small,
// clustered integers, which would collide badly without mixing.
std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

}  // namespace

double inverse_sensor_model(Traversability label, double range_m) {
  const double a = label == Traversability::kNonTraversable ? 1.0 : 0.0;
  return 0.5 + (2.0 * a - 1.0) / (2.0 + range_m * range_m);
}

TraversabilityMap::TraversabilityMap(const FuseConfig& config, double cell_m, const StepLimits& limits)
    : config_(config),
      cell_m_(cell_m),
      min_log_odds_(logit(config.min_probability)),
      max_log_odds_(logit(config.max_probability)),
      unknown_log_odds_(logit(0.5 + config.unknown_band)),
      max_step_m_(static_cast<float>(limits.max_step_m)) {
  if (!(cell_m > 0.0)) throw std::invalid_argument("fuse: cell_m must be positive");
  if (!(limits.max_step_m > 0.0 && limits.step_radius_m >= 0.0 && limits.step_radius_m / cell_m <= 127.0)) {
    throw std::invalid_argument("fuse: need max_step_m > 0 and 0 <= step_radius_m <= 127 cells");
  }
  step_disc_ = disc_offsets(limits.step_radius_m / cell_m);
  reach_cells_ = static_cast<int>(std::floor(limits.step_radius_m / cell_m + 1e-9));
  if (!(config.min_probability > 0.0 && config.min_probability < 0.5 && config.max_probability > 0.5 &&
        config.max_probability < 1.0)) {
    throw std::invalid_argument("fuse: need 0 < min_probability < 0.5 < max_probability < 1");
  }
  if (!(config.unknown_band >= 0.0 && config.unknown_band < 0.5)) {
    throw std::invalid_argument("fuse: unknown_band must be in [0, 0.5)");
  }
  rehash(16);
}

void TraversabilityMap::reserve_tiles(std::size_t tiles) {
  tiles_.reserve(tiles);
  std::size_t slots = 16;
  while (slots < 2 * tiles) slots <<= 1;
  if (slots > slots_.size()) rehash(slots);
}

void TraversabilityMap::clear() {
  tiles_.clear();
  std::fill(slots_.begin(), slots_.end(), -1);
  bounds_ = MapBounds{};
  observed_cells_ = 0;
}

void TraversabilityMap::rehash(std::size_t slots) {
  slots_.assign(slots, -1);
  const std::size_t mask = slots - 1;
  for (std::size_t t = 0; t < tiles_.size(); ++t) {
    std::size_t s = mix(tile_key(tiles_[t].tx, tiles_[t].ty)) & mask;
    while (slots_[s] >= 0) s = (s + 1) & mask;
    slots_[s] = static_cast<std::int32_t>(t);
  }
}

std::int64_t TraversabilityMap::find_tile(std::int32_t tx, std::int32_t ty) const {
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t s = mix(tile_key(tx, ty)) & mask;; s = (s + 1) & mask) {
    const std::int32_t t = slots_[s];
    if (t < 0) return -1;
    const Tile& tile = tiles_[static_cast<std::size_t>(t)];
    if (tile.tx == tx && tile.ty == ty) return t;
  }
}

std::int64_t TraversabilityMap::find_or_add_tile(std::int32_t tx, std::int32_t ty) {
  if (const std::int64_t t = find_tile(tx, ty); t >= 0) return t;
  // Keep the table at most half full so probes stay short.
  if (2 * (tiles_.size() + 1) > slots_.size()) rehash(slots_.size() * 2);
  tiles_.emplace_back();
  tiles_.back().tx = tx;
  tiles_.back().ty = ty;
  const auto t = static_cast<std::int32_t>(tiles_.size() - 1);
  const std::size_t mask = slots_.size() - 1;
  std::size_t s = mix(tile_key(tx, ty)) & mask;
  while (slots_[s] >= 0) s = (s + 1) & mask;
  slots_[s] = t;
  return t;
}

MapCell& TraversabilityMap::touch(std::int32_t ix, std::int32_t iy) {
  const std::int32_t tx = ix >> kTileShift, ty = iy >> kTileShift;
  Tile& tile = tiles_[static_cast<std::size_t>(find_or_add_tile(tx, ty))];
  MapCell& cell = tile.cells[((iy & (kTileCells - 1)) << kTileShift) | (ix & (kTileCells - 1))];
  if (cell.observations < std::numeric_limits<std::uint32_t>::max()) ++cell.observations;
  if (cell.observations == 1) {
    ++observed_cells_;
    if (bounds_.empty()) {
      bounds_ = MapBounds{ix, iy, ix, iy};
    } else {
      bounds_.min_ix = std::min(bounds_.min_ix, ix);
      bounds_.min_iy = std::min(bounds_.min_iy, iy);
      bounds_.max_ix = std::max(bounds_.max_ix, ix);
      bounds_.max_iy = std::max(bounds_.max_iy, iy);
    }
  }
  return cell;
}

void TraversabilityMap::add_evidence(MapCell& cell, Traversability label, double range_m) {
  const double p = inverse_sensor_model(label, std::max(range_m, config_.min_range_m));
  // Eq. 12 in log-odds with a 0.5 prior: the prior term vanishes.
  cell.log_odds = std::clamp(cell.log_odds + logit(p), min_log_odds_, max_log_odds_);
}

void TraversabilityMap::update(std::int32_t ix, std::int32_t iy, Traversability label, double range_m,
                               float height_m) {
  MapCell& cell = touch(ix, iy);
  add_evidence(cell, label, range_m);
  if (std::isfinite(height_m)) add_height_sample(cell, height_m);
}

void TraversabilityMap::integrate(const FrameLabels& labels) {
  if (!config_.height_rules) {
    for (const ColumnLabel& column : labels.columns) {
      // Nothing usable observed there this frame, or too little around it to say.
      if (column.kept_cells == 0 || !column.conclusive) continue;
      update(column.ix, column.iy, column.label, column.range_m, column.height_m);
    }
    return;
  }
  // 1. Every column seen: its height (if seen whole) and its conclusive evidence.
  MapBounds box;
  for (const ColumnLabel& column : labels.columns) {
    if (column.kept_cells == 0) continue;
    MapCell& cell = touch(column.ix, column.iy);
    if (!(column.reasons & kReasonTruncated) && std::isfinite(column.height_m)) {
      add_height_sample(cell, column.height_m);
    }
    if (column.conclusive) add_evidence(cell, column.label, column.range_m);
    if (box.empty()) {
      box = MapBounds{column.ix, column.iy, column.ix, column.iy};
    } else {
      box.min_ix = std::min(box.min_ix, column.ix);
      box.min_iy = std::min(box.min_iy, column.iy);
      box.max_ix = std::max(box.max_ix, column.ix);
      box.max_iy = std::max(box.max_iy, column.iy);
    }
  }
  if (box.empty()) return;
  // 2. The step rule on the fused heights around what changed.
  apply_height_rules(box);
  // 3. The border rule's undecided columns, decided by the fused neighbourhood.
  // Such a verdict fills in or confirms, never contradicts: near the border
  // the normals are cut too, so a slope's foot can look flat there.
  std::int64_t cached_tile = -1;
  for (const ColumnLabel& column : labels.columns) {
    if (column.kept_cells == 0 || column.conclusive || !neighbourhood_decided(column.ix, column.iy)) continue;
    MapCell& cell = *cell_at(column.ix, column.iy, cached_tile);
    if (cell.log_odds <= 0.0f) add_evidence(cell, column.label, column.range_m);
  }
}

const MapCell* TraversabilityMap::tile_row(std::int32_t ix, std::int32_t iy) const {
  const std::int64_t t = find_tile(ix >> kTileShift, iy >> kTileShift);
  if (t < 0) return nullptr;
  return &tiles_[static_cast<std::size_t>(t)].cells[((iy & (kTileCells - 1)) << kTileShift) | (ix & (kTileCells - 1))];
}

const MapCell* TraversabilityMap::find(std::int32_t ix, std::int32_t iy) const {
  const MapCell* cell = tile_row(ix, iy);
  return cell != nullptr && cell->observations > 0 ? cell : nullptr;
}

float TraversabilityMap::published_log_odds(const MapCell& cell) const {
  return (cell.flags & kCellFusedStep) ? std::max(cell.log_odds, max_log_odds_) : cell.log_odds;
}

double TraversabilityMap::probability(float log_odds) { return 1.0 / (1.0 + std::exp(-static_cast<double>(log_odds))); }

CellState TraversabilityMap::state_of(const MapCell* cell) const {
  if (cell == nullptr) return CellState::kUnobserved;
  if (cell->flags & kCellFusedStep) return CellState::kNonTraversable;
  if (std::fabs(cell->log_odds) <= unknown_log_odds_) return CellState::kUnknown;
  return cell->log_odds > 0 ? CellState::kNonTraversable : CellState::kTraversable;
}

CellState TraversabilityMap::state(std::int32_t ix, std::int32_t iy) const { return state_of(find(ix, iy)); }

}  // namespace travd
