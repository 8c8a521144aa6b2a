#include "pto/core/base/log.h"

#include <ompl/util/Console.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cstdio>

namespace pto::core::log {
namespace {

spdlog::level::level_enum toSpd(Level level) {
  switch (level) {
    case Level::kTrace:
      return spdlog::level::trace;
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

std::atomic<bool> json{false};

std::string jsonEscaped(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 8);
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", static_cast<unsigned>(c));
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out;
}

}  // namespace

void useStderr(Format format) {
  auto logger = spdlog::stderr_logger_mt("pto-stderr");
  const auto level = spdlog::get_level();
  if (format == Format::kJson) {
    logger->set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%e%z","level":"%l","msg":"%v"})");
  } else {
    logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %v");
  }
  json.store(format == Format::kJson);
  spdlog::set_default_logger(logger);
  spdlog::set_level(level);
}

void setLevel(Level level) { spdlog::set_level(toSpd(level)); }

bool enabled(Level level) { return spdlog::should_log(toSpd(level)); }

void write(Level level, const std::string& message) {
  if (json.load()) {
    spdlog::log(toSpd(level), jsonEscaped(message));
  } else {
    spdlog::log(toSpd(level), message);
  }
}

void routeOmplMessages() {
  static OmplHandler handler;
  ompl::msg::useOutputHandler(&handler);
}

}  // namespace pto::core::log
