#include "pto/client/cli.h"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "pto/client/pto_client.h"
#include "pto/client/tree_picture.h"
#include "pto/core/base/errors.h"
#include "pto/io/json_message.h"
#include "pto/io/read_file.h"
#include "pto/io/scene_proto_file.h"

namespace pto::client {
namespace {

using std::chrono::milliseconds;

// An error that ends the command with an exit code and a message.
struct CliError : std::runtime_error {
  CliError(int code, const std::string& message) : std::runtime_error(message), exit_code(code) {}
  int exit_code;
};

std::string readText(const std::string& path) {
  std::optional<std::string> text = io::readWholeFile(path);
  if (!text) throw CliError(kExitInvalidInput, path + ": cannot read the file");
  return std::move(*text);
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw CliError(kExitInvalidInput, path + ": cannot write the file");
}

std::string toJson(const google::protobuf::Message& message, bool pretty) {
  return io::messageToJson(message, io::JsonStyle{pretty, /*every_field=*/false});
}

const char* codeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    default: return "ERROR";
  }
}

// A failed call ends the command: input errors exit 4, the rest 3.
void check(const grpc::Status& status, const std::string& what) {
  if (status.ok()) return;
  const grpc::StatusCode c = status.error_code();
  const bool input = c == grpc::StatusCode::INVALID_ARGUMENT || c == grpc::StatusCode::NOT_FOUND ||
                     c == grpc::StatusCode::FAILED_PRECONDITION;
  throw CliError(input ? kExitInvalidInput : kExitServer,
                 what + ": " + codeName(c) + ": " + status.error_message());
}

// "10s", "500ms", "2m", "1.5" (seconds).
double parseDuration(const std::string& text) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    throw CliError(kExitUsage, "--time: not a duration: '" + text + "' (e.g. 10s, 500ms, 2m)");
  }
  const std::string unit = text.substr(used);
  double factor = 1.0;
  if (unit == "ms") {
    factor = 0.001;
  } else if (unit == "m" || unit == "min") {
    factor = 60.0;
  } else if (!unit.empty() && unit != "s") {
    throw CliError(kExitUsage, "--time: unknown unit '" + unit + "' (s, ms or m)");
  }
  const double seconds = value * factor;
  if (!std::isfinite(seconds) || seconds <= 0.0) {
    throw CliError(kExitUsage, "--time: must be a positive duration, got '" + text + "'");
  }
  return seconds;
}

pto::v1::JobState parseState(const std::string& name) {
  if (name.empty() || name == "all") return pto::v1::JOB_STATE_UNSPECIFIED;
  for (const auto& [n, s] : std::vector<std::pair<std::string, pto::v1::JobState>>{
           {"queued", pto::v1::JOB_STATE_QUEUED}, {"running", pto::v1::JOB_STATE_RUNNING},
           {"done", pto::v1::JOB_STATE_DONE}, {"cancelled", pto::v1::JOB_STATE_CANCELLED},
           {"failed", pto::v1::JOB_STATE_FAILED}}) {
    if (n == name) return s;
  }
  throw CliError(kExitUsage, "--state: one of queued, running, done, cancelled, failed, all; got '" +
                                 name + "'");
}

// "JOB_STATE_DONE" without `prefix`, lower-cased: "done".
std::string enumWord(const std::string& name, const std::string& prefix) {
  std::string word = name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : name;
  for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return word;
}

std::string stateName(pto::v1::JobState state) {
  return enumWord(pto::v1::JobState_Name(state), "JOB_STATE_");
}

std::string statusName(pto::v1::PlanStatus status) {
  return enumWord(pto::v1::PlanStatus_Name(status), "PLAN_STATUS_");
}

int exitCodeFor(const pto::v1::PlanFinal& final) {
  switch (final.status()) {
    case pto::v1::PLAN_STATUS_COMPLETE:
      return kExitOk;
    case pto::v1::PLAN_STATUS_FAILED:
      return kExitInvalidInput;
    default:
      return kExitIncomplete;
  }
}

std::string fixed(double value, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << value;
  return s.str();
}

// Prints a plan's or a watch's updates: a live line on a terminal, plain lines otherwise, or one
// JSON object per line.
class UpdatePrinter {
 public:
  UpdatePrinter(std::ostream& out, bool interactive, bool json)
      : out_(out), interactive_(interactive && !json), json_(json) {}

  bool operator()(const pto::v1::PlanUpdate& update) {
    if (json_) {
      out_ << toJson(update, false) << "\n" << std::flush;
      return true;
    }
    if (update.has_progress()) {
      const auto& p = update.progress();
      if (interactive_) {
        out_ << "\r\033[K" << fixed(p.elapsed(), 1) << " s  samples " << p.iterations()
             << "  beliefs " << p.belief_nodes() << "  best cost "
             << (p.best_solved_probability() > 0 ? fixed(p.best_expected_cost(), 3) : "-")
             << "  covered " << fixed(100.0 * p.best_solved_probability(), 0) << "%"
             << std::flush;
        live_ = true;
      }
      return true;
    }
    clearLive();
    if (update.has_improvement()) {
      const auto& i = update.improvement();
      int solved = 0;
      for (const auto& h : i.hypothesis_costs()) solved += h.solved();
      out_ << "improvement  " << fixed(i.elapsed(), 3) << " s  expected cost "
           << fixed(i.expected_cost(), 4) << "  solved " << solved << "/"
           << i.hypothesis_costs_size() << " hypotheses" << "\n" << std::flush;
    } else if (update.has_final()) {
      const auto& f = update.final();
      out_ << "final  " << statusName(f.status()) << "  (" << f.termination() << ")";
      if (f.has_tree() && f.tree().nodes_size() > 0) {
        out_ << "  expected cost " << fixed(f.tree().expected_cost(), 4);
      }
      out_ << "  after " << fixed(f.progress().elapsed(), 2) << " s, " << f.progress().iterations()
           << " samples, " << f.progress().vertices() << " vertices, "
           << f.progress().belief_nodes() << " belief nodes";
      if (!f.message().empty()) out_ << "\n  " << f.message();
      if (f.unsolved_hypotheses_size() > 0) {
        out_ << "\n  unsolved:";
        for (const auto& h : f.unsolved_hypotheses()) out_ << " " << h;
      }
      out_ << "\n" << std::flush;
    }
    return true;
  }

  void clearLive() {
    if (live_) out_ << "\r\033[K";
    live_ = false;
  }

 private:
  std::ostream& out_;
  const bool interactive_;
  const bool json_;
  bool live_ = false;
};

// The first branch to follow: the path from the root to its first observation (or goal), and
// what each outcome there leads to.
void printTreeSummary(const pto::v1::PathTree& tree, std::ostream& out) {
  if (tree.nodes_size() == 0) return;
  int node = 0;
  while (tree.nodes(node).children_size() == 1) node = tree.nodes(node).children(0);
  const auto& at = tree.nodes(node);
  out << "tree  " << tree.nodes_size() << " nodes; first stop at (";
  for (int i = 0; i < at.configuration().values_size(); ++i) {
    out << (i ? ", " : "") << fixed(at.configuration().values(i), 2);
  }
  out << ")";
  if (at.children_size() > 1) out << ", where it observes and branches " << at.children_size() << " ways";
  out << "\n";
  constexpr int kShown = 12;  // a tree over 1024 hypotheses would fill the screen
  for (int i = 0; i < tree.trajectories_size() && i < kShown; ++i) {
    const auto& t = tree.trajectories(i);
    out << "  " << std::left << std::setw(28) << t.name() << std::right << " cost "
        << fixed(t.cost(), 3) << (t.solved() ? "" : "  (unsolved)") << "\n";
  }
  if (tree.trajectories_size() > kShown) {
    out << "  ... and " << tree.trajectories_size() - kShown << " more hypotheses (--out for all)\n";
  }
}

// A picture, or an input error (a tree it cannot draw, a path it cannot write).
void drawPicture(const pto::v1::Scene& scene, const pto::v1::PathTree* tree, const std::string& path) {
  try {
    writeTreePicture(scene, tree, path);
  } catch (const std::exception& e) {
    throw CliError(kExitInvalidInput, e.what());
  }
}

struct Global {
  std::string server;
  std::string token;
  std::string token_file;
  bool tls = false;
  std::string ca, cert, key;
  std::string load_balancing;
  double timeout = 30.0;
};

ConnectionOptions connection(const Global& g, const CliEnvironment& env) {
  ConnectionOptions o;
  o.target = !g.server.empty() ? g.server : env.getenv("PTO_SERVER").value_or("localhost:50051");
  o.token = g.token;
  if (o.token.empty() && !g.token_file.empty()) {
    std::string text = readText(g.token_file);
    const auto end = text.find_first_of("\r\n");
    o.token = text.substr(0, end);
  }
  if (o.token.empty()) o.token = env.getenv("PTO_TOKEN").value_or("");
  o.tls = g.tls || !g.ca.empty();
  o.ca_file = g.ca;
  o.cert_file = g.cert;
  o.key_file = g.key;
  o.load_balancing = !g.load_balancing.empty() ? g.load_balancing
                                               : env.getenv("PTO_LOAD_BALANCING").value_or("");
  o.default_timeout = milliseconds(static_cast<long long>(g.timeout * 1000.0));
  return o;
}

std::string sceneIdFor(const pto::v1::Scene& scene, const std::string& path) {
  if (!scene.id().empty()) return scene.id();
  return std::filesystem::path(path).stem().string();
}

// Every option and argument of every command; each command reads the ones it declared.
struct Args {
  Global global;
  std::string file, id, out_path, picture, tree_file, time_text, sampler, state, label, scene_id;
  std::int64_t version = 0;
  std::uint64_t seed = 0;
  bool seed_given = false;
  bool detach = false, json = false, no_tree = false;
  std::vector<std::string> settings;
  // Re-planning (pto plan --from / --known / --hypotheses / --prior, --from-job / --node).
  std::string from, from_job;
  std::vector<std::string> known, hypotheses, priors;
  int node = -1;
};

// The commands, each with the function that runs it once the options are parsed.
using Run = std::function<int(PtoClient&, const Args&, const CliEnvironment&, std::ostream&)>;
struct Command {
  CLI::App* app;
  Run run;
};

void addGlobalOptions(CLI::App& app, Global& g) {
  app.add_option("--server", g.server, "Server address host:port (env PTO_SERVER; default localhost:50051)");
  app.add_option("--token", g.token, "Bearer token (env PTO_TOKEN)");
  app.add_option("--token-file", g.token_file, "File whose first line is the bearer token");
  app.add_flag("--tls", g.tls, "Use TLS (the system's roots unless --ca)");
  app.add_option("--ca", g.ca, "PEM of the CA that signed the server's certificate (implies --tls)");
  app.add_option("--cert", g.cert, "Client certificate PEM (mutual TLS)");
  app.add_option("--key", g.key, "Client key PEM (mutual TLS)");
  app.add_option("--load-balancing", g.load_balancing,
                 "pick_first (default) or round_robin over the addresses --server resolves to, "
                 "e.g. dns:///pto-server-replicas:50051 (env PTO_LOAD_BALANCING)")
      ->check(CLI::IsMember({"pick_first", "round_robin"}));
  app.add_option("--timeout", g.timeout, "Deadline of each call, seconds (default 30)")
      ->check(CLI::PositiveNumber);
}

// ----- scene put | get | ls | rm ------------------------------------------------------------------

int runScenePut(PtoClient& client, const Args& a, const CliEnvironment&, std::ostream& out) {
  const auto s = io::loadSceneProtoFile(a.file);
  const std::string scene_id = a.id.empty() ? sceneIdFor(s, a.file) : a.id;
  pto::v1::SceneInfo info;
  check(client.putScene(scene_id, s, &info), "scene put " + a.file);
  out << "stored " << info.scene_id() << " version " << info.version() << "  ("
      << info.hypothesis_count() << " hypotheses, sha256 " << info.digest().substr(0, 12) << ")\n";
  return kExitOk;
}

int runSceneGet(PtoClient& client, const Args& a, const CliEnvironment&, std::ostream& out) {
  pto::v1::GetSceneResponse response;
  check(client.getScene(a.id, a.version, &response), "scene get " + a.id);
  const std::string text = toJson(response.scene(), true);
  if (a.out_path.empty()) {
    out << text;
  } else {
    writeText(a.out_path, text);
    out << "wrote " << a.out_path << " (" << a.id << " version " << response.info().version()
        << ")\n";
  }
  return kExitOk;
}

int runSceneLs(PtoClient& client, const Args&, const CliEnvironment&, std::ostream& out) {
  std::vector<pto::v1::SceneInfo> scenes;
  check(client.listScenes(&scenes), "scene ls");
  out << std::left << std::setw(24) << "ID" << std::setw(9) << "VERSION" << std::setw(12)
      << "HYPOTHESES" << "DIGEST\n";
  for (const auto& s : scenes) {
    out << std::left << std::setw(24) << s.scene_id() << std::setw(9) << s.version()
        << std::setw(12) << s.hypothesis_count() << s.digest().substr(0, 12) << "\n";
  }
  return kExitOk;
}

int runSceneRm(PtoClient& client, const Args& a, const CliEnvironment&, std::ostream& out) {
  pto::v1::DeleteSceneResponse response;
  check(client.deleteScene(a.id, &response), "scene rm " + a.id);
  out << "deleted " << a.id << " (" << response.versions() << " versions)\n";
  return kExitOk;
}

void addSceneCommands(CLI::App& app, Args& a, std::vector<Command>& commands) {
  CLI::App* scene = app.add_subcommand("scene", "Stored scenes");
  scene->require_subcommand(1);
  CLI::App* put = scene->add_subcommand("put", "Store a scene file (a new version)");
  put->add_option("file", a.file, "Scene JSON file")->required();
  put->add_option("--id", a.id, "Scene id (default: the scene's id, else the file name)");
  CLI::App* get = scene->add_subcommand("get", "Print a stored scene as JSON");
  get->add_option("id", a.id, "Scene id")->required();
  get->add_option("--version", a.version, "Version (default: the latest)");
  get->add_option("-o,--out", a.out_path, "Write to this file instead");
  CLI::App* ls = scene->add_subcommand("ls", "List stored scenes");
  CLI::App* rm = scene->add_subcommand("rm", "Delete every version of a scene");
  rm->add_option("id", a.id, "Scene id")->required();
  commands.push_back({put, runScenePut});
  commands.push_back({get, runSceneGet});
  commands.push_back({ls, runSceneLs});
  commands.push_back({rm, runSceneRm});
}

// ----- plan -----------------------------------------------------------------------------------

// "key=value" split at the first '='; a usage error naming `option` otherwise.
std::pair<std::string, std::string> keyValue(const std::string& text, const std::string& option) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw CliError(kExitUsage, option + ": expected key=value, got '" + text + "'");
  }
  return {text.substr(0, eq), text.substr(eq + 1)};
}

std::vector<std::string> commaSeparated(const std::string& text) {
  std::vector<std::string> parts;
  std::string::size_type begin = 0;
  while (true) {
    const auto end = text.find(',', begin);
    parts.push_back(text.substr(begin, end - begin));
    if (end == std::string::npos) return parts;
    begin = end + 1;
  }
}

// --from x,y[,yaw,...], --known object=state, --hypotheses NAME (repeatable; a name holds commas,
// so one per option), --prior NAME=P and --from-job JOB --node N: the re-planning overrides.
void addReplanning(const Args& a, pto::v1::PlanRequest& request) {
  pto::v1::PlanOverrides& o = *request.mutable_overrides();
  if (!a.from.empty()) {
    for (const std::string& v : commaSeparated(a.from)) {
      std::size_t used = 0;
      double value = 0.0;
      try {
        value = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != v.size()) {
        throw CliError(kExitUsage, "--from: expected numbers x,y[,yaw,...], got '" + a.from + "'");
      }
      o.mutable_start()->add_values(value);
    }
  }
  for (const std::string& k : a.known) {
    const auto [object, state] = keyValue(k, "--known");
    pto::v1::ObservedState* known = o.add_known_states();
    known->set_object(object);
    known->set_state(state);
  }
  for (const std::string& h : a.hypotheses) o.add_possible_hypotheses(h);
  for (const std::string& p : a.priors) {
    const auto eq = p.rfind('=');  // hypothesis names hold '=' (door_a=open,...): split at the last
    char* end = nullptr;
    const double prior = eq == std::string::npos ? 0.0 : std::strtod(p.c_str() + eq + 1, &end);
    if (eq == std::string::npos || eq == 0 || end == p.c_str() + eq + 1 || *end != '\0') {
      throw CliError(kExitUsage, "--prior: expected NAME=PRIOR, got '" + p + "'");
    }
    (*o.mutable_priors())[p.substr(0, eq)] = prior;
  }
  if (a.from_job.empty() != (a.node < 0)) {
    throw CliError(kExitUsage, "--from-job and --node go together");
  }
  if (!a.from_job.empty()) {
    request.mutable_from_job()->set_job_id(a.from_job);
    request.mutable_from_job()->set_node(a.node);
  }
}

// The request for `pto plan`: the scene file inline or the stored scene (or, with --from-job,
// that job's), and the overrides.
pto::v1::PlanRequest planRequest(const Args& a) {
  const bool job_scene = !a.from_job.empty() && a.file.empty() && a.id.empty();
  if (a.file.empty() == a.id.empty() && !job_scene) {
    throw CliError(kExitUsage, "plan: give a scene file or --scene ID (one of them)");
  }
  if (job_scene && !a.picture.empty()) {
    throw CliError(kExitUsage, "--picture with --from-job: give the scene too (--scene ID)");
  }
  pto::v1::PlanRequest request;
  if (!a.file.empty()) {
    *request.mutable_inline_scene() = io::loadSceneProtoFile(a.file);
  } else if (!a.id.empty()) {
    request.mutable_stored()->set_scene_id(a.id);
    request.mutable_stored()->set_version(a.version);
  }
  addReplanning(a, request);
  if (!a.time_text.empty()) request.mutable_overrides()->set_time_budget(parseDuration(a.time_text));
  if (a.seed_given) request.mutable_overrides()->set_seed(a.seed);
  if (!a.sampler.empty()) {
    auto* mix = request.mutable_overrides()->mutable_sampler();
    mix->set_goal(0.05);
    mix->set_uniform(a.sampler == "camera" ? 0.45 : 0.95);
    mix->set_camera(a.sampler == "camera" ? 0.5 : 0.0);
  }
  for (const std::string& s : a.settings) {
    const auto [key, value] = keyValue(s, "--set");
    (*request.mutable_parameters())[key] = value;
  }
  request.set_label(a.label.empty() ? "pto-cli" : a.label);
  return request;
}

// The final tree of a plan: its summary, --out and --picture.
void writePlanResults(PtoClient& client, const Args& a, const pto::v1::PlanRequest& request,
                      const pto::v1::PlanFinal& final, std::ostream& out) {
  if (!a.json && final.has_tree()) printTreeSummary(final.tree(), out);
  if (!a.out_path.empty() && final.has_tree()) {
    writeText(a.out_path, toJson(final.tree(), true));
    if (!a.json) out << "wrote " << a.out_path << "\n";
  }
  if (a.picture.empty()) return;
  pto::v1::Scene scene = request.inline_scene();
  if (!request.has_inline_scene()) {
    pto::v1::GetSceneResponse stored;
    check(client.getScene(a.id, a.version, &stored), "scene get " + a.id);
    scene = stored.scene();
  }
  drawPicture(scene, final.has_tree() ? &final.tree() : nullptr, a.picture);
  if (!a.json) out << "wrote " << a.picture << "\n";
}

int runPlan(PtoClient& client, const Args& a, const CliEnvironment& environment, std::ostream& out) {
  const pto::v1::PlanRequest request = planRequest(a);
  if (a.detach) {
    pto::v1::Job submitted;
    check(client.submitPlan(request, &submitted), "plan");
    out << submitted.job_id() << "\n";
    return kExitOk;
  }
  UpdatePrinter printer(out, environment.interactive, a.json);
  pto::v1::PlanFinal final;
  check(client.plan(request, std::ref(printer), &final), "plan");
  printer.clearLive();
  writePlanResults(client, a, request, final, out);
  return exitCodeFor(final);
}

void addPlanCommand(CLI::App& app, Args& a, std::vector<Command>& commands) {
  CLI::App* plan = app.add_subcommand("plan", "Plan a scene file or a stored scene");
  plan->add_option("--label", a.label, "The job's label (default pto-cli; at most 256 bytes)");
  plan->add_option("file", a.file, "Scene JSON file (or --scene)");
  plan->add_option("--scene", a.id, "A stored scene's id");
  plan->add_option("--version", a.version, "The stored scene's version (default: the latest)");
  plan->add_option("--time", a.time_text, "Time budget, e.g. 10s, 500ms, 2m (default: the scene's)");
  plan->add_option("--sampler", a.sampler, "camera or uniform")
      ->check(CLI::IsMember({"camera", "uniform"}));
  plan->add_option("--seed", a.seed, "Random seed");
  plan->add_option("--set", a.settings,
                   "Planner option key=value (e.g. gamma_factor=1.3), repeatable");
  plan->add_option("--out", a.out_path, "Write the final tree as JSON");
  plan->add_option("--picture", a.picture, "Draw the final tree: .svg or .png");
  plan->add_flag("--detach", a.detach, "Submit and print the job id; do not wait");
  plan->add_flag("--json", a.json, "One JSON object per update on standard output");
  plan->add_option("--from", a.from, "Re-plan from this configuration: x,y[,yaw,joints...]");
  plan->add_option("--known", a.known,
                   "Re-plan knowing an object's state: object=state (repeatable)");
  plan->add_option("--hypotheses", a.hypotheses,
                   "Re-plan with only these hypotheses possible: one name per option (repeatable)");
  plan->add_option("--prior", a.priors, "A new prior: hypothesis=p (repeatable)");
  plan->add_option("--from-job", a.from_job,
                   "Re-plan from a node of this finished job's tree (with --node; its scene "
                   "unless a file or --scene is given)");
  plan->add_option("--node", a.node, "The node of --from-job's tree (PathTree.nodes index)")
      ->check(CLI::NonNegativeNumber);
  commands.push_back({plan, runPlan});
}

// ----- job ls | get | watch | cancel --------------------------------------------------------------

int runJobLs(PtoClient& client, const Args& a, const CliEnvironment&, std::ostream& out) {
  pto::v1::ListJobsRequest filter;
  filter.set_state(parseState(a.state));
  filter.set_label(a.label);
  filter.set_scene_id(a.scene_id);
  std::vector<pto::v1::Job> jobs;
  check(client.listJobs(filter, &jobs), "job ls");
  out << std::left << std::setw(22) << "JOB" << std::setw(11) << "STATE" << std::setw(14)
      << "SCENE" << std::setw(10) << "ELAPSED" << std::setw(12) << "BEST COST" << "LABEL\n";
  for (const auto& j : jobs) {
    const std::string scene_name =
        j.has_scene() ? j.scene().scene_id() + "@" + std::to_string(j.scene().version()) : "(inline)";
    const auto& p = j.progress();
    out << std::left << std::setw(22) << j.job_id() << std::setw(11) << stateName(j.state())
        << std::setw(14) << scene_name << std::setw(10) << fixed(p.elapsed(), 2) << std::setw(12)
        << (p.best_solved_probability() > 0 ? fixed(p.best_expected_cost(), 3) : "-") << j.label()
        << "\n";
  }
  return kExitOk;
}

int runJobGet(PtoClient& client, const Args& a, const CliEnvironment&, std::ostream& out) {
  pto::v1::Job j;
  check(client.getJob(a.id, &j, std::nullopt, !a.no_tree), "job get " + a.id);
  if (a.json) {
    out << toJson(j, true);
  } else {
    out << j.job_id() << "  " << stateName(j.state()) << "  elapsed "
        << fixed(j.progress().elapsed(), 2) << " s  samples " << j.progress().iterations()
        << "  vertices " << j.progress().vertices() << "  belief nodes "
        << j.progress().belief_nodes() << "\n";
    if (j.has_final()) {
      out << "final  " << statusName(j.final().status()) << "  (" << j.final().termination() << ")"
          << (j.final().message().empty() ? "" : "  " + j.final().message()) << "\n";
    }
    if (!j.stopped_by().empty()) out << "stopped by  " << j.stopped_by() << "\n";
    out << "time budget  " << fixed(j.time_budget(), 2) << " s  scene digest  "
        << j.scene_digest().substr(0, 16) << "\n";
    if (j.has_best()) printTreeSummary(j.best().tree(), out);
  }
  if (!a.out_path.empty() && j.has_best()) writeText(a.out_path, toJson(j.best().tree(), true));
  return kExitOk;
}

int runJobWatch(PtoClient& client, const Args& a, const CliEnvironment& environment,
                std::ostream& out) {
  UpdatePrinter printer(out, environment.interactive, a.json);
  pto::v1::PlanFinal final;
  check(client.watchJob(a.id, std::ref(printer), &final), "job watch " + a.id);
  printer.clearLive();
  return exitCodeFor(final);
}

int runJobCancel(PtoClient& client, const Args& a, const CliEnvironment&, std::ostream& out) {
  pto::v1::Job j;
  check(client.cancelJob(a.id, &j), "job cancel " + a.id);
  out << j.job_id() << "  " << stateName(j.state())
      << (j.state() == pto::v1::JOB_STATE_RUNNING ? " (stopping)" : "") << "\n";
  return kExitOk;
}

void addJobCommands(CLI::App& app, Args& a, std::vector<Command>& commands) {
  CLI::App* job = app.add_subcommand("job", "Jobs");
  job->require_subcommand(1);
  CLI::App* ls = job->add_subcommand("ls", "List jobs, newest first");
  ls->add_option("--state", a.state, "queued, running, done, cancelled, failed or all");
  ls->add_option("--label", a.label, "Only jobs with exactly this label");
  ls->add_option("--scene", a.scene_id, "Only jobs on this stored scene id");
  CLI::App* get = job->add_subcommand("get", "A job's state, statistics and best tree");
  get->add_option("id", a.id, "Job id")->required();
  get->add_option("--out", a.out_path, "Write the best tree as JSON");
  get->add_flag("--json", a.json, "Print the job as JSON");
  get->add_flag("--no-tree", a.no_tree, "Leave out the best tree (include_tree false)");
  CLI::App* watch = job->add_subcommand("watch", "Stream a job's updates until it ends");
  watch->add_option("id", a.id, "Job id")->required();
  watch->add_flag("--json", a.json, "One JSON object per update");
  CLI::App* cancel = job->add_subcommand("cancel", "Cancel a job");
  cancel->add_option("id", a.id, "Job id")->required();
  commands.push_back({ls, runJobLs});
  commands.push_back({get, runJobGet});
  commands.push_back({watch, runJobWatch});
  commands.push_back({cancel, runJobCancel});
}

// ----- health, render ---------------------------------------------------------------------------

int runServerInfo(PtoClient& client, const Args& a, const CliEnvironment&, std::ostream& out) {
  pto::v1::ServerInfo info;
  check(client.serverInfo(&info), "server-info");
  if (a.json) {
    out << toJson(info, true);
    return kExitOk;
  }
  const pto::v1::ServerLimits& l = info.limits();
  const pto::v1::ServerFeatures& f = info.features();
  out << "pto-server " << info.version() << "  workers " << l.workers() << "  queue "
      << l.max_queued() << "  job history " << l.job_history() << "  scene versions kept "
      << l.keep_versions() << "\n"
      << "job limits  " << fixed(l.max_job_seconds(), 1) << " s  " << l.max_job_vertices()
      << " vertices  " << l.max_job_memory_mb() << " MiB  message " << (l.max_message_bytes() >> 20)
      << " MiB\n"
      << "scene limits  hypotheses " << l.max_hypotheses() << "  objects " << l.max_objects()
      << "  solids " << l.max_solids() << "  goals " << l.max_goals() << "\n"
      << "features  tokens " << f.bearer_tokens() << "  tls " << f.tls() << "  mutual tls "
      << f.mutual_tls() << "  reflection " << f.reflection() << "  scene files "
      << f.persistent_scenes() << "  metrics " << f.metrics() << "\n";
  return kExitOk;
}

int runHealth(PtoClient& client, const Args&, const CliEnvironment&, std::ostream& out) {
  bool serving = false;
  check(client.health(&serving), "health");
  out << (serving ? "SERVING" : "NOT_SERVING") << "\n";
  return serving ? kExitOk : kExitServer;
}

// The one command that needs no server.
int runRender(const Args& a, std::ostream& out) {
  const auto s = io::loadSceneProtoFile(a.file);
  std::optional<pto::v1::PathTree> tree;
  if (!a.tree_file.empty()) {
    tree.emplace();
    io::parseJsonMessage(readText(a.tree_file), a.tree_file, "path tree", &*tree);
  }
  drawPicture(s, tree ? &*tree : nullptr, a.picture);
  out << "wrote " << a.picture << "\n";
  return kExitOk;
}

CLI::App* addRenderCommand(CLI::App& app, Args& a) {
  CLI::App* render = app.add_subcommand("render", "Draw a scene file and a tree file");
  render->add_option("scene", a.file, "Scene JSON file")->required();
  render->add_option("tree", a.tree_file, "Path tree JSON file (pto plan --out)");
  render->add_option("-o,--out", a.picture, "Output .svg or .png")->required();
  return render;
}

// Runs the parsed command: render without a server, the others with a connected client.
int runCommand(const CLI::App* render, const std::vector<Command>& commands, const Args& a,
               const CliEnvironment& environment, std::ostream& out, std::ostream& err) {
  if (*render) return runRender(a, out);
  std::unique_ptr<PtoClient> client;
  try {
    client = std::make_unique<PtoClient>(connection(a.global, environment));
  } catch (const std::runtime_error& e) {
    throw CliError(kExitInvalidInput, e.what());  // a TLS file it cannot read
  }
  for (const Command& command : commands) {
    if (*command.app) return command.run(*client, a, environment, out);
  }
  err << "pto: no command\n";
  return kExitUsage;
}

}  // namespace

int runCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
           const CliEnvironment& environment) {
  CLI::App app{"pto: scenes, plans and jobs on a pto-server; pictures of path trees"};
  app.require_subcommand(1);
  Args a;
  std::vector<Command> commands;
  addGlobalOptions(app, a.global);
  addSceneCommands(app, a, commands);
  addPlanCommand(app, a, commands);
  addJobCommands(app, a, commands);
  commands.push_back({app.add_subcommand("health", "Is the server serving?"), runHealth});
  CLI::App* info = app.add_subcommand("server-info", "The server's version, limits and features");
  info->add_flag("--json", a.json, "Print ServerInfo as JSON");
  commands.push_back({info, runServerInfo});
  const CLI::App* render = addRenderCommand(app, a);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    app.exit(e, out, err);
    return kExitOk;
  } catch (const CLI::CallForAllHelp& e) {
    app.exit(e, out, err);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    app.exit(e, out, err);
    return kExitUsage;
  }
  try {
    a.seed_given = app.get_subcommand("plan")->count("--seed") > 0;
    return runCommand(render, commands, a, environment, out, err);
  } catch (const CliError& e) {
    err << "pto: " << e.what() << "\n";
    return e.exit_code;
  } catch (const core::InvalidInputError& e) {  // a scene or tree file that does not parse
    err << "pto: " << e.what() << "\n";
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    err << "pto: " << e.what() << "\n";
    return kExitServer;
  }
}

}  // namespace pto::client
