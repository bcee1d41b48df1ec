// The typed configuration of travd and its strict TOML loader.
//
// Purpose: one place that turns a TOML file into the stage config structs, and
// refuses anything it does not understand rather than guessing, because a
// silently ignored typo in a safety threshold is worse than a daemon that does
// not start.
//
// File layout: tables [normals] [grid] [label] [fuse] [replay] whose keys are
// the member names of NormalsConfig, GridConfig, LabelConfig, FuseConfig and
// ReplayConfig. Every table and key is optional; what is absent keeps the
// struct default. config/default.toml lists every key with unit, default and
// range.
//
// Contract: parse_config/load_config throw InputError for
//   * TOML syntax errors                 "FILE:LINE: TOML syntax error: ..."
//   * unknown tables and keys            "FILE:LINE: key 'label.max_stpe_m': unknown key ..."
//   * wrong value types (an integer is accepted for a float key, a float is
//     refused for an integer key)        "FILE:LINE: key 'K': expected ..."
//   * values out of range, including the relations between keys
//     (min_half_window_px <= max_half_window_px, min_depth_m < max_depth_m, ...)
//   * an unreadable file                 "FILE: cannot open ..."
// The accepted ranges include every stage constructor's config-only
// preconditions; limits that also depend on the camera (the normals'
// exactness bound on field of view x max_depth_m) are left to the stage.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "fuse/traversability_map.hpp"
#include "normals/normals.hpp"

namespace travd {

// Offline replay of recorded sequences.
struct ReplayConfig {
  // Frames whose accelerometer gravity and pose disagree by more than this are
  // reported (the pose or the IMU is wrong).
  double max_gravity_disagreement_deg = 3.0;
  // Largest depth-to-pose / depth-to-IMU timestamp gap still paired.
  double max_time_difference_s = 0.05;
};

struct TravdConfig {
  NormalsConfig normals;
  GridConfig grid;
  LabelConfig label;
  FuseConfig fuse;
  ReplayConfig replay;
};

// Reads and parses path; errors name path.
TravdConfig load_config(const std::string& path);
// Parses TOML text; errors name source_name.
TravdConfig parse_config(std::string_view text, const std::string& source_name);

// The effective values as TOML that parse_config accepts and reads back to the
// same values, every key commented with its unit, range and default.
std::string to_toml(const TravdConfig& config);

// Every accepted key as "table.key", in file order (for documentation checks).
std::vector<std::string> config_keys();

}  // namespace travd
