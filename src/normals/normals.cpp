// Integral-image normals: set-up, limits and dispatch to a kernel: the scalar
// reference (normals_scalar.cpp) or the AVX2 one (normals_avx2.cpp), which
// follow the same steps; see normals_kernel.hpp for the quantities both must
// compute identically.

#include "normals/normals.hpp"

#include "core/cpu_features.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "normals/normals_kernel.hpp"

namespace travd {

namespace nd = normals_detail;

static_assert(nd::kMaxHalfWindowPx == kMaxSupportedHalfWindowPx);
static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "kernels write packed xyz floats");

namespace {

constexpr double kTwoPow53 = 9007199254740992.0;
constexpr double kTwoPow31 = 2147483648.0;
constexpr double kInvQuantum = 1.0 / kPointQuantumM;
static_assert(kInvQuantum == 8192.0, "the quantum must be a power of two so scaling is exact");

// Heap block with cache-line alignment, so every 4-double group of an
// integral entry sits in one line and AVX loads never split.
template <typename T>
class AlignedArray {
 public:
  AlignedArray() = default;
  explicit AlignedArray(std::size_t count)
      : data_(static_cast<T*>(::operator new(count * sizeof(T), std::align_val_t{64}))), count_(count) {
    std::memset(static_cast<void*>(data_), 0, count * sizeof(T));
  }
  ~AlignedArray() { release(); }
  AlignedArray(const AlignedArray&) = delete;
  AlignedArray& operator=(const AlignedArray&) = delete;
  AlignedArray(AlignedArray&& other) noexcept : data_(other.data_), count_(other.count_) {
    other.data_ = nullptr;
    other.count_ = 0;
  }
  AlignedArray& operator=(AlignedArray&& other) noexcept {
    if (this != &other) {
      release();
      data_ = other.data_;
      count_ = other.count_;
      other.data_ = nullptr;
      other.count_ = 0;
    }
    return *this;
  }
  T* data() { return data_; }
  [[nodiscard]] std::size_t size() const { return count_; }

 private:
  void release() {
    if (data_ != nullptr) ::operator delete(data_, std::align_val_t{64});
    data_ = nullptr;
  }
  T* data_ = nullptr;
  std::size_t count_ = 0;
};

[[noreturn]] void reject(const std::string& what) { throw std::invalid_argument("NormalEstimator: " + what); }

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void check_config(const NormalsConfig& c, const Intrinsics& k) {
  if (!(std::isfinite(c.window_m) && c.window_m > 0.0)) reject("window_m must be > 0, got " + num(c.window_m));
  if (c.min_half_window_px < 1 || c.min_half_window_px > c.max_half_window_px ||
      c.max_half_window_px > kMaxSupportedHalfWindowPx) {
    reject("need 1 <= min_half_window_px <= max_half_window_px <= " + std::to_string(kMaxSupportedHalfWindowPx) +
           ", got " + std::to_string(c.min_half_window_px) + " and " + std::to_string(c.max_half_window_px));
  }
  if (!(c.min_valid_fraction > 0.0 && c.min_valid_fraction <= 1.0)) {
    reject("min_valid_fraction must be in (0, 1], got " + num(c.min_valid_fraction));
  }
  if (!(std::isfinite(c.discontinuity_jump_m_at_1m) && c.discontinuity_jump_m_at_1m > 0.0)) {
    reject("discontinuity_jump_m_at_1m must be > 0, got " + num(c.discontinuity_jump_m_at_1m));
  }
  if (!(c.min_depth_m > 0.0 && c.min_depth_m < c.max_depth_m && c.max_depth_m <= kMaxSupportedDepthM)) {
    reject("need 0 < min_depth_m < max_depth_m <= " + num(kMaxSupportedDepthM) + ", got " + num(c.min_depth_m) +
           " and " + num(c.max_depth_m));
  }
  if (c.evaluate_every_nth_row < 1 || c.evaluate_every_nth_row > 2) {
    reject("evaluate_every_nth_row must be 1 or 2, got " + std::to_string(c.evaluate_every_nth_row));
  }
  if (c.evaluate_every_nth_column < 1 || c.evaluate_every_nth_column > 2) {
    reject("evaluate_every_nth_column must be 1 or 2, got " + std::to_string(c.evaluate_every_nth_column));
  }
  if (k.width_px < 1 || k.height_px < 1 ||
      static_cast<long long>(k.width_px) * k.height_px > kMaxSupportedImagePixels) {
    reject("image " + std::to_string(k.width_px) + "x" + std::to_string(k.height_px) + " is empty or exceeds " +
           std::to_string(kMaxSupportedImagePixels) + " pixels");
  }
  if (!(std::isfinite(k.fx_px) && k.fx_px > 0.0 && std::isfinite(k.fy_px) && k.fy_px > 0.0 && std::isfinite(k.cx_px) &&
        std::isfinite(k.cy_px))) {
    reject("intrinsics need finite fx, fy > 0 and finite cx, cy");
  }

  // Exactness. Let q bound |x|, |y|, |z| in quanta over the image and depth
  // range. An integral-image channel sums at most W*H products a*b with
  // |a*b| <= q^2; a window of n <= (2k+1)^2 pixels has |S_ab| <= n q^2 and
  // |P_a| <= n q, so N*S_ab and P_a*P_b are bounded by n^2 q^2. Everything is
  // an exact integer in double while these stay below 2^53. With the hard
  // limits (10 m, k = 16, Kinect optics, |x|,|y| < z): q = 81921,
  // n^2 q^2 = 1089^2 * 81921^2 = 7.96e15 < 2^53 = 9.007e15 and
  // W*H q^2 = 2.06e15.
  const double max_dx = std::max(std::fabs(k.cx_px), std::fabs(k.width_px - 1 - k.cx_px)) / k.fx_px;
  const double max_dy = std::max(std::fabs(k.cy_px), std::fabs(k.height_px - 1 - k.cy_px)) / k.fy_px;
  const double q = std::ceil(std::max({1.0, max_dx, max_dy}) * c.max_depth_m * kInvQuantum) + 1.0;
  const double window_px = std::pow(2.0 * c.max_half_window_px + 1.0, 2.0);
  const double pixels = static_cast<double>(k.width_px) * k.height_px;
  // The AVX2 kernel packs two P channels in one int64 (normals_kernel.hpp,
  // kSimdEntryWords): a window's |P_a| <= n q must stay below 2^31
  // (1089 * 81921 = 8.9e7 with the hard limits).
  if (window_px * window_px * q * q >= kTwoPow53 || pixels * q * q >= kTwoPow53 || window_px * q >= kTwoPow31) {
    reject("field of view, max_depth_m and max_half_window_px too large for exact integral images");
  }
}

// Smallest float whose double value is >= bound (or largest <= bound), so a
// float compare against it decides exactly like a double compare would.
float float_at_least(double bound) {
  float f = static_cast<float>(bound);
  if (static_cast<double>(f) < bound) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}
float float_at_most(double bound) {
  float f = static_cast<float>(bound);
  if (static_cast<double>(f) > bound) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace

void check_normals_config(const NormalsConfig& config, const Intrinsics& intrinsics) {
  check_config(config, intrinsics);
}

// ---------------------------------------------------------------------------

struct NormalEstimator::Impl {
  NormalsPath path = NormalsPath::kScalar;
  bool avx512vl = false;  // kSimd on an AVX-512 CPU: the kernel's AVX-512VL build
  nd::KernelView view;
  std::vector<double> col_x, col_xq, row_y, row_yq;
  std::vector<float> col_xf, row_yf;
  AlignedArray<double> ring;
  AlignedArray<float> padded_rows;
  AlignedArray<float> jump_rows;
  AlignedArray<float> edge_row;
};

NormalEstimator::NormalEstimator(const NormalsConfig& config, const Intrinsics& intrinsics, NormalsPath path)
    : impl_(std::make_unique<Impl>()) {
  check_config(config, intrinsics);
  Impl& m = *impl_;
  const int w = intrinsics.width_px;
  const int h = intrinsics.height_px;
  const bool simd = path != NormalsPath::kScalar && cpu_has_avx2_fma() && w >= 8;
  m.path = simd ? path : NormalsPath::kScalar;
  m.avx512vl = simd && path == NormalsPath::kSimd && cpu_has_avx512vl();

  const auto padded = [](int n) { return static_cast<std::size_t>(n) + 8; };
  m.col_x.assign(padded(w), 0.0);
  m.col_xq.assign(padded(w), 0.0);
  m.col_xf.assign(padded(w), 0.0f);
  m.row_y.assign(padded(h), 0.0);
  m.row_yq.assign(padded(h), 0.0);
  m.row_yf.assign(padded(h), 0.0f);
  for (int u = 0; u < w; ++u) {
    const auto i = static_cast<std::size_t>(u);
    m.col_x[i] = (u - intrinsics.cx_px) / intrinsics.fx_px;
    m.col_xq[i] = m.col_x[i] * kInvQuantum;
    m.col_xf[i] = static_cast<float>(m.col_x[i]);
  }
  for (int v = 0; v < h; ++v) {
    const auto i = static_cast<std::size_t>(v);
    m.row_y[i] = (v - intrinsics.cy_px) / intrinsics.fy_px;
    m.row_yq[i] = m.row_y[i] * kInvQuantum;
    m.row_yf[i] = static_cast<float>(m.row_y[i]);
  }

  nd::KernelView& k = m.view;
  k.width_px = w;
  k.height_px = h;
  k.min_half_window_px = config.min_half_window_px;
  k.max_half_window_px = config.max_half_window_px;
  k.half_window_numerator = 0.5 * config.window_m * intrinsics.fx_px;
  k.min_valid_fraction = config.min_valid_fraction;
  k.min_depth_f = float_at_least(config.min_depth_m);
  k.max_depth_f = float_at_most(config.max_depth_m);
  k.jump_per_m2 = static_cast<float>(config.discontinuity_jump_m_at_1m);
  k.evaluate_every_nth_row = config.evaluate_every_nth_row;
  k.evaluate_every_nth_column = config.evaluate_every_nth_column;
  k.col_x = m.col_x.data();
  k.col_xq = m.col_xq.data();
  k.col_xf = m.col_xf.data();
  k.row_y = m.row_y.data();
  k.row_yq = m.row_yq.data();
  k.row_yf = m.row_yf.data();

  k.ring_rows = 2 * config.max_half_window_px + 2;
  // Pads on both sides (normals_kernel.hpp), and room for the AVX2 kernel's
  // 8-pixel steps past the last column.
  k.ring_row_entries = nd::kRingPadEntries + ((w + 1 + nd::kRingPadEntries + 7) / 8) * 8 + 8;
  // The AVX2 kernel's entries are one cache line (kSimdEntryWords 64-bit
  // words), the scalar kernel's 1.5 (kEntryDoubles).
  const int entry_doubles = simd ? nd::kSimdEntryWords : nd::kEntryDoubles;
  m.ring = AlignedArray<double>(static_cast<std::size_t>(k.ring_rows) * static_cast<std::size_t>(k.ring_row_entries) *
                                static_cast<std::size_t>(entry_doubles));
  k.ring = m.ring.data() + static_cast<std::ptrdiff_t>(nd::kRingPadEntries) * entry_doubles;
  if (simd) {
    k.padded_row_floats = ((nd::kRowPadFloats + w + 16 + 7) / 8) * 8;
    m.padded_rows = AlignedArray<float>(2 * static_cast<std::size_t>(k.padded_row_floats));
    std::fill_n(m.padded_rows.data(), m.padded_rows.size(), std::numeric_limits<float>::quiet_NaN());
    k.padded_rows = m.padded_rows.data();
    m.jump_rows = AlignedArray<float>(3 * static_cast<std::size_t>(k.padded_row_floats));
    k.jump_rows = m.jump_rows.data();
    m.edge_row = AlignedArray<float>(static_cast<std::size_t>(w) + 16);
    k.edge_row = m.edge_row.data();
  }
}

NormalEstimator::~NormalEstimator() = default;
NormalEstimator::NormalEstimator(NormalEstimator&&) noexcept = default;
NormalEstimator& NormalEstimator::operator=(NormalEstimator&&) noexcept = default;

NormalsPath NormalEstimator::path() const { return impl_->path; }

const char* NormalEstimator::kernel_name() const {
  if (impl_->avx512vl) return "AVX-512VL";
  return impl_->path == NormalsPath::kScalar ? "scalar" : "AVX2";
}

void NormalEstimator::compute(const DepthImage& depth, NormalImage& out) {
  const nd::KernelView& k = impl_->view;
  const auto pixels = static_cast<std::size_t>(k.width_px) * static_cast<std::size_t>(k.height_px);
  if (depth.width_px != k.width_px || depth.height_px != k.height_px || depth.depth_m.size() != pixels) {
    throw std::invalid_argument("NormalEstimator::compute: depth image is " + std::to_string(depth.width_px) + "x" +
                                std::to_string(depth.height_px) + " with " + std::to_string(depth.depth_m.size()) +
                                " values, estimator expects " + std::to_string(k.width_px) + "x" +
                                std::to_string(k.height_px));
  }
  if (out.width_px != k.width_px || out.height_px != k.height_px || out.points_m.size() != pixels ||
      out.normals.size() != pixels) {
    out.resize(k.width_px, k.height_px);
  }
  const nd::KernelFrame frame{depth.depth_m.data(), out.points_m.data()->data(), out.normals.data()->data()};
  if (impl_->avx512vl) {
    nd::compute_normals_avx512vl(k, frame);
  } else if (impl_->path != NormalsPath::kScalar) {
    nd::compute_normals_avx2(k, frame);
  } else {
    nd::compute_normals_scalar(k, frame);
  }
}

}  // namespace travd
