#include "odometry/keyframe_model.hpp"

#include <limits>
#include <stdexcept>

namespace travd {

KeyframeModel::KeyframeModel(const Intrinsics& intrinsics, int model_stride_px)
    : intrinsics_(intrinsics), stride_(model_stride_px) {
  if (stride_ < 1) throw std::invalid_argument("KeyframeModel: model_stride_px must be >= 1");
  if (intrinsics.width_px < 1 || intrinsics.height_px < 1 || !(intrinsics.fx_px > 0.0) || !(intrinsics.fy_px > 0.0)) {
    throw std::invalid_argument("KeyframeModel: intrinsics need a positive size and focal lengths");
  }
  width_ = (intrinsics.width_px + stride_ - 1) / stride_;
  height_ = (intrinsics.height_px + stride_ - 1) / stride_;
  // Model pixel (i, j) is image pixel (i * stride, j * stride), so image
  // coordinates divide by the stride before rounding.
  const double s = static_cast<double>(stride_);
  fx_ = static_cast<float>(intrinsics.fx_px / s);
  fy_ = static_cast<float>(intrinsics.fy_px / s);
  cx_ = static_cast<float>(intrinsics.cx_px / s);
  cy_ = static_cast<float>(intrinsics.cy_px / s);
  const auto n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  const Eigen::Vector3f nan = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  pixels_.assign(n, Pixel{nan, 0.0f, nan, 0.0f});
}

void KeyframeModel::assign(const NormalImage& frame, const LocalNormals& normals) {
  const bool own_normals = normals.enabled();
  if (frame.width_px != intrinsics_.width_px || frame.height_px != intrinsics_.height_px) {
    throw std::invalid_argument("KeyframeModel::assign: frame size differs from the intrinsics");
  }
  std::size_t out = 0;
  for (int j = 0; j < height_; ++j) {
    const std::size_t row = static_cast<std::size_t>(j * stride_) * static_cast<std::size_t>(frame.width_px);
    for (int i = 0; i < width_; ++i, ++out) {
      const std::size_t in = row + static_cast<std::size_t>(i * stride_);
      Pixel& pixel = pixels_[out];
      pixel.point = frame.points_m[in];
      pixel.normal = own_normals ? normals.at(i * stride_, j * stride_) : frame.normals[in];
      // One NaN test at lookup time: a point without a normal is unusable here.
      if (!pixel.normal.allFinite()) pixel.point = pixel.normal;
    }
  }
  valid_ = true;
}

}  // namespace travd
