#include "pto/core/log.h"

#include <ompl/util/Console.h>
#include <spdlog/spdlog.h>

namespace pto::core::log {
namespace {

spdlog::level::level_enum toSpd(Level level) {
  switch (level) {
    case Level::kDebug:
      return spdlog::level::debug;
    case Level::kInfo:
      return spdlog::level::info;
    case Level::kWarn:
      return spdlog::level::warn;
    case Level::kError:
      return spdlog::level::err;
    case Level::kOff:
      return spdlog::level::off;
  }
  return spdlog::level::info;
}

class OmplHandler : public ompl::msg::OutputHandler {
 public:
  void log(const std::string& text, ompl::msg::LogLevel level, const char* filename,
           int line) override {
    Level l = Level::kInfo;
    if (level == ompl::msg::LOG_DEBUG || level == ompl::msg::LOG_DEV1 ||
        level == ompl::msg::LOG_DEV2) {
      l = Level::kDebug;
    } else if (level == ompl::msg::LOG_WARN) {
      l = Level::kWarn;
    } else if (level == ompl::msg::LOG_ERROR) {
      l = Level::kError;
    }
    write(l, std::string("ompl: ") + text + " (" + filename + ":" + std::to_string(line) + ")");
  }
};

}  // namespace

void setLevel(Level level) { spdlog::set_level(toSpd(level)); }

bool enabled(Level level) { return spdlog::should_log(toSpd(level)); }

void write(Level level, const std::string& message) { spdlog::log(toSpd(level), message); }

void routeOmplMessages() {
  static OmplHandler handler;
  ompl::msg::useOutputHandler(&handler);
}

}  // namespace pto::core::log
