/**
 * @file table.h
 * @brief Helpers for the parameter tables (`*.def` beside this file, doc/PARAMETERS.md).
 *
 * A table is an X-macro list, read once per struct by struct_body.h; each line is one of
 *   CN_DOUBLE(name, default, min, max, group, description)
 *   CN_INT(name, default, min, max, group, description)
 *   CN_BOOL(name, default, group, description)
 *   CN_ENUM(name, Type, default, group, description, "label=value:meaning|...")
 * Ranges are inclusive. struct_body.h declares a struct's fields and its visitFields();
 * validate() (checkRanges), the nodelets' config mappings (ros/params.h) and the Python
 * bindings use that visitor; cfg/param_table.py reads the same files for the .cfg.
 */
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace composite_nav {
namespace params {

/** Number of labels of a CN_ENUM ("a=0:x|b=1:y" has 2): the enum's values are 0..count-1. */
constexpr int labelCount(const char* labels) {
  int n = 1;
  for (const char* c = labels; *c; ++c)
    if (*c == '|') ++n;
  return n;
}

/** Throws std::invalid_argument "<owner>: <name> = <value> must be in [lo, hi]" (NaN fails). */
template <typename T>
void checkRange(const char* owner, const char* name, T value, T lo, T hi) {
  if (value >= lo && value <= hi) return;
  std::ostringstream os;
  os << owner << ": " << name << " = " << value << " must be in [" << lo << ", " << hi << "]";
  throw std::invalid_argument(os.str());
}

/** A field's value as a number: enums and bools as their integer value. */
template <typename T>
double asNumber(const T& v) {
  if constexpr (std::is_enum_v<T>)
    return static_cast<double>(static_cast<int>(v));
  else
    return static_cast<double>(v);
}

/** Every field of `p` within its table range (P::visitFields); throws naming the first bad one. */
template <class P>
void checkRanges(const P& p, const char* owner) {
  P::visitFields([&](const char* name, auto member, double lo, double hi) {
    checkRange<double>(owner, name, asNumber(p.*member), lo, hi);
  });
}

/** The table's field names in order. */
template <class P>
std::vector<std::string> fieldNames() {
  std::vector<std::string> names;
  P::visitFields([&](const char* name, auto, double, double) { names.emplace_back(name); });
  return names;
}

}  // namespace params
}  // namespace composite_nav

