// The strict TOML loader and writer over the field table (config_table.hpp).
#include "config/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <variant>

#include <sys/types.h>
#include <toml++/toml.h>

#include "config/config_table.hpp"
#include "core/error.hpp"
#include "core/value_range.hpp"

namespace travd {
namespace {

using namespace config_table;

static_assert(std::is_same_v<mode_t, std::uint32_t> && std::is_same_v<unsigned, std::uint32_t>,
              "config_table::FieldRef lists std::uint32_t for the mode_t and unsigned members");

template <typename Ref>
struct IsIntegerRef : std::false_type {};
template <typename T>
struct IsIntegerRef<IntegerRef<T>> : std::bool_constant<std::is_integral_v<T> && !std::is_same_v<T, bool>> {};

std::string format_octal(std::int64_t value) {
  char text[32];
  std::snprintf(text, sizeof text, "0o%llo", static_cast<unsigned long long>(value));
  return text;
}

std::string toml_string(const std::string& value) {
  std::string out = "\"";
  for (const char c : value) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        // TOML forbids raw control characters in a basic string: U+0000..U+001F
        // (tab aside, escaped above) and DEL, U+007F.
        if (static_cast<unsigned char>(c) < 0x20 || c == '\x7f') {
          char escape[8];
          std::snprintf(escape, sizeof escape, "\\u%04x", static_cast<unsigned>(c));
          out += escape;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

std::string full_key(const Field& field) { return std::string(field.table) + "." + std::string(field.key); }

std::string known_keys_of(std::string_view table) {
  std::string list;
  for (const Field& field : fields()) {
    if (field.table != table) continue;
    if (!list.empty()) list += ", ";
    list += field.key;
  }
  return list;
}

std::string known_tables() {
  std::string list;
  for (const std::string_view table : tables()) {
    if (!list.empty()) list += ", ";
    list += "[" + std::string(table) + "]";
  }
  return list;
}

// The config text of a rotation a row holds; only a signed axis permutation
// has one (the loader never stores anything else).
std::string axes_text(const Field& field, const Eigen::Matrix3d& rotation) {
  if (std::optional<std::string> text = axes_from_rotation(rotation)) return *text;
  throw std::invalid_argument("to_toml: '" + full_key(field) + "' holds a rotation that is no signed axis permutation");
}

// ------------------------------------------------------------ parsing

int line_of(const toml::node& node) { return static_cast<int>(node.source().begin.line); }

// Entries of a TOML table in file order (toml++ keeps them sorted by key), so
// the first error reported is the first in the file.
std::vector<std::pair<std::string_view, const toml::node*>> in_file_order(const toml::table& table) {
  std::vector<std::pair<std::string_view, const toml::node*>> entries;
  for (auto&& [key, node] : table) entries.emplace_back(key.str(), &node);
  std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    const auto& pa = a.second->source().begin;
    const auto& pb = b.second->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
  return entries;
}

class FieldSetter {
 public:
  FieldSetter(const std::string& source, const Field& field, const toml::node& node, TravdConfig& config)
      : source_(source), field_(field), node_(node), config_(config) {}

  void operator()(FloatRef ref) const {
    double value = 0.0;
    if (const auto* f = node_.as_floating_point()) {
      value = f->get();
    } else if (const auto* i = node_.as_integer()) {
      value = static_cast<double>(i->get());
    } else {
      fail("expected a number, got " + type_name(node_));
    }
    if (!field_.range.contains(value)) {
      fail("must be in " + format_range(field_.range, false) + unit_suffix() + ", got " + format_number(value));
    }
    ref(config_) = value;
  }

  template <typename T>
    requires IsIntegerRef<IntegerRef<T>>::value
  void operator()(IntegerRef<T> ref) const {
    const auto* i = node_.as_integer();
    if (i == nullptr) {
      fail(node_.is_floating_point() ? "expected an integer, got a float (write it without a decimal point)"
                                     : "expected an integer, got " + type_name(node_));
    }
    const std::int64_t value = i->get();
    if (!field_.range.contains(static_cast<double>(value))) {
      if (field_.unit == "octal") {
        fail("must be permission bits in [0o0, 0o777], got " +
             (value < 0 || value > 0xFFFF ? std::to_string(value) : format_octal(value)));
      }
      fail("must be in " + format_range(field_.range, true) + unit_suffix() + ", got " + std::to_string(value));
    }
    if (!std::in_range<T>(value)) {  // a row whose range exceeds its member's type
      throw std::logic_error("config table: the range of '" + full_key(field_) + "' exceeds its member's type");
    }
    ref(config_) = static_cast<T>(value);
  }

  void operator()(BoolRef ref) const {
    const auto* b = node_.as_boolean();
    if (b == nullptr) fail("expected true or false, got " + type_name(node_));
    ref(config_) = b->get();
  }

  void operator()(ChoiceRef ref) const {
    const auto* s = node_.as_string();
    if (s == nullptr) fail("expected a string, got " + type_name(node_));
    if (!ref.set(config_, s->get())) {
      fail("must be one of \"" + ref.choices("\", \"") + "\", got " + toml_string(s->get()));
    }
  }

  void operator()(StringRef ref) const {
    const auto* s = node_.as_string();
    if (s == nullptr) fail("expected a string, got " + type_name(node_));
    const std::string& value = s->get();
    // Every string ends up in a C call (shm_open, bind, getaddrinfo, open),
    // which would silently stop at the NUL and use a different name.
    if (value.find('\0') != std::string::npos) fail("must not contain a NUL character, got " + toml_string(value));
    if (field_.validate != nullptr) {
      if (const std::string why = field_.validate(value); !why.empty()) fail(why);
    }
    ref(config_) = value;
  }

  void operator()(AxesRef ref) const {
    const auto* s = node_.as_string();
    if (s == nullptr) fail("expected a string, got " + type_name(node_));
    if (const std::string why = parse_axis_permutation(s->get(), ref(config_)); !why.empty()) fail(why);
  }

 private:
  [[nodiscard]] std::string unit_suffix() const {
    if (field_.unit == "octal") return {};
    return field_.unit.empty() ? std::string() : " " + std::string(field_.unit);
  }
  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(source_, line_of(node_), "key '" + full_key(field_) + "': " + message);
  }

  const std::string& source_;
  const Field& field_;
  const toml::node& node_;
  TravdConfig& config_;
};

// Throws at the first relation that does not hold, at the first of its keys
// the file sets (line 0, the file alone, when it sets none).
void check_relations(std::span<const Relation> relations, const TravdConfig& config,
                     const std::map<std::string, int, std::less<>>& key_lines, const std::string& source_name) {
  for (const Relation& relation : relations) {
    const std::string message = relation.violation(config);
    if (message.empty()) continue;
    std::string_view reported = relation.keys[0];
    int line = 0;
    for (const std::string_view key : relation.keys) {
      if (const auto it = key_lines.find(key); it != key_lines.end()) {
        reported = key;
        line = it->second;
        break;
      }
    }
    throw InputError(source_name, line, "key '" + std::string(reported) + "': " + message);
  }
}

TravdConfig parse(std::string_view text, const std::string& source_name, bool for_daemon) {
  toml::table document;
  try {
    document = toml::parse(text, source_name);
  } catch (const toml::parse_error& error) {
    throw InputError(source_name, static_cast<int>(error.source().begin.line),
                     "TOML syntax error: " + std::string(error.description()));
  }

  TravdConfig config;
  std::map<std::string, int, std::less<>> key_lines;  // "table.key" -> line, for relations
  const std::span<const std::string_view> known = tables();
  const std::span<const Field> rows = fields();
  for (const auto& [table_name, table_node] : in_file_order(document)) {
    if (std::find(known.begin(), known.end(), table_name) == known.end()) {
      const std::string what = table_node->is_table() ? "unknown table '[" + std::string(table_name) + "]'"
                                                      : "key '" + std::string(table_name) + "': not inside a table";
      throw InputError(source_name, line_of(*table_node), what + " (known tables: " + known_tables() + ")");
    }
    const toml::table* table = table_node->as_table();
    if (table == nullptr) {
      throw InputError(source_name, line_of(*table_node),
                       "key '" + std::string(table_name) + "': expected a table, got " + type_name(*table_node));
    }
    for (const auto& [key, node] : in_file_order(*table)) {
      // Plain copies for the lambda: clang 14 (the fuzz build) cannot capture
      // structured bindings, which C++20 allows.
      const auto this_table = table_name;
      const auto this_key = key;
      const auto field = std::find_if(rows.begin(), rows.end(), [&](const Field& f) {
        return f.table == this_table && f.key == this_key;
      });
      if (field == rows.end()) {
        throw InputError(source_name, line_of(*node),
                         "key '" + std::string(table_name) + "." + std::string(key) + "': unknown key (known in [" +
                             std::string(table_name) + "]: " + known_keys_of(table_name) + ")");
      }
      std::visit(FieldSetter(source_name, *field, *node, config), field->ref);
      key_lines[full_key(*field)] = line_of(*node);
    }
  }

  check_relations(relations(), config, key_lines, source_name);
  if (for_daemon) check_relations(daemon_relations(), config, key_lines, source_name);
  return config;
}

std::string read_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open config: ") + std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, "cannot read config");
  return text;
}

}  // namespace

TravdConfig parse_config(std::string_view text, const std::string& source_name) {
  return parse(text, source_name, false);
}
TravdConfig parse_daemon_config(std::string_view text, const std::string& source_name) {
  return parse(text, source_name, true);
}
TravdConfig load_config(const std::string& path) { return parse_config(read_config(path), path); }
TravdConfig load_daemon_config(const std::string& path) { return parse_daemon_config(read_config(path), path); }

std::string to_toml(const TravdConfig& config) {
  TravdConfig effective = config;  // the accessors take a mutable config
  TravdConfig defaults;
  std::string out = "# travd configuration (effective values)\n";
  for (const std::string_view table : tables()) {
    out += "\n[" + std::string(table) + "]\n";
    for (const Field& field : fields()) {
      if (field.table != table) continue;
      std::string value, default_value, range, choices;
      std::visit(
          [&](auto ref) {
            using Ref = decltype(ref);
            if constexpr (std::is_same_v<Ref, FloatRef>) {
              value = format_number(ref(effective));
              default_value = format_number(ref(defaults));
              range = format_range(field.range, false);
            } else if constexpr (IsIntegerRef<Ref>::value) {
              if (field.unit == "octal") {
                value = format_octal(ref(effective));
                default_value = format_octal(ref(defaults));
                range = "[0o0, 0o777]";
              } else {
                value = std::to_string(ref(effective));
                default_value = std::to_string(ref(defaults));
                range = format_range(field.range, true);
              }
            } else if constexpr (std::is_same_v<Ref, BoolRef>) {
              value = ref(effective) ? "true" : "false";
              default_value = ref(defaults) ? "true" : "false";
            } else if constexpr (std::is_same_v<Ref, ChoiceRef>) {
              value = toml_string(std::string(ref.get(effective)));
              default_value = toml_string(std::string(ref.get(defaults)));
              choices = ref.choices("/");
            } else if constexpr (std::is_same_v<Ref, AxesRef>) {
              value = toml_string(axes_text(field, ref(effective)));
              default_value = toml_string(axes_text(field, ref(defaults)));
            } else {
              value = toml_string(ref(effective));
              default_value = toml_string(ref(defaults));
            }
          },
          field.ref);
      out += "# " + std::string(field.doc) + ".\n# ";
      if (!field.unit.empty() && field.unit != "octal") out += "unit " + std::string(field.unit) + ", ";
      if (!choices.empty()) out += "one of " + choices + ", ";
      if (!range.empty()) out += "range " + range + ", ";
      out += "default " + default_value + "\n" + std::string(field.key) + " = " + value + "\n";
    }
  }
  return out;
}

std::vector<std::string> config_keys() {
  std::vector<std::string> keys;
  for (const std::string_view table : tables()) {
    for (const Field& field : fields()) {
      if (field.table == table) keys.push_back(full_key(field));
    }
  }
  return keys;
}

}  // namespace travd
