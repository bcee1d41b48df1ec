#include "core/axis_permutation.hpp"

#include <array>

#include <Eigen/LU>

#include "core/error.hpp"

namespace travd {

std::string parse_axis_permutation(const std::string& text, Eigen::Matrix3d& rotation) {
  rotation.setZero();
  std::array<bool, 3> used{};
  std::size_t column = 0;
  std::size_t pos = 0;
  const std::string why = "must be three signed axes such as \"x,y,z\" or \"z,-x,-y\", each of x, y, z once, got \"" +
                          text + "\"";
  while (pos <= text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string::npos) end = text.size();
    std::string token;
    for (std::size_t i = pos; i < end; ++i) {
      if (text[i] != ' ') token += text[i];
    }
    double sign = 1.0;
    if (!token.empty() && (token[0] == '-' || token[0] == '+')) {
      sign = token[0] == '-' ? -1.0 : 1.0;
      token.erase(0, 1);
    }
    if (column >= 3 || token.size() != 1 || token[0] < 'x' || token[0] > 'z') return why;
    const auto axis = static_cast<std::size_t>(token[0] - 'x');
    if (used[axis]) return why;
    used[axis] = true;
    rotation(static_cast<Eigen::Index>(axis), static_cast<Eigen::Index>(column)) = sign;
    ++column;
    pos = end + 1;
  }
  if (column != 3) return why;
  if (rotation.determinant() < 0.0) {
    return "\"" + text + "\" is a reflection, not a rotation (flip the sign of one axis)";
  }
  return {};
}

Eigen::Matrix3d rotation_from_axes(const std::string& text, const std::string& what) {
  Eigen::Matrix3d rotation;
  if (const std::string why = parse_axis_permutation(text, rotation); !why.empty()) throw InputError(what, why);
  return rotation;
}

std::optional<std::string> axes_from_rotation(const Eigen::Matrix3d& rotation) {
  std::string text;
  for (Eigen::Index column = 0; column < 3; ++column) {
    std::optional<Eigen::Index> axis;
    for (Eigen::Index row = 0; row < 3; ++row) {
      const double v = rotation(row, column);
      if (v == 0.0) continue;
      if ((v != 1.0 && v != -1.0) || axis) return std::nullopt;
      axis = row;
    }
    if (!axis) return std::nullopt;
    if (column > 0) text += ',';
    if (rotation(*axis, column) < 0.0) text += '-';
    text += static_cast<char>('x' + *axis);
  }
  Eigen::Matrix3d check;
  // A repeated axis or a reflection has text, but not text the parser takes.
  if (!parse_axis_permutation(text, check).empty() || check != rotation) return std::nullopt;
  return text;
}

}  // namespace travd
