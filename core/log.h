#pragma once

#include <string>

// A thin logging facade: spdlog stays inside log.cc.
namespace pto::core::log {

enum class Level { kDebug, kInfo, kWarn, kError, kOff };

void setLevel(Level level);
[[nodiscard]] bool enabled(Level level);
void write(Level level, const std::string& message);
inline void debug(const std::string& m) { write(Level::kDebug, m); }
inline void info(const std::string& m) { write(Level::kInfo, m); }
inline void warn(const std::string& m) { write(Level::kWarn, m); }
inline void error(const std::string& m) { write(Level::kError, m); }

/// Routes OMPL's console messages into this log (OMPL's own level filter still applies first).
void routeOmplMessages();

}  // namespace pto::core::log
