#include "pose/pose_history.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace travd::pose {
namespace {

// Far more than an insert can interrupt in practice (an insert is a handful
// of stores, odometry arrives at <= a few hundred Hz); the bound only keeps a
// real-time reader from spinning behind a misbehaving writer.
constexpr int kMaxReadAttempts = 64;

static_assert(std::atomic<double>::is_always_lock_free, "seqlock words must be lock-free atomics");
static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "seqlock words must be lock-free atomics");

bool finite(const BasePose& p) noexcept {
  return std::isfinite(p.time_s) && p.position_m.allFinite() && p.orientation.coeffs().allFinite();
}

void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

}  // namespace

const char* to_string(PoseFit fit) noexcept {
  switch (fit) {
    case PoseFit::kInterpolated: return "interpolated";
    case PoseFit::kExtrapolated: return "extrapolated";
    case PoseFit::kEmpty: return "empty";
    case PoseFit::kTooOld: return "too_old";
    case PoseFit::kTooNew: return "too_new";
    case PoseFit::kGapTooLarge: return "gap_too_large";
    case PoseFit::kContended: return "contended";
  }
  return "unknown";
}

BasePose blend(const BasePose& a, const BasePose& b, double time_s) noexcept {
  const double span_s = b.time_s - a.time_s;
  const double fraction = span_s > 0.0 ? (time_s - a.time_s) / span_s : 0.0;
  BasePose out;
  out.time_s = time_s;
  out.position_m = a.position_m + fraction * (b.position_m - a.position_m);
  // q(f) = (b a^-1)^f a: slerp for f in [0, 1], the same constant angular
  // velocity beyond. Taking the shorter way round keeps q and -q equivalent.
  Eigen::Quaterniond step = b.orientation * a.orientation.conjugate();
  if (step.w() < 0.0) step.coeffs() = -step.coeffs();
  const Eigen::AngleAxisd step_axis_angle(step);
  out.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(fraction * step_axis_angle.angle(), step_axis_angle.axis())) *
                    a.orientation;
  out.orientation.normalize();
  return out;
}

PoseHistory::PoseHistory(const PoseHistoryConfig& config) : config_(config) {
  if (config.capacity < 2) throw std::invalid_argument("pose history capacity must be at least 2");
  if (!std::isfinite(config.max_interpolation_gap_s) || config.max_interpolation_gap_s < 0.0) {
    throw std::invalid_argument("max_interpolation_gap_s must be finite and >= 0");
  }
  if (!std::isfinite(config.max_extrapolation_s) || config.max_extrapolation_s < 0.0) {
    throw std::invalid_argument("max_extrapolation_s must be finite and >= 0");
  }
  slots_ = std::make_unique<Slot[]>(config.capacity);
}

InsertResult PoseHistory::insert(const BasePose& sample) noexcept {
  if (!finite(sample) || sample.orientation.norm() < 1e-9) {
    invalid_.fetch_add(1, std::memory_order_relaxed);
    return InsertResult::kInvalid;
  }
  const std::uint64_t written = written_.load(std::memory_order_relaxed);
  if (written > 0 && sample.time_s < newest_time_s_) {
    out_of_order_.fetch_add(1, std::memory_order_relaxed);
    return InsertResult::kOutOfOrder;
  }
  if (written > 0 && sample.time_s == newest_time_s_) {
    duplicates_.fetch_add(1, std::memory_order_relaxed);
    return InsertResult::kDuplicate;
  }
  const Eigen::Quaterniond q = sample.orientation.normalized();
  Slot& slot = slots_[written % config_.capacity];

  // Seqlock write. The data stores are release so that a reader that sees
  // any of them also sees the odd sequence stored before them (and then
  // retries); that avoids stand-alone fences, which TSan cannot check.
  const std::uint64_t sequence = sequence_.load(std::memory_order_relaxed);
  sequence_.store(sequence + 1, std::memory_order_relaxed);
  slot.time_s.store(sample.time_s, std::memory_order_release);
  slot.px.store(sample.position_m.x(), std::memory_order_release);
  slot.py.store(sample.position_m.y(), std::memory_order_release);
  slot.pz.store(sample.position_m.z(), std::memory_order_release);
  slot.qw.store(q.w(), std::memory_order_release);
  slot.qx.store(q.x(), std::memory_order_release);
  slot.qy.store(q.y(), std::memory_order_release);
  slot.qz.store(q.z(), std::memory_order_release);
  written_.store(written + 1, std::memory_order_release);
  sequence_.store(sequence + 2, std::memory_order_release);

  newest_time_s_ = sample.time_s;
  inserted_.fetch_add(1, std::memory_order_relaxed);
  return InsertResult::kAccepted;
}

double PoseHistory::load_time(std::uint64_t logical_index) const noexcept {
  return slots_[logical_index % config_.capacity].time_s.load(std::memory_order_acquire);
}

BasePose PoseHistory::load(std::uint64_t logical_index) const noexcept {
  const Slot& slot = slots_[logical_index % config_.capacity];
  BasePose pose;
  pose.time_s = slot.time_s.load(std::memory_order_acquire);
  pose.position_m = {slot.px.load(std::memory_order_acquire), slot.py.load(std::memory_order_acquire),
                     slot.pz.load(std::memory_order_acquire)};
  pose.orientation = Eigen::Quaterniond(slot.qw.load(std::memory_order_acquire), slot.qx.load(std::memory_order_acquire),
                                        slot.qy.load(std::memory_order_acquire), slot.qz.load(std::memory_order_acquire));
  return pose;
}

// Runs inside the read side of the seqlock: the values may be torn, so it
// must stay free of UB for any input (indices are always taken modulo the
// capacity, loops always shrink) and its result is discarded on a retry.
PoseLookup PoseHistory::resolve(double time_s, std::uint64_t written) const noexcept {
  PoseLookup result;
  const std::uint64_t count = std::min<std::uint64_t>(written, config_.capacity);
  if (count == 0) return result;
  const std::uint64_t oldest = written - count;
  const std::uint64_t newest = written - 1;

  const double newest_time_s = load_time(newest);
  if (time_s >= newest_time_s) {
    result.pose = load(newest);
    const double ahead_s = time_s - newest_time_s;
    if (ahead_s > config_.max_extrapolation_s) {
      result.fit = PoseFit::kTooNew;
      return result;
    }
    if (ahead_s == 0.0) {
      result.fit = PoseFit::kInterpolated;
      return result;
    }
    result.fit = PoseFit::kExtrapolated;
    if (config_.extrapolation == ExtrapolationMode::kLinear && count >= 2) {
      const BasePose previous = load(newest - 1);
      if (result.pose.time_s - previous.time_s <= config_.max_interpolation_gap_s) {
        result.pose = blend(previous, result.pose, time_s);
        return result;
      }
    }
    result.pose.time_s = time_s;
    return result;
  }
  if (time_s < load_time(oldest)) {
    result.fit = PoseFit::kTooOld;
    result.pose = load(oldest);
    return result;
  }
  // Invariant: time(low) <= time_s < time(high).
  std::uint64_t low = oldest;
  std::uint64_t high = newest;
  while (high - low > 1) {
    const std::uint64_t middle = low + (high - low) / 2;
    if (load_time(middle) <= time_s) {
      low = middle;
    } else {
      high = middle;
    }
  }
  const BasePose before = load(low);
  const BasePose after = load(high);
  if (after.time_s - before.time_s > config_.max_interpolation_gap_s) {
    result.fit = PoseFit::kGapTooLarge;
    result.pose = time_s - before.time_s <= after.time_s - time_s ? before : after;
    return result;
  }
  result.fit = PoseFit::kInterpolated;
  result.pose = time_s == before.time_s ? before : blend(before, after, time_s);
  return result;
}

PoseLookup PoseHistory::lookup(double time_s) const noexcept {
  if (!std::isfinite(time_s)) return PoseLookup{};
  for (int attempt = 0; attempt < kMaxReadAttempts; ++attempt) {
    const std::uint64_t before = sequence_.load(std::memory_order_acquire);
    if ((before & 1u) == 0) {
      const PoseLookup result = resolve(time_s, written_.load(std::memory_order_acquire));
      // The acquire loads inside resolve() keep this load after them.
      if (sequence_.load(std::memory_order_relaxed) == before) return result;
    }
    lookup_retries_.fetch_add(1, std::memory_order_relaxed);
    cpu_relax();
  }
  lookups_contended_.fetch_add(1, std::memory_order_relaxed);
  PoseLookup contended;
  contended.fit = PoseFit::kContended;
  contended.pose.time_s = time_s;
  return contended;
}

PoseHistoryCounters PoseHistory::counters() const noexcept {
  PoseHistoryCounters c;
  c.inserted = inserted_.load(std::memory_order_relaxed);
  c.out_of_order = out_of_order_.load(std::memory_order_relaxed);
  c.duplicates = duplicates_.load(std::memory_order_relaxed);
  c.invalid = invalid_.load(std::memory_order_relaxed);
  c.lookup_retries = lookup_retries_.load(std::memory_order_relaxed);
  c.lookups_contended = lookups_contended_.load(std::memory_order_relaxed);
  return c;
}

std::size_t PoseHistory::size() const noexcept {
  return static_cast<std::size_t>(std::min<std::uint64_t>(written_.load(std::memory_order_acquire), config_.capacity));
}

}  // namespace travd::pose
