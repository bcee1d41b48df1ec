#include <cmath>
#include <cstdio>
#include <sstream>

#include "acquire/tum_sequence.hpp"
#include "app/commands.hpp"
#include "config/config.hpp"
#include "io/png.hpp"
#include "pipeline/engine.hpp"

namespace travd::app {

std::vector<double> parse_number_list(const std::string& text, std::size_t n, const std::string& what) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v)) {
      throw InputError(what, "'" + text + "' is not a list of " + std::to_string(n) + " numbers");
    }
    values.push_back(v);
  }
  if (values.size() != n) {
    throw InputError(what, "expected " + std::to_string(n) + " comma-separated numbers, got '" + text + "'");
  }
  return values;
}

SingleFrame load_single_frame(const FrameOptions& options) {
  const std::vector<double> g = parse_number_list(options.gravity, 3, "--gravity");
  const auto camera_to_map = camera_to_map_from_gravity(Eigen::Vector3d(g[0], g[1], g[2]));
  if (!camera_to_map) {
    throw InputError("--gravity", "'" + options.gravity + "' is zero or along the optical axis");
  }
  const Gray16Image png = read_png_gray16(options.depth_png);
  SingleFrame frame;
  frame.gravity_cam = Eigen::Vector3d(g[0], g[1], g[2]);
  frame.camera_to_map = *camera_to_map;
  frame.intrinsics = Intrinsics::kinect_default(png.width_px, png.height_px);
  if (!options.intrinsics.empty()) {
    const std::vector<double> k = parse_number_list(options.intrinsics, 4, "--intrinsics");
    if (k[0] <= 0 || k[1] <= 0) throw InputError("--intrinsics", "focal lengths must be positive");
    frame.intrinsics.fx_px = k[0];
    frame.intrinsics.fy_px = k[1];
    frame.intrinsics.cx_px = k[2];
    frame.intrinsics.cy_px = k[3];
  }
  const double units_per_m = options.depth_units_per_m.value_or(5000.0);
  if (!(units_per_m > 0.0) || !std::isfinite(units_per_m)) {
    throw InputError("--depth-scale", "must be a positive number of PNG units per metre");
  }
  depth_from_gray16(png, units_per_m, frame.depth);
  return frame;
}

int run_label(const LabelOptions& options) {
  const TravdConfig config =
      options.frame.config_path.empty() ? TravdConfig{} : load_config(options.frame.config_path);
  const SingleFrame frame = load_single_frame(options.frame);
  Engine engine(engine_config(config), frame.intrinsics);
  const FrameStats stats = engine.label_only(frame.depth, frame.camera_to_map);
  std::vector<std::uint8_t> rgb;
  render_frame_labels(engine, frame.camera_to_map, rgb);
  write_png_rgb8(options.out_png, frame.depth.width_px, frame.depth.height_px, rgb.data());
  std::printf("label: %zu points, %zu normals, %zu columns (%zu non-traversable); wrote %s\n", stats.valid_points,
              stats.valid_normals, stats.columns, stats.non_traversable_columns, options.out_png.c_str());
  return 0;
}

}  // namespace travd::app
