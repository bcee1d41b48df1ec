// `travctl watch`: the status document (and the map snapshot) as a dashboard
// for a person at a terminal.
//
// What it shows: version, state, uptime; HEALTHY or the degraded reasons;
// frame rate and drops; arrival-to-publish latency; per-stage p50 / p99 work
// times and drops; the pose source and its verdicts (icp and odometry state
// when present); the gravity in use; the robot's position and heading; the
// window's cell counts; and the map window around the robot in coloured
// cells (two map pixels per character, one above the other, with the
// half-block character; downsampled so it fits 30 x 15 characters, a block
// showing the worst state of its cells: non-traversable, else traversable,
// else unknown, else unobserved), the robot in blue.
//
// Contract: pure. Every line fits kDashboardColumns columns and there are at
// most kDashboardLines lines, whatever the document holds (missing keys show
// "-"). Colours are ANSI 256-colour escapes (SGR 38;5 / 48;5), which take no
// columns; the caller adds the cursor movements.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/map_picture.hpp"

namespace travctl {

inline constexpr int kDashboardColumns = 80;
inline constexpr int kDashboardLines = 24;

[[nodiscard]] std::vector<std::string> dashboard_lines(const nlohmann::json& status,
                                                       const std::optional<travd::MapPicture>& map, int refresh_ms);

// true when the daemon is "running" with no degraded reason (travctl's exit 0).
[[nodiscard]] bool healthy(const nlohmann::json& status);

}  // namespace travctl
