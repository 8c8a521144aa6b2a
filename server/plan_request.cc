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
    throw core::InvalidInputError(field, "not a number: '" + text + "'");
  }
  if (!std::isfinite(value)) throw core::InvalidInputError(field, "must be finite, got " + text);
  return value;
}

template <typename Int>
Int parseInteger(const std::string& text, const std::string& field) {
  const std::string t = trimmed(text);
  Int value{};
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || ec == std::errc::invalid_argument || ptr != t.data() + t.size()) {
    throw core::InvalidInputError(field, "not an integer: '" + text + "'");
  }
  if (ec == std::errc::result_out_of_range) {
    throw core::InvalidInputError(field, "out of range: " + text);
  }
  return value;
}

bool parseBool(const std::string& text, const std::string& field) {
  const std::string t = lower(trimmed(text));
  if (t == "true" || t == "1") return true;
  if (t == "false" || t == "0") return false;
  throw core::InvalidInputError(field, "expected true or false, got '" + text + "'");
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
  throw core::InvalidInputError(field, "unknown value '" + text + "'; expected one of " + names);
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

void applyOverrides(const pto::v1::PlanOverrides& o, pto::v1::PlannerOptions& options) {
  if (o.has_time_budget()) {
    if (!std::isfinite(o.time_budget()) || o.time_budget() <= 0.0) {
      throw core::InvalidInputError("overrides.time_budget",
                                    "must be a finite number of seconds > 0");
    }
    options.set_time_budget(o.time_budget());
  }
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
  using grpc::StatusCode;
  pto::v1::Scene scene;
  JobMetadata meta;
  meta.label = request.label();
  std::string scene_prefix;
  switch (request.scene_source_case()) {
    case pto::v1::PlanRequest::kStored: {
      const pto::v1::SceneRef& ref = request.stored();
      if (ref.scene_id().empty()) {
        return {StatusCode::INVALID_ARGUMENT, "stored.scene_id: is required"};
      }
      if (ref.version() < 0) {
        return {StatusCode::INVALID_ARGUMENT,
                "stored.version: must be >= 0 (0: the latest), got " +
                    std::to_string(ref.version())};
      }
      std::optional<std::int64_t> version;
      if (ref.version() != 0) version = ref.version();
      auto stored = registry.get(ref.scene_id(), version);
      if (!stored) {
        RegistryError error = stored.error();
        error.field = "stored." + (error.field.empty() ? std::string("scene_id") : error.field);
        return toGrpcStatus(error);
      }
      scene = *stored.value().scene;
      meta.scene_id = stored.value().record.id;
      meta.scene_version = stored.value().record.version;
      scene_prefix = "stored scene '" + meta.scene_id + "' version " +
                     std::to_string(meta.scene_version) + " no longer validates: ";
      break;
    }
    case pto::v1::PlanRequest::kInlineScene:
      scene = request.inline_scene();
      scene_prefix = "inline_scene.";
      break;
    case pto::v1::PlanRequest::SCENE_SOURCE_NOT_SET:
      return {StatusCode::INVALID_ARGUMENT,
              "scene_source: a stored scene (stored.scene_id) or an inline scene (inline_scene) "
              "is required"};
  }

  const std::vector<std::string> overridden = overriddenOptions(request.overrides());
  pto::v1::PlannerOptions& options = *scene.mutable_planner();
  try {
    // Sorted keys: with several bad parameters, the error names the same one every time.
    std::vector<std::pair<std::string, std::string>> parameters(request.parameters().begin(),
                                                                request.parameters().end());
    std::sort(parameters.begin(), parameters.end());
    for (const auto& [key, value] : parameters) applyPlannerParameter(key, value, options);
    applyOverrides(request.overrides(), options);
  } catch (const core::InvalidInputError& e) {
    return {StatusCode::INVALID_ARGUMENT, e.what()};
  }

  // The server's limits, then the deadline; they only ever lower what was asked.
  double budget = options.has_time_budget() ? options.time_budget() : core::PlannerOptions{}.time_budget;
  if (limits.max_seconds > 0.0 && (budget <= 0.0 || budget > limits.max_seconds)) {
    budget = limits.max_seconds;
    meta.server_limited_time = true;
  }
  if (deadline) {
    const double left =
        std::chrono::duration<double>(*deadline - std::chrono::system_clock::now()).count();
    // Leave a quarter of the time, at most 250 ms, for the final message.
    const double usable = left - std::min(0.25, 0.25 * left);
    if (usable <= 0.0) {
      return {StatusCode::DEADLINE_EXCEEDED, "the call's deadline leaves no time to plan"};
    }
    if (budget <= 0.0 || budget > usable) {
      budget = usable;
      meta.server_limited_time = true;
    }
  }
  options.set_time_budget(budget);
  std::uint64_t vertices = options.max_vertices();
  meta.server_limited_graph = capAt(limits.max_vertices, vertices);
  options.set_max_vertices(vertices);
  std::uint64_t memory = options.max_memory_mb();
  meta.server_limited_memory = capAt(limits.max_memory_mb, memory);
  options.set_max_memory_mb(memory);

  try {
    out.problem = core::Problem::create(io::sceneFromProto(scene));
  } catch (const core::InvalidInputError& e) {
    const std::string& field = e.field();
    const std::string message = std::string(e.what()).substr(field.size());  // ": ..."
    if (field.rfind(kPlannerPrefix, 0) == 0) {
      const std::string option = field.substr(kPlannerPrefix.size());
      const std::string name = head(option);
      if (std::find(overridden.begin(), overridden.end(), name) != overridden.end()) {
        return {StatusCode::INVALID_ARGUMENT, "overrides." + option + message};
      }
      for (const auto& [key, value] : request.parameters()) {
        if (head(key) == name) {
          return {StatusCode::INVALID_ARGUMENT, "parameters." + option + message};
        }
      }
    }
    if (request.has_stored()) {
      return {StatusCode::FAILED_PRECONDITION, scene_prefix + e.what()};
    }
    return {StatusCode::INVALID_ARGUMENT,
            field.empty() ? "inline_scene" + message : scene_prefix + e.what()};
  }
  out.meta = std::move(meta);
  return grpc::Status::OK;
}

}  // namespace pto::server
