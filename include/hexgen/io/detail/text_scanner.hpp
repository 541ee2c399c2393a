// hexgen/io/detail/text_scanner.hpp
// TextScanner: a fast, locale-independent cursor over an in-memory text buffer, shared by the text
// readers (OBJ, ASCII STL, OFF, ASCII PLY and the text hex-mesh formats).
//
// Input: the bytes (std::string_view, not owned) and the file name used in error messages.
// It tracks the 1-based line number, skips blanks, comments and newlines on request, and parses
// numbers with std::from_chars (accepting a leading '+', which from_chars does not). Every failure
// goes through fail(), which throws hexgen::Error naming the file and the current line.
#pragma once
#include <charconv>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>

#include "../../core/error.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

class TextScanner {
public:
    TextScanner(std::string_view text, std::string_view file) : p_(text.data()), end_(text.data() + text.size()), begin_(text.data()), file_(file) {}

    /// True when a trailing backslash before a newline joins two lines (OBJ line continuation).
    bool line_continuation = false;

    bool eof() const { return p_ >= end_; }
    char peek() const { return p_ < end_ ? *p_ : '\0'; }
    char peek(std::size_t k) const { return p_ + k < end_ ? p_[k] : '\0'; }
    std::int64_t line() const { return line_; }
    std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }
    std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
    const char* position() const { return p_; }
    void advance(std::size_t k = 1) { p_ = (k > remaining()) ? end_ : p_ + k; }

    /// Skips spaces, tabs, '\r', '\f', '\v' (and, with line_continuation, "\\\n"), never a newline.
    void skip_blanks() {
        while (p_ < end_) {
            const char c = *p_;
            if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
                ++p_;
            } else if (c == '\\' && line_continuation && continuation_here()) {
                // "\\" then optional '\r' then '\n'
                ++p_;
                if (p_ < end_ && *p_ == '\r') ++p_;
                ++p_;
                ++line_;
            } else {
                break;
            }
        }
    }
    /// True at the end of the line (or the data) after skipping blanks.
    bool at_eol() {
        skip_blanks();
        return p_ >= end_ || *p_ == '\n';
    }
    /// Moves past the next newline (or to the end of the data).
    void next_line() {
        while (p_ < end_) {
            const char* nl = static_cast<const char*>(std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_)));
            if (!nl) {
                p_ = end_;
                return;
            }
            const bool joined = line_continuation && joined_before(nl);
            p_ = nl + 1;
            ++line_;
            if (!joined) return;
        }
    }
    /// Skips blanks, newlines and, when comment != 0, comments from that character to the line end.
    void skip_space(char comment = '\0') {
        while (p_ < end_) {
            const char c = *p_;
            if (c == '\n') {
                ++line_;
                ++p_;
            } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
                ++p_;
            } else if (comment != '\0' && c == comment) {
                next_line();
            } else {
                break;
            }
        }
    }
    /// The next run of non-space characters on this line (empty at end of line). Does not skip newlines.
    std::string_view token() {
        skip_blanks();
        const char* s = p_;
        while (p_ < end_ && !is_space(*p_)) ++p_;
        return {s, static_cast<std::size_t>(p_ - s)};
    }
    /// Like token() but first skips newlines and comments.
    std::string_view next_token(char comment = '\0') {
        skip_space(comment);
        return token();
    }
    /// The rest of the current line without its newline (and without a trailing '\r'); stays before the newline.
    std::string_view rest_of_line() {
        skip_blanks();
        const char* s = p_;
        while (p_ < end_ && *p_ != '\n') ++p_;
        const char* e = p_;
        while (e > s && (e[-1] == '\r' || e[-1] == ' ' || e[-1] == '\t')) --e;
        return {s, static_cast<std::size_t>(e - s)};
    }

    /// Parses a double at the cursor (after blanks on this line). Returns false (cursor unchanged) when
    /// there is no number. Accepts "inf"/"nan" spellings (the caller checks finiteness).
    bool parse_double(double& out) {
        skip_blanks();
        const char* s = p_;
        if (s < end_ && *s == '+') {
            ++s;
            if (s < end_ && *s == '-') return false;
        }
        auto r = std::from_chars(s, end_, out, std::chars_format::general);
        if (r.ec == std::errc::result_out_of_range) {
            // overflow / underflow: report as non-finite or zero rather than "no number"
            const char* q = r.ptr;
            bool neg = (*p_ == '-');
            double mag = HUGE_VAL;
            // decide by the exponent sign: a negative exponent underflows to zero
            for (const char* t = s; t < q; ++t)
                if (*t == 'e' || *t == 'E') {
                    mag = (t + 1 < q && t[1] == '-') ? 0.0 : HUGE_VAL;
                    break;
                }
            out = neg ? -mag : mag;
            if (!ends_token(q)) return false;
            p_ = q;
            return true;
        }
        if (r.ec != std::errc() || !ends_token(r.ptr)) return false;
        p_ = r.ptr;
        return true;
    }
    /// Parses a signed integer at the cursor (after blanks on this line). Returns false when absent or
    /// out of the int64 range. When stop_at_slash, '/' also ends the number (OBJ "f 1/2/3").
    bool parse_int(std::int64_t& out, bool stop_at_slash = false) {
        skip_blanks();
        const char* s = p_;
        if (s < end_ && *s == '+') {
            ++s;
            if (s < end_ && *s == '-') return false;
        }
        auto r = std::from_chars(s, end_, out, 10);
        if (r.ec != std::errc()) return false;
        if (!(r.ptr >= end_ || is_space(*r.ptr) || (stop_at_slash && *r.ptr == '/'))) return false;
        p_ = r.ptr;
        return true;
    }

    /// Reads a double (skipping newlines and comments first when comment != 0 or multiline), or fails.
    double read_double(const char* what, bool multiline = false, char comment = '\0') {
        if (multiline) skip_space(comment);
        double v;
        if (!parse_double(v)) fail(std::string("expected a number for ") + what + describe_here());
        return v;
    }
    std::int64_t read_int(const char* what, bool multiline = false, char comment = '\0') {
        if (multiline) skip_space(comment);
        std::int64_t v;
        if (!parse_int(v)) fail(std::string("expected an integer for ") + what + describe_here());
        return v;
    }

    /// " (found 'xyz')" or " (found end of line)" for error messages.
    std::string describe_here() const {
        const char* s = p_;
        if (s >= end_) return " (found end of file)";
        if (*s == '\n' || *s == '\r') return " (found end of line)";
        const char* e = s;
        while (e < end_ && !is_space(*e) && e - s < 24) ++e;
        std::string t(s, e);
        for (char& c : t)
            if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
        return " (found '" + t + "')";
    }

    [[noreturn]] void fail(const std::string& message, std::int64_t element = -1) const {
        ErrorLocation w;
        w.file = std::string(file_);
        w.line = line_;
        w.element = element;
        throw Error(message, std::move(w));
    }

    static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

private:
    bool ends_token(const char* q) const { return q >= end_ || is_space(*q) || *q == '#'; }
    bool continuation_here() const {
        const char* q = p_ + 1;
        if (q < end_ && *q == '\r') ++q;
        return q < end_ && *q == '\n';
    }
    // True when the newline at nl is preceded by a backslash (optionally followed by '\r').
    bool joined_before(const char* nl) const {
        const char* q = nl;
        if (q > begin_ && q[-1] == '\r') --q;
        return q > begin_ && q[-1] == '\\';
    }

    const char* p_;
    const char* end_;
    const char* begin_;
    std::string_view file_;
    std::int64_t line_ = 1;
};

}  // namespace detail
HEXGEN_NAMESPACE_END
