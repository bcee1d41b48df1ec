// The config's field table, private to src/config (and its tests, which
// generate cases from the rows): one row per TOML key,
// binding "table.key" to the TravdConfig member it sets, with its range, unit
// and documentation; plus the relations between keys.
//
// Purpose: the loader (config.cpp) parses, range-checks and prints every key
// by reading these rows, so adding a key is adding one row (config_table.cpp).
//
// Contract: the rows' references go through a TravdConfig& and return the
// member; each kind below is one C++ member type. An integer row's range lies
// within its member's type.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include <Eigen/Core>

#include "config/config.hpp"
#include "core/value_range.hpp"

namespace travd::config_table {

using FloatRef = double& (*)(TravdConfig&);
template <typename T>
using IntegerRef = T& (*)(TravdConfig&);
using BoolRef = bool& (*)(TravdConfig&);
using StringRef = std::string& (*)(TravdConfig&);
// A signed axis permutation ("z,-x,-y"), held as its rotation (core/axis_permutation.hpp).
using AxesRef = Eigen::Matrix3d& (*)(TravdConfig&);
// An enum key: read and written by name (core/enum_names.hpp).
struct ChoiceRef {
  std::string_view (*get)(const TravdConfig&);
  bool (*set)(TravdConfig&, std::string_view);  // false: not one of the names
  std::string (*choices)(std::string_view separator);
};
// The integer member types of the config (mode_t and unsigned are std::uint32_t here).
using FieldRef = std::variant<FloatRef, IntegerRef<int>, IntegerRef<std::uint16_t>, IntegerRef<std::uint32_t>,
                              BoolRef, StringRef, AxesRef, ChoiceRef>;

// Numeric interval; open ends are written "(" / ")". A stage that validates
// its own config (odometry/odometry_config.hpp) states its ranges in this
// form and the table uses them, so both check the same range.
using Range = ValueRange;

struct Field {
  std::string_view table;
  std::string_view key;
  FieldRef ref;
  Range range;            // numeric keys only; other rows pass {}
  std::string_view unit;  // "" when dimensionless; "octal" for permission bits
  std::string_view doc;
  // string keys: returns "" when the value is usable, else why not.
  std::string (*validate)(const std::string&) = nullptr;
};

// A relation between keys; violation() returns "" when it holds. The error is
// reported at the first of keys that the file sets.
struct Relation {
  std::array<std::string_view, 2> keys;
  std::string (*violation)(const TravdConfig&);
};

// In file order.
std::span<const std::string_view> tables();
// In file order within each table.
std::span<const Field> fields();
std::span<const Relation> relations();
// Relations only the daemon needs (parse_daemon_config: `travd run` and
// `travd check-config`), e.g. daemon.source = "replay" needs replay.sequence_dir.
std::span<const Relation> daemon_relations();

}  // namespace travd::config_table
