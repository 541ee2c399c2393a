// hexgen/core/error.hpp
// hexgen::Error: the one exception type for bad input and API misuse.
//
// Carries what is wrong and where: the file (may be empty for in-memory data), a 1-based line for text
// formats or a byte offset for binary ones (-1 when not applicable), and an element index (-1 when not
// applicable). what() is a complete one-line message, e.g.
//   "bunny.obj:12: face index 0 is invalid (OBJ indices are 1-based)".
#pragma once
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "config.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Where an error happened. Unknown fields stay at their defaults.
struct ErrorLocation {
    std::string file;              ///< path of the file, empty for in-memory input
    std::int64_t line = -1;        ///< 1-based line number in a text file
    std::int64_t byte_offset = -1; ///< byte offset in a binary file
    std::int64_t element = -1;     ///< index of the offending element (triangle, hex, ...)
};

/// Error for bad input, failed meshing and API misuse. what() gives the full message with location.
class Error : public std::runtime_error {
public:
    Error(const std::string& message, ErrorLocation where = {})
        : std::runtime_error(format(message, where)), message_(message), where_(std::move(where)) {}

    /// The message without location.
    const std::string& message() const noexcept { return message_; }
    /// Where it happened.
    const ErrorLocation& where() const noexcept { return where_; }

private:
    static std::string format(const std::string& message, const ErrorLocation& w) {
        std::ostringstream s;
        if (!w.file.empty()) s << w.file;
        if (w.line >= 0) s << (w.file.empty() ? "line " : ":") << w.line;
        if (w.byte_offset >= 0) s << (w.file.empty() ? "byte " : ": byte ") << w.byte_offset;
        if (!w.file.empty() || w.line >= 0 || w.byte_offset >= 0) s << ": ";
        s << message;
        if (w.element >= 0) s << " (element " << w.element << ")";
        return s.str();
    }
    std::string message_;
    ErrorLocation where_;
};

HEXGEN_NAMESPACE_END
