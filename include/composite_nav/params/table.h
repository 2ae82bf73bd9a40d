/**
 * @file table.h
 * @brief Helpers for the parameter tables (`*.def` beside this file, doc/PARAMETERS.md).
 *
 * A table is an X-macro list: each line is one of
 *   CN_DOUBLE(name, default, min, max, group, description)
 *   CN_INT(name, default, min, max, group, description)
 *   CN_BOOL(name, default, group, description)
 *   CN_ENUM(name, Type, default, group, description, "label=value:meaning|...")
 * Ranges are inclusive. A user of a table defines the four macros, includes the .def, and
 * undefines them again. The structs, validate(), the nodelets' config
 * mappings and the Python bindings are written this way; cfg/param_table.py reads the same
 * files for the dynamic_reconfigure .cfg.
 */
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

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

}  // namespace params
}  // namespace composite_nav

