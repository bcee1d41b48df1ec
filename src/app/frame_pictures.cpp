#include "app/frame_pictures.hpp"

#include <algorithm>

#include "core/geometry.hpp"
#include "fuse/map_window.hpp"
#include "io/map_picture.hpp"

namespace travd::app {

PlanarPose planar_pose_of(const CameraToMap& camera_to_map) {
  const Eigen::Vector3d p = camera_to_map.translation();
  return {p.x(), p.y(), camera_heading_rad(camera_to_map.rotation())};
}

MapPicture map_window_picture(const TraversabilityMap& map, const CameraToMap& camera_to_map,
                              const std::vector<std::array<double, 2>>& path_m, int pixels_per_cell) {
  constexpr int kSide = kFrameMapWindowCells;
  const WindowPlacement window = place_window(map.cell_m(), camera_to_map.translation().head<2>(), kSide, kSide);
  MapPicture picture;
  picture.width_cells = picture.height_cells = kSide;
  picture.top_row_first = false;
  picture.cell_m = map.cell_m();
  picture.origin_x_m = window.min_ix * map.cell_m();
  picture.origin_y_m = window.min_iy * map.cell_m();
  picture.states.resize(static_cast<std::size_t>(kSide) * kSide);
  std::size_t k = 0;
  for (int row = 0; row < kSide; ++row) {
    for (int column = 0; column < kSide; ++column) {
      picture.states[k++] = static_cast<std::uint8_t>(map.state(window.min_ix + column, window.min_iy + row));
    }
  }
  picture.robot = planar_pose_of(camera_to_map);
  picture.path_m = path_m;
  picture.pixels_per_cell = pixels_per_cell;
  return picture;
}

RgbImage frame_picture(const Engine& engine, const CameraToMap& camera_to_map,
                       const std::vector<std::array<double, 2>>& path_m) {
  RgbImage labels;
  labels.width_px = engine.intrinsics().width_px;
  labels.height_px = engine.intrinsics().height_px;
  render_frame_labels(engine, camera_to_map, labels.rgb);
  // The map about as tall as the depth image, in whole pixels per cell.
  const int pixels_per_cell = std::max(1, labels.height_px / kFrameMapWindowCells);
  const RgbImage map = render_map_picture(map_window_picture(engine.map(), camera_to_map, path_m, pixels_per_cell));
  RgbImage out(labels.width_px + map.width_px, std::max(labels.height_px, map.height_px), kLegendRgb);
  blit(out, labels, 0, 0);
  blit(out, map, labels.width_px, 0);
  return out;
}

}  // namespace travd::app
