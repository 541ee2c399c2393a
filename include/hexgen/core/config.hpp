// hexgen/core/config.hpp
// Library version, the versioned inline namespace and the invariant assertion macro.
//
// HEXGEN_ASSERT(cond, msg) checks an internal invariant. A host may define it before including any
// hexgen header (for example to throw, to log, or to compile it out); by default it throws
// hexgen::InvariantError so that a bug never silently produces a wrong mesh.
#pragma once

#define HEXGEN_VERSION_MAJOR 0
#define HEXGEN_VERSION_MINOR 1
#define HEXGEN_VERSION_PATCH 0
#define HEXGEN_VERSION_STRING "0.1.0"

// Every public name lives in hexgen::v0 (inline), so two hexgen versions linked into one program
// do not silently clash (ODR) while users keep writing hexgen::name.
#define HEXGEN_NAMESPACE_BEGIN namespace hexgen { inline namespace v0 {
#define HEXGEN_NAMESPACE_END } }

#include <stdexcept>
#include <string>

HEXGEN_NAMESPACE_BEGIN
/// Thrown by the default HEXGEN_ASSERT when an internal invariant fails (a bug in hexgen, not bad input).
struct InvariantError : std::logic_error {
    using std::logic_error::logic_error;
};
namespace detail {
[[noreturn]] inline void assert_fail(const char* cond, const char* msg, const char* file, int line) {
    throw InvariantError(std::string("hexgen invariant failed: ") + cond + " (" + msg + ") at " + file + ":" +
                         std::to_string(line));
}
}  // namespace detail
HEXGEN_NAMESPACE_END

#ifndef HEXGEN_ASSERT
#define HEXGEN_ASSERT(cond, msg) \
    ((cond) ? (void)0 : ::hexgen::detail::assert_fail(#cond, msg, __FILE__, __LINE__))
#endif
