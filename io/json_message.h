#pragma once

// Any wire message to and from its JSON mapping (the proto's snake_case field names), for scene
// files, path-tree files and the CLI's JSON output.

#include <string>

#include <google/protobuf/message.h>

namespace pto::io {

/// How messageToJson prints.
struct JsonStyle {
  bool pretty = true;      ///< indented over several lines; otherwise one line, no trailing newline
  bool every_field = true; ///< fields at their defaults too, so readers need not know the defaults
};

/// `message` as JSON. Throws std::runtime_error only on a bug (a string that is not UTF-8).
[[nodiscard]] std::string messageToJson(const google::protobuf::Message& message,
                                        JsonStyle style = {});

/// Parses `json` into `out` (unknown fields are rejected). Throws core::InvalidInputError naming
/// the bad field by its JSON path, or with field "<json>" when the parser names no field (a syntax
/// error); the message reads "<origin>: not a valid <what>: <the parser's message>".
void parseJsonMessage(const std::string& json, const std::string& origin, const std::string& what,
                      google::protobuf::Message* out);

}  // namespace pto::io
