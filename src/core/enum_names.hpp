// Names for enums that travd reads from config files and writes to status.
//
// Purpose: one table per enum, so parsing a config choice, printing it and
// listing the choices in an error message cannot disagree.
//
// Contract: an enum E opts in by declaring, in its own namespace (found by
// argument-dependent lookup),
//   constexpr std::array<EnumName<E>, N> enum_names(E) { return {{...}}; }
// with every enumerator once and distinct names. Header-only, constexpr, no
// allocation except in enum_choices().
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace travd {

template <typename E>
struct EnumName {
  E value;
  std::string_view name;
};

// The name of value; "?" for a value outside the table.
template <typename E>
constexpr std::string_view name_of(E value) {
  for (const EnumName<E>& entry : enum_names(E{})) {
    if (entry.value == value) return entry.name;
  }
  return "?";
}

template <typename E>
constexpr std::optional<E> enum_from_name(std::string_view name) {
  for (const EnumName<E>& entry : enum_names(E{})) {
    if (entry.name == name) return entry.value;
  }
  return std::nullopt;
}

// "a|b|c" with the given separator.
template <typename E>
std::string enum_choices(std::string_view separator = "|") {
  std::string out;
  for (const EnumName<E>& entry : enum_names(E{})) {
    if (!out.empty()) out += separator;
    out += entry.name;
  }
  return out;
}

}  // namespace travd
