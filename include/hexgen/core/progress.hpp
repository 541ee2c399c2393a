// hexgen/core/progress.hpp
// Progress and cancellation for long-running stages.
//
// A stage calls progress(stage_name, fraction in [0,1]) now and then; if the callback returns false the
// stage stops and throws hexgen::Cancelled. Callbacks are plain function pointers plus user data, so a
// host keeps its own state without std::function on hot paths.
#pragma once
#include <string_view>

#include "error.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Thrown when a progress callback asked to stop.
struct Cancelled : Error {
    explicit Cancelled(std::string_view stage) : Error("cancelled during stage '" + std::string(stage) + "'") {}
};

struct Progress {
    /// Returns false to cancel. May be null.
    bool (*callback)(void* user, std::string_view stage, double fraction) = nullptr;
    void* user = nullptr;

    /// Reports progress; throws Cancelled if the callback asks to stop.
    void report(std::string_view stage, double fraction) const {
        if (callback && !callback(user, stage, fraction)) throw Cancelled(stage);
    }
};

HEXGEN_NAMESPACE_END
