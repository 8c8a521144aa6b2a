#pragma once

#include <string>

// A thin logging facade: spdlog stays inside log.cc.
namespace pto::core::log {

enum class Level { kTrace, kDebug, kInfo, kWarn, kError, kOff };
/// kText: "2026-12-13T18:00:00.123 info message"; kJson: one JSON object per line with "time",
/// "level" and "msg".
enum class Format { kText, kJson };

void setLevel(Level level);
/// Sends the log to standard error in the given format (the default: standard output, text).
void useStderr(Format format);
[[nodiscard]] bool enabled(Level level);
void write(Level level, const std::string& message);
inline void debug(const std::string& m) { write(Level::kDebug, m); }
inline void info(const std::string& m) { write(Level::kInfo, m); }
inline void warn(const std::string& m) { write(Level::kWarn, m); }
inline void error(const std::string& m) { write(Level::kError, m); }

/// Routes OMPL's console messages into this log (OMPL's own level filter still applies first).
void routeOmplMessages();

}  // namespace pto::core::log
