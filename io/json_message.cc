#include "pto/io/json_message.h"

#include <cctype>
#include <stdexcept>

#include <google/protobuf/util/json_util.h>

#include "pto/core/base/errors.h"
#include "pto/core/base/field_path.h"

namespace pto::io {
namespace {

// The field named when the JSON parser's message names none (a syntax error).
constexpr const char* kJsonField = "<json>";

// protobuf 3.21's JSON parser names the field it failed on in one of these forms:
//   "(robot.camera.width): invalid value 1.5 for type TYPE_INT32"
//   "(goals[0].pose) bogus: Cannot find field."      (unknown field bogus inside goals[0].pose)
//   "bogus: Cannot find field."                      (the same at the top level)
//   "robot: Proto field is not repeating, cannot start list."
//   "(goals[1].pose): invalid value Starting an object on a scalar field for type configuration"
// Syntax errors name none: kJsonField then.
std::string fieldOfJsonParseError(const std::string& message) {
  static const std::string kScalarObject = "Starting an object on a scalar field for type ";
  std::string parent;
  std::string rest = message;
  if (!rest.empty() && rest[0] == '(') {
    const std::size_t close = rest.find(')');
    if (close == std::string::npos) return kJsonField;
    parent = rest.substr(1, close - 1);
    rest.erase(0, close + 1);
  }
  if (rest.rfind(": ", 0) == 0) {
    const std::size_t scalar = rest.find(kScalarObject);
    if (scalar != std::string::npos) {
      return core::fieldMember(parent, rest.substr(scalar + kScalarObject.size()));
    }
    return parent.empty() ? kJsonField : parent;
  }
  if (!parent.empty()) {
    if (rest.rfind(' ', 0) != 0) return kJsonField;
    rest.erase(0, 1);
  }
  // "name: ..." where name is a field name.
  std::size_t n = 0;
  while (n < rest.size() && (std::isalnum(static_cast<unsigned char>(rest[n])) || rest[n] == '_')) {
    ++n;
  }
  if (n == 0 || n >= rest.size() || rest[n] != ':') return kJsonField;
  return core::fieldMember(parent, rest.substr(0, n));
}

}  // namespace

std::string messageToJson(const google::protobuf::Message& message, JsonStyle style) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = style.pretty;
  options.always_print_primitive_fields = style.every_field;
  options.preserve_proto_field_names = true;
  std::string out;
  const auto status = google::protobuf::util::MessageToJsonString(message, &out, options);
  // Printing a message we built fails only on a bug (e.g. a name that is not UTF-8).
  if (!status.ok()) {
    throw std::runtime_error("printing JSON failed: " + std::string(status.message()));
  }
  if (!style.pretty && !out.empty() && out.back() == '\n') out.pop_back();
  return out;
}

void parseJsonMessage(const std::string& json, const std::string& origin, const std::string& what,
                      google::protobuf::Message* out) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, out, options);
  if (!status.ok()) {
    const std::string message(status.message());
    throw core::InvalidInputError(fieldOfJsonParseError(message),
                                  origin + ": not a valid " + what + ": " + message);
  }
}

}  // namespace pto::io
