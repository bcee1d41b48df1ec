#include "dashboard.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/angles.hpp"

namespace travctl {
namespace {

constexpr int kMapColumns = 30;      // characters
constexpr int kMapLines = 15;        // characters; two map pixels each
constexpr int kInfoColumn = kMapColumns + 2;
constexpr int kInfoWidth = kDashboardColumns - kInfoColumn;

// ANSI 256-colour indices of the picture colours (io/map_picture.hpp).
constexpr int kAnsiTraversable = 34, kAnsiNonTraversable = 160, kAnsiUnknown = 178, kAnsiUnobserved = 237,
              kAnsiRobot = 27;
const std::string kReset = "\x1b[0m";

std::string fg_bg(int fg, int bg) {
  return "\x1b[38;5;" + std::to_string(fg) + "m\x1b[48;5;" + std::to_string(bg) + "m";
}

// Cut to width columns (the texts here are ASCII).
std::string fit(std::string text, int width) {
  if (static_cast<int>(text.size()) > width) text.resize(static_cast<std::size_t>(width));
  return text;
}

std::string num(const nlohmann::json& value, const char* format) {
  if (!value.is_number()) return "-";
  char text[32];
  std::snprintf(text, sizeof text, format, value.get<double>());
  return text;
}

const nlohmann::json& at(const nlohmann::json& object, const char* key) {
  static const nlohmann::json kNull;
  if (!object.is_object()) return kNull;
  const auto it = object.find(key);
  return it == object.end() ? kNull : *it;
}

std::string text_of(const nlohmann::json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_null()) return "-";
  return value.dump();
}

std::vector<std::string> reasons_of(const nlohmann::json& status) {
  std::vector<std::string> reasons;
  for (const auto& r : at(at(status, "degraded"), "reasons")) {
    if (r.is_string()) reasons.push_back(r.get<std::string>());
  }
  return reasons;
}

std::string join(const std::vector<std::string>& items, const char* separator) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

int ansi_of(std::uint8_t state) {
  switch (static_cast<travd::CellState>(state)) {
    case travd::CellState::kTraversable: return kAnsiTraversable;
    case travd::CellState::kNonTraversable: return kAnsiNonTraversable;
    case travd::CellState::kUnobserved: return kAnsiUnobserved;
    case travd::CellState::kUnknown: break;
  }
  return kAnsiUnknown;
}

// The window downsampled: pixel (column, row from the top) -> ANSI colour.
struct MapBlocks {
  int columns = 0, rows = 0, step = 1;
  std::vector<int> colours;
};

MapBlocks downsample(const travd::MapPicture& map) {
  MapBlocks b;
  b.step = std::max({1, (map.width_cells + kMapColumns - 1) / kMapColumns,
                     (map.height_cells + 2 * kMapLines - 1) / (2 * kMapLines)});
  b.columns = (map.width_cells + b.step - 1) / b.step;
  b.rows = (map.height_cells + b.step - 1) / b.step;
  // Worst first: a blocked cell anywhere in a block must show.
  constexpr std::array<travd::CellState, 4> kPriority{travd::CellState::kNonTraversable,
                                                      travd::CellState::kTraversable, travd::CellState::kUnknown,
                                                      travd::CellState::kUnobserved};
  b.colours.assign(static_cast<std::size_t>(b.columns * b.rows), kAnsiUnobserved);
  for (int row = 0; row < b.rows; ++row) {
    for (int column = 0; column < b.columns; ++column) {
      int best = static_cast<int>(kPriority.size()) - 1;
      for (int y = row * b.step; y < std::min(map.height_cells, (row + 1) * b.step); ++y) {
        // y counts from the top; the picture's rows may start at the bottom.
        const int source_row = map.top_row_first ? y : map.height_cells - 1 - y;
        for (int x = column * b.step; x < std::min(map.width_cells, (column + 1) * b.step); ++x) {
          const std::uint8_t s = map.states[static_cast<std::size_t>(source_row * map.width_cells + x)];
          for (int k = 0; k < best; ++k) {
            if (static_cast<std::uint8_t>(kPriority[static_cast<std::size_t>(k)]) == s) best = k;
          }
        }
      }
      b.colours[static_cast<std::size_t>(row * b.columns + column)] =
          ansi_of(static_cast<std::uint8_t>(kPriority[static_cast<std::size_t>(best)]));
    }
  }
  if (map.robot) {
    const double cx = (map.robot->x_m - map.origin_x_m) / map.cell_m;
    const double cy_from_top = map.height_cells - (map.robot->y_m - map.origin_y_m) / map.cell_m;
    if (std::isfinite(cx) && std::isfinite(cy_from_top) && cx >= 0 && cy_from_top >= 0 && cx < map.width_cells &&
        cy_from_top < map.height_cells) {
      const int column = static_cast<int>(cx) / b.step, row = static_cast<int>(cy_from_top) / b.step;
      b.colours[static_cast<std::size_t>(row * b.columns + column)] = kAnsiRobot;
    }
  }
  return b;
}

// Line `line` of the map block: exactly kMapColumns columns.
std::string map_line(const MapBlocks& b, int line) {
  std::string out;
  int columns = 0;
  for (int column = 0; column < b.columns && column < kMapColumns; ++column) {
    const int top_row = 2 * line, bottom_row = 2 * line + 1;
    if (top_row >= b.rows) break;
    const int top = b.colours[static_cast<std::size_t>(top_row * b.columns + column)];
    const int bottom = bottom_row < b.rows ? b.colours[static_cast<std::size_t>(bottom_row * b.columns + column)] : 0;
    out += fg_bg(top, bottom) + "\u2580";  // upper half block: fg on top, bg below
    ++columns;
  }
  if (columns > 0) out += kReset;
  out.append(static_cast<std::size_t>(kMapColumns - columns), ' ');
  return out;
}

const char* heading_arrow(double heading_rad) {
  static constexpr std::array<const char*, 8> kArrows{"\u2192", "\u2197", "\u2191", "\u2196",
                                                      "\u2190", "\u2199", "\u2193", "\u2198"};
  const double octant = std::round(heading_rad / (std::numbers::pi / 4.0));
  const auto index = static_cast<int>(((static_cast<long>(octant) % 8) + 8) % 8);
  return kArrows[static_cast<std::size_t>(index)];
}

std::vector<std::string> info_lines(const nlohmann::json& s, const std::optional<travd::MapPicture>& map) {
  std::vector<std::string> info;
  // Every line within kInfoWidth columns.
  const auto add = [&info](const std::string& text) { info.push_back(fit(text, kInfoWidth)); };
  const nlohmann::json& frames = at(s, "frames");
  add("rate     " + num(at(frames, "rate_hz"), "%.1f") + " frames/s, dropped " +
                 text_of(at(frames, "dropped")) + ", bad " + text_of(at(frames, "bad_frames")));
  const nlohmann::json& latency = at(at(s, "latency"), "arrival_to_publish");
  add("latency  p50 " + num(at(latency, "p50_ms"), "%.1f") + "  p99 " + num(at(latency, "p99_ms"), "%.1f") +
                 "  max " + num(at(latency, "max_ms"), "%.1f") + " ms");
  add("stage       p50 ms  p99 ms  dropped");
  for (const char* stage : {"acquire", "normals", "label", "fuse"}) {
    const nlohmann::json& st = at(at(s, "stages"), stage);
    char line[64];
    std::snprintf(line, sizeof line, "  %-8s %7s %7s  %s", stage, num(at(st, "p50_ms"), "%.2f").c_str(),
                  num(at(st, "p99_ms"), "%.2f").c_str(), text_of(at(st, "dropped")).c_str());
    add(line);
  }
  const nlohmann::json& pose = at(s, "pose");
  add("pose     " + text_of(at(pose, "source")) + ": good " + text_of(at(pose, "good")) + ", unreliable " +
                 text_of(at(pose, "unreliable")) + ", none " + text_of(at(pose, "unavailable")));
  std::vector<std::string> reasons;
  if (const nlohmann::json& by_reason = at(pose, "reasons"); by_reason.is_object()) {
    for (const auto& [reason, count] : by_reason.items()) reasons.push_back(reason + " " + count.dump());
  }
  add("  why    " + (reasons.empty() ? std::string("-") : join(reasons, ", ")));
  const nlohmann::json& icp = at(pose, "icp");
  const nlohmann::json& odometry = at(pose, "odometry");
  if (icp.is_object()) {
    add("  icp    lost " + text_of(at(icp, "lost")) + ", degenerate " + text_of(at(icp, "degenerate")) +
                   ", weak " + text_of(at(icp, "weak_axes")));
  } else if (odometry.is_object()) {
    add("  odom   accepted " + text_of(at(odometry, "accepted")) + ", gaps " +
                   text_of(at(odometry, "sequence_gaps")) +
                   (at(odometry, "refusing").is_boolean() && at(odometry, "refusing").get<bool>() ? ", REFUSING" : ""));
  } else {
    add("  odom   -");
  }
  const nlohmann::json& in_use = at(at(s, "gravity"), "in_use");
  add("gravity  " + text_of(at(in_use, "from")) + ", pitch " + num(at(in_use, "pitch_down_deg"), "%.1f") +
                 " down, " + text_of(at(in_use, "verdict")));
  if (map && map->robot) {
    char line[80];
    std::snprintf(line, sizeof line, "robot    (%.2f, %.2f) m, heading %.0f deg ", map->robot->x_m, map->robot->y_m,
                  travd::degrees_from_radians(map->robot->heading_rad));
    info.push_back(fit(line, kInfoWidth - 1) + heading_arrow(map->robot->heading_rad));  // the arrow: 3 bytes, 1 column
  } else {
    add("robot    -");
  }
  const nlohmann::json& m = at(s, "map");
  add("cells    free " + text_of(at(m, "traversable")) + ", blocked " + text_of(at(m, "non_traversable")) +
                 ", unknown " + text_of(at(m, "unknown")));
  return info;
}

}  // namespace

bool healthy(const nlohmann::json& status) {
  return text_of(at(status, "state")) == "running" && reasons_of(status).empty();
}

std::vector<std::string> dashboard_lines(const nlohmann::json& status, const std::optional<travd::MapPicture>& map,
                                         int refresh_ms) {
  std::vector<std::string> lines;
  lines.push_back(fit("travd " + text_of(at(status, "version")) + "  " + text_of(at(status, "state")) + "  up " +
                          num(at(status, "uptime_s"), "%.0f") + " s  map " + text_of(at(at(status, "map"), "map_sequence")),
                      kDashboardColumns));
  const std::vector<std::string> reasons = reasons_of(status);
  const bool ok = healthy(status);
  const std::string verdict = ok ? " HEALTHY " : reasons.empty() ? " NOT RUNNING " : " DEGRADED: " + join(reasons, ", ") + " ";
  lines.push_back(fg_bg(15, ok ? 28 : 124) + fit(verdict, kDashboardColumns) + kReset);

  std::vector<std::string> info = info_lines(status, map);
  std::optional<MapBlocks> blocks;
  if (map) blocks = downsample(*map);
  for (int line = 0; line < kMapLines; ++line) {
    std::string row;
    if (blocks) {
      row = map_line(*blocks, line);
    } else {
      row = fit(line == kMapLines / 2 ? "   (no map snapshot)" : "", kMapColumns);
      row.append(static_cast<std::size_t>(kMapColumns) - row.size(), ' ');
    }
    row.append(static_cast<std::size_t>(kInfoColumn - kMapColumns), ' ');
    if (line < static_cast<int>(info.size())) {
      row += info[static_cast<std::size_t>(line)];  // fitted to kInfoWidth by info_lines
    }
    lines.push_back(row);
  }
  std::string legend = " " + fg_bg(kAnsiTraversable, kAnsiTraversable) + "  " + kReset + " traversable  " +
                       fg_bg(kAnsiNonTraversable, kAnsiNonTraversable) + "  " + kReset + " non-traversable  " +
                       fg_bg(kAnsiUnknown, kAnsiUnknown) + "  " + kReset + " unknown  " +
                       fg_bg(kAnsiUnobserved, kAnsiUnobserved) + "  " + kReset + " unobserved  " +
                       fg_bg(kAnsiRobot, kAnsiRobot) + "  " + kReset + " robot";
  lines.push_back(legend);
  std::string footer;
  if (blocks && map) {
    char text[64];
    std::snprintf(text, sizeof text, "1 char wide = %d cells (%.0f cm)", blocks->step, blocks->step * map->cell_m * 100.0);
    footer = text;
  }
  footer += (footer.empty() ? "" : "; ") + std::string("refresh ") + std::to_string(refresh_ms) + " ms; Ctrl-C quits";
  lines.push_back(fit(footer, kDashboardColumns));
  return lines;
}

}  // namespace travctl
