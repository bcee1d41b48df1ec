// Tests generated from the config's field table (src/config/config_table.cpp):
// every numeric key's range is enforced at both ends and documented in
// config/default.toml as the table has it, so a range deleted or changed in
// the table fails here rather than letting `robot_height_m = -3` through.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <variant>

#include "config/config.hpp"
#include "config/config_table.hpp"
#include "core/value_range.hpp"
#include "io/test_files.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using travd::config_table::Field;
using travd::config_table::FloatRef;
using travd::config_table::IntegerRef;
using travd::config_table::Range;
using travd::test::input_error_message;

namespace {

const std::string kSource = "gen.toml";

// Numeric keys allowed to have no range. None today: a numeric row whose
// range is deleted must be listed here on purpose, or this file fails.
const std::set<std::string> kUnboundedKeys = {};

std::string full_key(const Field& field) { return std::string(field.table) + "." + std::string(field.key); }

bool is_float(const Field& field) { return std::holds_alternative<FloatRef>(field.ref); }
bool is_integer(const Field& field) {
  return std::holds_alternative<IntegerRef<int>>(field.ref) ||
         std::holds_alternative<IntegerRef<std::uint16_t>>(field.ref) ||
         std::holds_alternative<IntegerRef<std::uint32_t>>(field.ref);
}

// The text a value is written as in the generated file.
std::string value_text(const Field& field, double value) {
  if (is_integer(field)) return std::to_string(static_cast<long long>(value));
  return travd::format_number(value);
}

// The range as the loader prints it in its refusal.
std::string range_text(const Field& field) {
  if (field.unit == "octal") return "permission bits in [0o0, 0o777]";
  const auto bound = [&](double v) { return value_text(field, v); };
  return "must be in " + std::string(field.range.min_open ? "(" : "[") + bound(field.range.min) + ", " +
         bound(field.range.max) + (field.range.max_open ? ")" : "]");
}

// The file sets only this key, on line 3.
std::string setting(const Field& field, const std::string& value) {
  return "# generated\n[" + std::string(field.table) + "]\n" + std::string(field.key) + " = " + value + "\n";
}

// "" when the loader takes the value; else its message.
std::string outcome(const Field& field, const std::string& value) {
  try {
    (void)travd::parse_config(setting(field, value), kSource);
    return {};
  } catch (const travd::InputError& error) {
    return error.what();
  }
}

std::string prefix(const Field& field) { return kSource + ":3: key '" + full_key(field) + "': "; }

// The value's own range check passed: the loader checks every key's value
// as it reads it and the relations between keys only afterwards, so a
// relation's refusal (the other key at its default) still means the range
// took the value.
void check_accepted(const Field& field, double value) {
  const std::string text = value_text(field, value);
  INFO(full_key(field) << " = " << text << " must be accepted");
  const std::string message = outcome(field, text);
  CHECK_THAT(message, !Contains(prefix(field) + "must be"));
  CHECK_THAT(message, !Contains("expected"));
}

void check_refused(const Field& field, double value) {
  const std::string text = value_text(field, value);
  INFO(full_key(field) << " = " << text << " must be refused");
  CHECK_THAT(outcome(field, text), StartsWith(prefix(field)) && Contains(range_text(field)));
}

// The nearest value the key's type can hold beyond v, towards `towards`.
double step(const Field& field, double v, double towards) {
  if (is_integer(field)) return towards > v ? v + 1.0 : v - 1.0;
  return std::nextafter(v, towards);
}

}  // namespace

TEST_CASE("every numeric key has a range, enforced just inside and just outside both ends", "[config]") {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int numeric = 0;
  for (const Field& field : travd::config_table::fields()) {
    const std::string key = full_key(field);
    INFO(key);
    if (!is_float(field) && !is_integer(field)) {
      // Rows of other kinds carry no range (they pass {}).
      CHECK(field.range.min == -kInf);
      CHECK(field.range.max == kInf);
      continue;
    }
    ++numeric;
    if (kUnboundedKeys.count(key) != 0) continue;
    const Range& r = field.range;
    REQUIRE(std::isfinite(r.min));
    REQUIRE(std::isfinite(r.max));
    REQUIRE(r.min < r.max);
    if (is_integer(field)) {
      // Integer rows are closed: a bound the key cannot reach would be a typo.
      CHECK_FALSE(r.min_open);
      CHECK_FALSE(r.max_open);
      CHECK(r.min == std::floor(r.min));
      CHECK(r.max == std::floor(r.max));
    }
    // At an open end the end itself is the first value refused.
    const double low_refused = r.min_open ? r.min : step(field, r.min, -kInf);
    const double low_accepted = r.min_open ? step(field, r.min, kInf) : r.min;
    const double high_refused = r.max_open ? r.max : step(field, r.max, kInf);
    const double high_accepted = r.max_open ? step(field, r.max, -kInf) : r.max;
    check_refused(field, low_refused);
    check_accepted(field, low_accepted);
    check_accepted(field, high_accepted);
    check_refused(field, high_refused);
    if (is_float(field)) {
      check_refused(field, std::nan(""));
      check_refused(field, kInf);
      check_refused(field, -kInf);
    }
  }
  CHECK(numeric > 0);
}

TEST_CASE("the generated values read back exactly (nearest doubles survive the TOML text)", "[config]") {
  // "Just beyond an end" is the next double: this holds only if the writer's
  // shortest text and the TOML reader keep every bit, subnormals included.
  for (const double v : {0.0, 0.005, 0.01, 1.0, -5.0, 9.0}) {
    for (const double beyond : {std::nextafter(v, -1e9), std::nextafter(v, 1e9)}) {
      const std::string text = travd::format_number(beyond);
      INFO(text);
      CHECK(travd::parse_config("[pose]\ncamera_x_m = " + text + "\n", kSource).pose.mount.camera_x_m == beyond);
    }
  }
}

namespace {

// config/default.toml as table -> key -> the comment lines above the key.
std::map<std::string, std::map<std::string, std::string>> default_toml_keys() {
  std::istringstream in(travd::test::read_file(std::string(TRAVD_CONFIG_DIR) + "/default.toml"));
  std::map<std::string, std::map<std::string, std::string>> keys;
  std::string table, comment, line;
  const std::regex table_line(R"(^\[([a-z_]+)\]\s*$)");
  const std::regex key_line(R"(^([a-z_0-9]+) = )");
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, table_line)) {
      table = m[1];
      comment.clear();
    } else if (!line.empty() && line[0] == '#') {
      comment += line + "\n";
    } else if (std::regex_search(line, m, key_line)) {
      keys[table][m[1]] = comment;
      comment.clear();
    } else {
      comment.clear();
    }
  }
  return keys;
}

// A bound as written in default.toml: decimal, 0x hex or 0o octal.
double parse_bound(const std::string& text) {
  if (text.rfind("0x", 0) == 0) return static_cast<double>(std::stoll(text.substr(2), nullptr, 16));
  if (text.rfind("0o", 0) == 0) return static_cast<double>(std::stoll(text.substr(2), nullptr, 8));
  return std::stod(text);
}

}  // namespace

TEST_CASE("config/default.toml holds exactly the table's keys, each numeric one with the table's range", "[config]") {
  const auto documented = default_toml_keys();
  std::set<std::string> in_file;
  for (const auto& [table, keys] : documented) {
    for (const auto& [key, comment] : keys) in_file.insert(table + "." + key);
  }
  const std::vector<std::string> keys = travd::config_keys();
  CHECK(in_file == std::set<std::string>(keys.begin(), keys.end()));

  const std::regex range_re(R"([Rr]ange ([\[(])([-+0-9a-fA-Fox.e]+), ([-+0-9a-fA-Fox.e]+)([\])]))");
  for (const Field& field : travd::config_table::fields()) {
    if (!is_float(field) && !is_integer(field)) continue;
    const std::string key = full_key(field);
    INFO(key);
    const auto table = documented.find(std::string(field.table));
    REQUIRE(table != documented.end());
    const auto entry = table->second.find(std::string(field.key));
    REQUIRE(entry != table->second.end());
    std::smatch m;
    REQUIRE(std::regex_search(entry->second, m, range_re));
    INFO("documented: " << m[0]);
    CHECK((m[1] == "(") == field.range.min_open);
    CHECK(parse_bound(m[2]) == field.range.min);
    CHECK(parse_bound(m[3]) == field.range.max);
    CHECK((m[4] == ")") == field.range.max_open);
  }
}
