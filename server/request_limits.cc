#include "pto/server/request_limits.h"

#include "pto/core/base/errors.h"

namespace pto::server {

void checkLength(const std::string& field, std::string_view text, std::size_t max) {
  if (text.size() <= max) return;
  throw core::InvalidInputError(field, "must be at most " + std::to_string(max) +
                                           " bytes, got " + std::to_string(text.size()));
}

std::string clipped(std::string_view text) {
  if (text.size() <= limits::kQuotedPrefixLength) return std::string(text);
  return std::string(text.substr(0, limits::kQuotedPrefixLength)) + "...(" +
         std::to_string(text.size()) + " bytes)";
}

}  // namespace pto::server
