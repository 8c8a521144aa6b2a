#pragma once

// Limits on the strings a client sends that the scene schema does not cover (core/base/limits.h
// has the scene's own: names, ids, description), and the one way a client string is quoted in an
// error or a log line: a short prefix, never the whole text.

#include <cstddef>
#include <string>
#include <string_view>

namespace pto::server::limits {

inline constexpr std::size_t kMaxLabelLength = 256;           ///< PlanRequest.label, bytes
inline constexpr std::size_t kMaxJobIdLength = 64;            ///< JobRequest.job_id, bytes
inline constexpr std::size_t kMaxRequestIdLength = 64;        ///< PlanRequest.request_id, bytes
inline constexpr std::size_t kMaxParameters = 64;             ///< PlanRequest.parameters entries
inline constexpr std::size_t kMaxParameterKeyLength = 128;    ///< a parameters key, bytes
inline constexpr std::size_t kMaxParameterValueLength = 4096; ///< a parameters value, bytes
inline constexpr std::size_t kMaxPageTokenLength = 32;        ///< ListJobs page_token, bytes
inline constexpr std::size_t kQuotedPrefixLength = 40;        ///< of a client string in errors/logs

}  // namespace pto::server::limits

namespace pto::server {

/// Throws core::InvalidInputError(field, "must be at most <max> bytes, got <n>") when `text` is
/// longer than `max`.
void checkLength(const std::string& field, std::string_view text, std::size_t max);

/// `text` as it may appear in an error or a log line: whole when it has at most
/// limits::kQuotedPrefixLength bytes, else that prefix followed by "...(<n> bytes)".
[[nodiscard]] std::string clipped(std::string_view text);

}  // namespace pto::server
