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
#include "pto/core/base/field_path.h"
#include "pto/core/base/limits.h"
#include "pto/io/scene_conversion.h"
#include "pto/io/start_knowledge_conversion.h"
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

void checkCount(const std::string& field, std::size_t count, std::size_t max, const char* limit) {
  if (count <= max) return;
  throw core::InvalidInputError(field, "at most " + std::to_string(max) + " entries " +
                                           core::limits::named(limit) + ", got " +
                                           std::to_string(count));
}

// The re-planning overrides' sizes: as many names as a scene can have hypotheses, as many known
// states as it can have objects, every string a name.
void checkKnowledgeSizes(const pto::v1::PlanOverrides& o) {
  using core::limits::kMaxNameLength;
  const std::size_t max_hypotheses = core::limits::kMaxGeneratedHypotheses;
  checkCount("overrides.possible_hypotheses", static_cast<std::size_t>(o.possible_hypotheses_size()),
             max_hypotheses, "max_generated_hypotheses");
  for (int i = 0; i < o.possible_hypotheses_size(); ++i) {
    checkLength(core::fieldItem("overrides.possible_hypotheses", static_cast<std::size_t>(i)),
                o.possible_hypotheses(i), kMaxNameLength);
  }
  checkCount("overrides.priors", o.priors().size(), max_hypotheses, "max_generated_hypotheses");
  for (const auto& [name, prior] : o.priors()) checkLength("overrides.priors", name, kMaxNameLength);
  checkCount("overrides.known_states", static_cast<std::size_t>(o.known_states_size()),
             core::limits::kMaxObjects, "max_objects");
  for (int i = 0; i < o.known_states_size(); ++i) {
    const std::string item = core::fieldItem("overrides.known_states", static_cast<std::size_t>(i));
    checkLength(item + ".object", o.known_states(i).object(), kMaxNameLength);
    checkLength(item + ".state", o.known_states(i).state(), kMaxNameLength);
  }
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
  checkLength("from_job.job_id", request.from_job().job_id(), limits::kMaxJobIdLength);
  checkKnowledgeSizes(request.overrides());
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

// What from_job contributes: the job's stored scene (empty id for an inline one), the node's
// configuration and belief, and the job's priors of that belief's hypotheses.
struct JobNodeSource {
  pto::v1::SceneRef scene;
  core::Configuration configuration;
  std::vector<std::string> belief;
  std::vector<std::pair<std::string, double>> priors;
};

grpc::Status loadJobNode(const pto::v1::JobNode& ref, const JobManager* jobs, JobNodeSource& out) {
  using grpc::StatusCode;
  if (jobs == nullptr) return {StatusCode::INVALID_ARGUMENT, "from_job: not served here"};
  if (ref.job_id().empty()) return {StatusCode::INVALID_ARGUMENT, "from_job.job_id: is required"};
  const std::shared_ptr<Job> job = jobs->find(ref.job_id());
  const std::string name = "job '" + clipped(ref.job_id()) + "'";
  if (job == nullptr) {
    return {StatusCode::NOT_FOUND,
            "from_job.job_id: no " + name + " (finished jobs are kept for a while)"};
  }
  const JobSnapshot snapshot = job->snapshot();
  if (!isFinal(snapshot.state)) {
    return {StatusCode::FAILED_PRECONDITION, "from_job.job_id: " + name + " has not finished (" +
                                                 toString(snapshot.state) + ")"};
  }
  if (snapshot.best == nullptr) {
    return {StatusCode::FAILED_PRECONDITION,
            "from_job.job_id: " + name +
                (snapshot.tree_dropped ? "'s tree was dropped from the job history (--job-history-mb)"
                                       : " has no tree")};
  }
  const core::PathTree& tree = *snapshot.best;
  const int nodes = static_cast<int>(tree.nodes.size());
  if (ref.node() < 0 || ref.node() >= nodes) {
    return {StatusCode::INVALID_ARGUMENT, "from_job.node: must be in [0, " + std::to_string(nodes) +
                                              ") for " + name + "'s tree, got " +
                                              std::to_string(ref.node())};
  }
  const core::PathTreeNode& node = tree.nodes[static_cast<std::size_t>(ref.node())];
  out.scene.set_scene_id(snapshot.meta.scene_id);
  out.scene.set_version(snapshot.meta.scene_version);
  out.configuration = node.configuration;
  for (int h : node.belief) {
    out.belief.push_back(tree.hypothesis_names[static_cast<std::size_t>(h)]);
    out.priors.emplace_back(out.belief.back(), tree.priors[static_cast<std::size_t>(h)]);
  }
  std::sort(out.priors.begin(), out.priors.end());
  return grpc::Status::OK;
}

// The problem's knowledge: the overrides', with from_job's node where they leave it unset.
core::StartKnowledge knowledgeOf(const pto::v1::PlanRequest& request, const JobNodeSource* node) {
  core::StartKnowledge k = io::startKnowledgeFromProto(request.overrides());
  if (k.start) k.start_field = "overrides.start";
  if (node == nullptr) return k;
  if (!k.start) {
    k.start = node->configuration;
    k.start_field = "from_job.node's configuration";
  }
  if (k.possible_hypotheses.empty()) k.possible_hypotheses = node->belief;
  if (k.priors.empty()) k.priors = node->priors;
  return k;
}

grpc::Status loadScene(const pto::v1::PlanRequest& request, const SceneRegistry& registry,
                       const JobNodeSource* node, SourceScene& out) {
  if (node != nullptr && request.scene_source_case() == pto::v1::PlanRequest::SCENE_SOURCE_NOT_SET) {
    if (node->scene.scene_id().empty()) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              "scene_source: the job of from_job planned an inline scene; send it again "
              "(inline_scene) to re-plan from its tree"};
    }
    return loadStoredScene(node->scene, registry, out);
  }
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

bool startsWith(const std::string& text, std::string_view prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

// A re-planning field of core's (StartKnowledge: "start...", "possible_hypotheses...",
// "priors...", "known_states...") as the request names it: where the request set it
// (overrides.<field>), else from_job.node, which supplied it. None for the scene's own start.
std::optional<std::string> knowledgeField(const std::string& field,
                                          const pto::v1::PlanRequest& request) {
  const pto::v1::PlanOverrides& o = request.overrides();
  const bool start = field == "start" || startsWith(field, "start[");
  bool overridden = false;
  if (start) {
    overridden = o.has_start();
  } else if (startsWith(field, "possible_hypotheses")) {
    overridden = o.possible_hypotheses_size() > 0;
  } else if (startsWith(field, "priors")) {
    overridden = o.priors_size() > 0;
  } else if (startsWith(field, "known_states")) {
    overridden = true;
  } else {
    return std::nullopt;
  }
  if (overridden) return "overrides." + field;
  if (request.has_from_job()) return "from_job.node (its " + field + ")";
  return std::nullopt;
}

// A scene validation error as the request's field: a planner option the request set is named
// where the request set it (overrides.<option>, else parameters.<option>), anything else in the
// scene. A stored scene that no longer validates is FAILED_PRECONDITION.
grpc::Status sceneErrorStatus(const core::InvalidInputError& e, const pto::v1::PlanRequest& request,
                              const std::string& prefix) {
  using grpc::StatusCode;
  const std::string& field = e.field();
  const std::string message = std::string(e.what()).substr(field.size());  // ": ..."
  if (const auto named = knowledgeField(field, request)) {
    return {StatusCode::INVALID_ARGUMENT, *named + message};
  }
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

// The roadmap cache key of a job on a stored scene (RoadmapCache): the scene id and version and
// every planner option the roadmap's vertices, edges, masks and partitions depend on (connection
// rule, gamma, radius cap, collision resolution and checker, safety margin, cost weights,
// observation model); not those that only say how long to plan or where to sample. Empty (a cold
// job) for an inline scene or roadmap_cache OFF.
std::string roadmapKey(const SourceScene& source) {
  if (source.meta.scene_id.empty()) return {};
  pto::v1::PlannerOptions o = source.scene.planner();
  if (o.roadmap_cache() == pto::v1::PlannerOptions::OFF) return {};
  o.clear_time_budget();
  o.clear_max_iterations();
  o.clear_seed();
  o.clear_sampler();
  o.clear_max_vertices();
  o.clear_max_memory_mb();
  o.clear_shortcut_rounds();
  o.clear_stop_at_first_complete();
  o.clear_roadmap_cache();
  return source.meta.scene_id + '\n' + std::to_string(source.meta.scene_version) + '\n' +
         o.SerializeAsString();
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
                                ResolvedPlan& out, const JobManager* jobs) {
  if (deadline && plannableSeconds(*deadline) <= 0.0) {
    return {grpc::StatusCode::DEADLINE_EXCEEDED, "the call's deadline leaves no time to plan"};
  }
  grpc::Status status = grpc::Status::OK;
  try {
    checkRequestStrings(request);
  } catch (const core::InvalidInputError& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  }
  JobNodeSource node;
  const JobNodeSource* from_job = request.has_from_job() ? &node : nullptr;
  if (from_job != nullptr) status = loadJobNode(request.from_job(), jobs, node);
  if (!status.ok()) return status;
  SourceScene source;
  status = loadScene(request, registry, from_job, source);
  if (!status.ok()) return status;
  source.meta.label = request.label();
  source.meta.deadline = deadline;
  try {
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
    out.problem = core::Problem::create(std::move(scene), knowledgeOf(request, from_job));
  } catch (const core::InvalidInputError& e) {
    return sceneErrorStatus(e, request, source.prefix);
  }
  source.meta.roadmap_key = roadmapKey(source);
  out.meta = std::move(source.meta);
  return grpc::Status::OK;
}

}  // namespace pto::server
