#include "pto/server/plan_request.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string_view>
#include <vector>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include "pto/core/base/errors.h"
#include "pto/io/scene_conversion.h"
#include "pto/core/world/scene_validator.h"
#include "pto/server/request_limits.h"
#include "pto/server/status_mapping.h"

namespace pto::server {
namespace {

namespace pb = google::protobuf;

constexpr std::string_view kPlannerPrefix = "planner.";

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string::size_type begin = 0;
  while (true) {
    const auto end = text.find(separator, begin);
    parts.push_back(text.substr(begin, end - begin));
    if (end == std::string::npos) return parts;
    begin = end + 1;
  }
}

std::string trimmed(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// Every settable option path below `descriptor`, for the error on an unknown name.
void optionPaths(const pb::Descriptor* descriptor, const std::string& prefix,
                 std::vector<std::string>& out) {
  for (int i = 0; i < descriptor->field_count(); ++i) {
    const pb::FieldDescriptor* field = descriptor->field(i);
    const std::string path = prefix + field->name();
    if (field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE && !field->is_repeated()) {
      optionPaths(field->message_type(), path + ".", out);
    } else {
      out.push_back(path);
    }
  }
}

std::string knownOptions() {
  std::vector<std::string> paths;
  optionPaths(pto::v1::PlannerOptions::descriptor(), "", paths);
  std::string text;
  for (const auto& p : paths) text += (text.empty() ? "" : ", ") + p;
  return text;
}

double parseDouble(const std::string& text, const std::string& field) {
  const std::string t = trimmed(text);
  char* end = nullptr;
  const double value = t.empty() ? 0.0 : std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size()) {
    throw core::InvalidInputError(field, "not a number: '" + clipped(text) + "'");
  }
  if (!std::isfinite(value)) throw core::InvalidInputError(field, "must be finite, got " + clipped(text));
  return value;
}

template <typename Int>
Int parseInteger(const std::string& text, const std::string& field) {
  const std::string t = trimmed(text);
  Int value{};
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || ec == std::errc::invalid_argument || ptr != t.data() + t.size()) {
    throw core::InvalidInputError(field, "not an integer: '" + clipped(text) + "'");
  }
  if (ec == std::errc::result_out_of_range) {
    throw core::InvalidInputError(field, "out of range: " + clipped(text));
  }
  return value;
}

bool parseBool(const std::string& text, const std::string& field) {
  const std::string t = lower(trimmed(text));
  if (t == "true" || t == "1") return true;
  if (t == "false" || t == "0") return false;
  throw core::InvalidInputError(field, "expected true or false, got '" + clipped(text) + "'");
}

const pb::EnumValueDescriptor* parseEnum(const pb::EnumDescriptor* type, const std::string& text,
                                         const std::string& field) {
  const std::string t = lower(trimmed(text));
  std::string names;
  for (int i = 0; i < type->value_count(); ++i) {
    const pb::EnumValueDescriptor* value = type->value(i);
    if (value->number() == 0) continue;  // ..._UNSPECIFIED is not a choice
    if (lower(value->name()) == t) return value;
    names += (names.empty() ? "" : ", ") + value->name();
  }
  throw core::InvalidInputError(field, "unknown value '" + clipped(text) + "'; expected one of " + names);
}

void setScalar(pb::Message& message, const pb::FieldDescriptor* field, const std::string& text,
               const std::string& path) {
  const pb::Reflection* r = message.GetReflection();
  const bool repeated = field->is_repeated();
  if (repeated) r->ClearField(&message, field);
  const std::vector<std::string> items =
      repeated ? (trimmed(text).empty() ? std::vector<std::string>{} : split(text, ','))
               : std::vector<std::string>{text};
  for (const std::string& item : items) {
    switch (field->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_DOUBLE: {
        const double v = parseDouble(item, path);
        repeated ? r->AddDouble(&message, field, v) : r->SetDouble(&message, field, v);
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_FLOAT: {
        const auto v = static_cast<float>(parseDouble(item, path));
        repeated ? r->AddFloat(&message, field, v) : r->SetFloat(&message, field, v);
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_INT32: {
        const auto v = parseInteger<std::int32_t>(item, path);
        repeated ? r->AddInt32(&message, field, v) : r->SetInt32(&message, field, v);
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_INT64: {
        const auto v = parseInteger<std::int64_t>(item, path);
        repeated ? r->AddInt64(&message, field, v) : r->SetInt64(&message, field, v);
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_UINT32: {
        const auto v = parseInteger<std::uint32_t>(item, path);
        repeated ? r->AddUInt32(&message, field, v) : r->SetUInt32(&message, field, v);
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_UINT64: {
        const auto v = parseInteger<std::uint64_t>(item, path);
        repeated ? r->AddUInt64(&message, field, v) : r->SetUInt64(&message, field, v);
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_BOOL: {
        const bool v = parseBool(item, path);
        repeated ? r->AddBool(&message, field, v) : r->SetBool(&message, field, v);
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_ENUM: {
        const auto* v = parseEnum(field->enum_type(), item, path);
        repeated ? r->AddEnum(&message, field, v) : r->SetEnum(&message, field, v);
        break;
      }
      default:
        throw core::InvalidInputError(path, "cannot be set as a parameter");
    }
  }
}

// The first component of an option path: "sampler" for "sampler.goal", "cost" for
// "cost.dimension_weights[1]".
std::string head(const std::string& path) {
  return path.substr(0, path.find_first_of(".["));
}

// The override fields set on the request, by their option names.
std::vector<std::string> overriddenOptions(const pto::v1::PlanOverrides& o) {
  std::vector<std::string> names;
  if (o.has_time_budget()) names.push_back("time_budget");
  if (o.has_max_iterations()) names.push_back("max_iterations");
  if (o.has_seed()) names.push_back("seed");
  if (o.has_sampler()) names.push_back("sampler");
  if (o.observation_model() != 0) names.push_back("observation_model");
  if (o.has_stop_at_first_complete()) names.push_back("stop_at_first_complete");
  if (o.has_max_vertices()) names.push_back("max_vertices");
  if (o.has_max_memory_mb()) names.push_back("max_memory_mb");
  return names;
}

// Every override field sets the option of the same name; the options are validated afterwards
// with the scene, by the one set of rules in core (scene_validator), whichever way they were set.
void applyOverrides(const pto::v1::PlanOverrides& o, pto::v1::PlannerOptions& options) {
  if (o.has_time_budget()) options.set_time_budget(o.time_budget());
  if (o.has_max_iterations()) options.set_max_iterations(o.max_iterations());
  if (o.has_seed()) options.set_seed(o.seed());
  if (o.has_sampler()) *options.mutable_sampler() = o.sampler();
  if (o.observation_model() != 0) options.set_observation_model(o.observation_model());
  if (o.has_stop_at_first_complete()) options.set_stop_at_first_complete(o.stop_at_first_complete());
  if (o.has_max_vertices()) options.set_max_vertices(o.max_vertices());
  if (o.has_max_memory_mb()) options.set_max_memory_mb(o.max_memory_mb());
}

// Lowers `value` to `limit` (0: none) when it is unlimited or above; true when it changed.
bool capAt(std::uint64_t limit, std::uint64_t& value) {
  if (limit == 0 || (value != 0 && value <= limit)) return false;
  value = limit;
  return true;
}

// The request's own strings: label and parameters, within their limits.
void checkRequestStrings(const pto::v1::PlanRequest& request) {
  checkLength("label", request.label(), limits::kMaxLabelLength);
  if (request.parameters().size() > limits::kMaxParameters) {
    throw core::InvalidInputError("parameters", "at most " + std::to_string(limits::kMaxParameters) +
                                                    " entries, got " +
                                                    std::to_string(request.parameters().size()));
  }
  for (const auto& [key, value] : request.parameters()) {
    checkLength("parameters", key, limits::kMaxParameterKeyLength);
    checkLength("parameters." + key, value, limits::kMaxParameterValueLength);
  }
}

// The scene the request names, with what the job records of it; `prefix` goes before the
// scene's own field paths in errors.
struct SourceScene {
  pto::v1::Scene scene;
  JobMetadata meta;
  std::string prefix;
};

grpc::Status loadStoredScene(const pto::v1::SceneRef& ref, const SceneRegistry& registry,
                             SourceScene& out) {
  using grpc::StatusCode;
  if (ref.scene_id().empty()) return {StatusCode::INVALID_ARGUMENT, "stored.scene_id: is required"};
  if (ref.version() < 0) {
    return {StatusCode::INVALID_ARGUMENT,
            "stored.version: must be >= 0 (0: the latest), got " + std::to_string(ref.version())};
  }
  std::optional<std::int64_t> version;
  if (ref.version() != 0) version = ref.version();
  auto stored = registry.get(ref.scene_id(), version);
  if (!stored) {
    RegistryError error = stored.error();
    error.field = "stored." + (error.field.empty() ? std::string("scene_id") : error.field);
    return toGrpcStatus(error);
  }
  out.scene = *stored.value().scene;
  out.meta.scene_id = stored.value().record.id;
  out.meta.scene_version = stored.value().record.version;
  out.meta.scene_digest = stored.value().record.digest;
  out.prefix = "stored scene '" + out.meta.scene_id + "' version " +
               std::to_string(out.meta.scene_version) + " no longer validates: ";
  return grpc::Status::OK;
}

grpc::Status loadScene(const pto::v1::PlanRequest& request, const SceneRegistry& registry,
                       SourceScene& out) {
  switch (request.scene_source_case()) {
    case pto::v1::PlanRequest::kStored:
      return loadStoredScene(request.stored(), registry, out);
    case pto::v1::PlanRequest::kInlineScene:
      out.scene = request.inline_scene();
      out.meta.scene_digest = sceneDigest(out.scene);
      out.prefix = "inline_scene.";
      return grpc::Status::OK;
    case pto::v1::PlanRequest::SCENE_SOURCE_NOT_SET:
      break;
  }
  return {grpc::StatusCode::INVALID_ARGUMENT,
          "scene_source: a stored scene (stored.scene_id) or an inline scene (inline_scene) "
          "is required"};
}

// A scene validation error as the request's field: a planner option the request set is named
// where the request set it (overrides.<option>, else parameters.<option>), anything else in the
// scene. A stored scene that no longer validates is FAILED_PRECONDITION.
grpc::Status sceneErrorStatus(const core::InvalidInputError& e, const pto::v1::PlanRequest& request,
                              const std::string& prefix) {
  using grpc::StatusCode;
  const std::string& field = e.field();
  const std::string message = std::string(e.what()).substr(field.size());  // ": ..."
  if (field.rfind(kPlannerPrefix, 0) == 0) {
    const std::string option = field.substr(kPlannerPrefix.size());
    const std::string name = head(option);
    const std::vector<std::string> overridden = overriddenOptions(request.overrides());
    if (std::find(overridden.begin(), overridden.end(), name) != overridden.end()) {
      return {StatusCode::INVALID_ARGUMENT, "overrides." + option + message};
    }
    for (const auto& [key, value] : request.parameters()) {
      if (head(key) == name) return {StatusCode::INVALID_ARGUMENT, "parameters." + option + message};
    }
  }
  if (request.has_stored()) return {StatusCode::FAILED_PRECONDITION, prefix + e.what()};
  return {StatusCode::INVALID_ARGUMENT,
          field.empty() ? "inline_scene" + message : prefix + e.what()};
}

// The server's per-job limits lower what the (validated) options ask; a deadline is fitted
// when the job starts (JobManager).
void applyServerLimits(const JobLimits& limits, core::PlannerOptions& options, JobMetadata& meta) {
  if (limits.max_seconds > 0.0 &&
      (options.time_budget <= 0.0 || options.time_budget > limits.max_seconds)) {
    options.time_budget = limits.max_seconds;
    meta.server_limited_time = true;
  }
  meta.server_limited_graph = capAt(limits.max_vertices, options.max_vertices);
  meta.server_limited_memory = capAt(limits.max_memory_mb, options.max_memory_mb);
}

}  // namespace

void applyPlannerParameter(const std::string& key, const std::string& value,
                           pto::v1::PlannerOptions& options) {
  const std::string path = "parameters." + key;
  pb::Message* message = &options;
  const std::vector<std::string> parts = split(key, '.');
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const pb::FieldDescriptor* field = message->GetDescriptor()->FindFieldByName(parts[i]);
    if (field == nullptr) {
      throw core::InvalidInputError(path, "unknown planner option; known: " + knownOptions());
    }
    const bool last = i + 1 == parts.size();
    const bool group = field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE;
    if (last && group) {
      throw core::InvalidInputError(path, "is a group of options; set its fields one by one, e.g. " +
                                              key + "." + field->message_type()->field(0)->name());
    }
    if (!last && !group) {
      throw core::InvalidInputError(path, "unknown planner option; known: " + knownOptions());
    }
    if (last) {
      setScalar(*message, field, value, path);
    } else {
      message = message->GetReflection()->MutableMessage(message, field);
    }
  }
}

grpc::Status resolvePlanRequest(const pto::v1::PlanRequest& request,
                                const SceneRegistry& registry, const JobLimits& limits,
                                std::optional<std::chrono::system_clock::time_point> deadline,
                                ResolvedPlan& out) {
  if (deadline && plannableSeconds(*deadline) <= 0.0) {
    return {grpc::StatusCode::DEADLINE_EXCEEDED, "the call's deadline leaves no time to plan"};
  }
  SourceScene source;
  grpc::Status status = loadScene(request, registry, source);
  if (!status.ok()) return status;
  source.meta.label = request.label();
  source.meta.deadline = deadline;
  try {
    checkRequestStrings(request);
    // Sorted keys: with several bad parameters, the error names the same one every time.
    std::vector<std::pair<std::string, std::string>> parameters(request.parameters().begin(),
                                                                request.parameters().end());
    std::sort(parameters.begin(), parameters.end());
    pto::v1::PlannerOptions& options = *source.scene.mutable_planner();
    for (const auto& [key, value] : parameters) applyPlannerParameter(key, value, options);
    applyOverrides(request.overrides(), options);
  } catch (const core::InvalidInputError& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  }
  try {
    // Validated as asked, before any server limit could hide a bad value (a negative budget
    // would otherwise become the server's limit).
    core::Scene scene = io::sceneFromProto(source.scene);
    core::validateScene(scene);
    applyServerLimits(limits, scene.planner, source.meta);
    out.problem = core::Problem::create(std::move(scene));
  } catch (const core::InvalidInputError& e) {
    return sceneErrorStatus(e, request, source.prefix);
  }
  out.meta = std::move(source.meta);
  return grpc::Status::OK;
}

}  // namespace pto::server
