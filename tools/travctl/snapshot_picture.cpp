#include "snapshot_picture.hpp"

#include <stdexcept>

#include "status/status_server.hpp"

namespace travctl {
namespace {

double number(const nlohmann::json& object, const char* key, double fallback) {
  const auto it = object.find(key);
  return it != object.end() && it->is_number() ? it->get<double>() : fallback;
}

}  // namespace

travd::MapPicture picture_from_snapshot(const nlohmann::json& reply) {
  if (!reply.contains("width") || !reply.contains("height") || !reply.contains("cells") ||
      !reply["width"].is_number_integer() || !reply["height"].is_number_integer() || !reply["cells"].is_string()) {
    throw std::runtime_error("snapshot reply lacks width/height/cells");
  }
  travd::MapPicture picture;
  picture.width_cells = reply["width"].get<int>();
  picture.height_cells = reply["height"].get<int>();
  const auto cells = travd::decode_base64(reply["cells"].get<std::string>());
  if (picture.width_cells <= 0 || picture.height_cells <= 0 || !cells ||
      cells->size() != static_cast<std::size_t>(picture.width_cells) * static_cast<std::size_t>(picture.height_cells)) {
    throw std::runtime_error("snapshot reply has a bad size or bad base64");
  }
  picture.states = *cells;
  picture.top_row_first = false;  // row 0 = lowest map y, as in travd_shm.h
  picture.cell_m = number(reply, "cell_m", 0.04);
  picture.origin_x_m = number(reply, "origin_x_m", 0.0);
  picture.origin_y_m = number(reply, "origin_y_m", 0.0);
  if (const auto robot = reply.find("robot"); robot != reply.end() && robot->is_object()) {
    picture.robot = travd::PlanarPose{number(*robot, "x_m", 0.0), number(*robot, "y_m", 0.0),
                                      number(*robot, "heading_rad", 0.0)};
  }
  if (const auto path = reply.find("path_m"); path != reply.end() && path->is_array()) {
    for (const auto& point : *path) {
      if (point.is_array() && point.size() == 2 && point[0].is_number() && point[1].is_number()) {
        picture.path_m.push_back({point[0].get<double>(), point[1].get<double>()});
      }
    }
  }
  if (const auto degraded = reply.find("degraded"); degraded != reply.end() && degraded->is_array()) {
    for (const auto& reason : *degraded) {
      if (reason.is_string()) picture.degraded_reasons.push_back(reason.get<std::string>());
    }
  }
  return picture;
}

}  // namespace travctl
