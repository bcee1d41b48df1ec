// A "snapshot" reply of the status socket as the map picture of
// io/map_picture.hpp: the cells, and the keys the daemon adds (cell_m,
// origin_x_m / origin_y_m, robot {x_m, y_m, heading_rad}, path_m [[x, y],
// ...], degraded [reasons]). Keys an older daemon does not send are left
// out of the picture (no robot, no path, no banner).
//
// Contract: a reply without width/height/cells of matching size, or with bad
// base64, throws std::runtime_error.
#pragma once

#include <nlohmann/json.hpp>

#include "io/map_picture.hpp"

namespace travctl {

[[nodiscard]] travd::MapPicture picture_from_snapshot(const nlohmann::json& reply);

}  // namespace travctl
