// The body of a parameter struct, generated from its table (no include guard: included once
// inside each struct). Before including, define
//   CN_PARAMS_TABLE  the table to read, e.g. "composite_nav/params/navigation.def"
//   CN_PARAMS_SELF   the struct's name
// It declares every field with its default and
//   template <class V> static void visitFields(V&& v):
//     v(name, &Self::field, min, max) for every field in table order (bools: 0, 1; enums:
//     0, number of labels - 1), which table.h's checkRanges, the nodelets' config mapping
//     (ros/params.h) and the Python bindings use. Both macros are undefined again at the end.
#define CN_DOUBLE(n, d, lo, hi, g, desc) double n = d;
#define CN_INT(n, d, lo, hi, g, desc) int n = d;
#define CN_BOOL(n, d, g, desc) bool n = d;
#define CN_ENUM(n, T, d, g, desc, labels) T n = static_cast<T>(d);
#include CN_PARAMS_TABLE
#undef CN_DOUBLE
#undef CN_INT
#undef CN_BOOL
#undef CN_ENUM

template <class V>
static void visitFields(V&& v) {
#define CN_DOUBLE(n, d, lo, hi, g, desc) v(#n, &CN_PARAMS_SELF::n, lo, hi);
#define CN_INT(n, d, lo, hi, g, desc) v(#n, &CN_PARAMS_SELF::n, lo, hi);
#define CN_BOOL(n, d, g, desc) v(#n, &CN_PARAMS_SELF::n, 0, 1);
#define CN_ENUM(n, T, d, g, desc, labels) v(#n, &CN_PARAMS_SELF::n, 0, ::composite_nav::params::labelCount(labels) - 1);
#include CN_PARAMS_TABLE
#undef CN_DOUBLE
#undef CN_INT
#undef CN_BOOL
#undef CN_ENUM
}
#undef CN_PARAMS_TABLE
#undef CN_PARAMS_SELF
