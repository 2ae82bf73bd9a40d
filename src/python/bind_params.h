// Binds a parameter struct's table fields (params/struct_body.h) as read-write attributes,
// plus `fields` (the names in table order) and validate().
#pragma once

#include <pybind11/pybind11.h>

#include "composite_nav/params/table.h"

namespace composite_nav {

template <class P>
pybind11::class_<P> bindParams(pybind11::module_& m, const char* name) {
  pybind11::class_<P> cls(m, name);
  cls.def(pybind11::init<>()).def("validate", &P::validate);
  P::visitFields([&](const char* field, auto member, double, double) { cls.def_readwrite(field, member); });
  cls.def_property_readonly_static("fields", [](pybind11::object) {
    pybind11::list names;
    for (const auto& n : params::fieldNames<P>()) names.append(n);
    return names;
  });
  return cls;
}

}  // namespace composite_nav
