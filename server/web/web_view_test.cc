// The web view over HTTP(S) on loopback, against a whole PtoServer: documents in the proto JSON
// mapping, every limit and error naming its parameter, tokens, the live-connection bound and its
// metrics, the event stream, TLS.

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "pto/server/pto_server.h"
#include "pto/io/scene_file.h"
#include "pto/io/scene_proto_file.h"
#include "pto/server/web/job_event_stream.h"
#include "pto/server/web/web_api.h"
#include "pto/v1/planner_service.pb.h"
#include "pto/v1/scene_service.pb.h"

// After Eigen (through pto_server.h): OpenSSL's headers, which httplib.h brings, define macros
// that break Eigen's.
#include <httplib.h>

namespace pto::server {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

std::string tempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("pto-web-" + name + "-" + std::to_string(::getpid()) + "-" +
                        std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  fs::create_directories(dir);
  return dir.string();
}

ServerOptions webOptions() {
  ServerOptions o;
  o.listen = "127.0.0.1:0";
  o.web_address = "127.0.0.1:0";
  o.metrics_address = "127.0.0.1:0";
  o.workers = 1;
  o.max_job_seconds = 20;
  o.log_level = "warn";
  return o;
}

// A server with the doors scene stored as "doors".
struct Fixture {
  explicit Fixture(const ServerOptions& options = webOptions())
      : server(PtoServer::start(options)), web("127.0.0.1", server->webPort()) {
    const pto::v1::Scene doors = io::loadSceneProtoFile(std::string(PTO_SOURCE_DIR) + "/scenes/doors.json");
    EXPECT_TRUE(server->registry().put("doors", doors).ok());
    web.set_read_timeout(10, 0);
  }
  std::unique_ptr<PtoServer> server;
  httplib::Client web;
};

template <typename Message>
Message parse(const std::string& json) {
  Message m;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &m).ok()) << json;
  return m;
}

// The error document's message, checking the status.
std::string errorOf(const httplib::Result& r, int status) {
  if (!r) return "no response";
  EXPECT_EQ(r->status, status) << r->body;
  return r->body;
}

std::string submit(httplib::Client& web, const std::string& budget = "0.3") {
  const std::string body =
      R"({"stored": {"scene_id": "doors"}, "overrides": {"time_budget": )" + budget +
      R"(, "seed": 3}, "label": "web-test"})";
  auto r = web.Post("/api/jobs", body, "application/json");
  EXPECT_TRUE(r);
  if (!r) return "";
  EXPECT_EQ(r->status, 201) << r->body;
  return parse<pto::v1::Job>(r->body).job_id();
}

TEST(WebView, ServesThePageAndTheStoredScenes) {
  Fixture f;
  auto page = f.web.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->get_header_value("Content-Type").find("text/html"), std::string::npos);
  EXPECT_NE(page->get_header_value("Content-Security-Policy").find("default-src 'self'"),
            std::string::npos);
  auto script = f.web.Get("/assets/job.js");
  ASSERT_TRUE(script);
  EXPECT_EQ(script->status, 200);
  EXPECT_GT(script->body.size(), 1000u);
  EXPECT_EQ(f.web.Get("/assets/nothing.js")->status, 404);

  auto scenes = f.web.Get("/api/scenes");
  ASSERT_TRUE(scenes);
  const auto list = parse<pto::v1::ListScenesResponse>(scenes->body);
  ASSERT_EQ(list.scenes_size(), 1);
  EXPECT_EQ(list.scenes(0).scene_id(), "doors");
  EXPECT_EQ(list.scenes(0).version(), 1);
  EXPECT_EQ(list.scenes(0).digest().size(), 64u);
  // Field names as in the .proto, as the CLI writes them.
  EXPECT_NE(scenes->body.find("\"scene_id\""), std::string::npos);

  auto scene = f.web.Get("/api/scenes/doors?version=1");
  ASSERT_TRUE(scene);
  EXPECT_EQ(parse<pto::v1::GetSceneResponse>(scene->body).scene().objects_size(), 3);
  EXPECT_NE(errorOf(f.web.Get("/api/scenes/nope"), 404).find("scene_id"), std::string::npos);
  EXPECT_NE(errorOf(f.web.Get("/api/scenes/doors?version=x"), 400).find("version: not an integer"),
            std::string::npos);
}

TEST(WebView, SubmitsListsAndCancelsJobsWithTheirTrees) {
  Fixture f;
  const std::string id = submit(f.web, "30");
  ASSERT_FALSE(id.empty());
  // The best tree arrives; its document is the gRPC one (PlanImprovement).
  pto::v1::PlanImprovement best;
  for (int i = 0; i < 200 && best.hypothesis_costs_size() == 0; ++i) {
    auto tree = f.web.Get("/api/jobs/" + id + "/tree");
    ASSERT_TRUE(tree);
    if (tree->status == 200) best = parse<pto::v1::PlanImprovement>(tree->body);
    std::this_thread::sleep_for(milliseconds(50));
  }
  ASSERT_EQ(best.hypothesis_costs_size(), 8);
  EXPECT_EQ(best.tree().hypothesis_names_size(), 8);

  auto listed = f.web.Get("/api/jobs?state=running&label=web&scene=doors");
  ASSERT_TRUE(listed);
  const auto jobs = parse<pto::v1::ListJobsResponse>(listed->body);
  ASSERT_EQ(jobs.jobs_size(), 1);
  EXPECT_EQ(jobs.jobs(0).job_id(), id);
  EXPECT_EQ(parse<pto::v1::ListJobsResponse>(f.web.Get("/api/jobs?label=other")->body).jobs_size(), 0);

  auto scene = f.web.Get("/api/jobs/" + id + "/scene");
  ASSERT_TRUE(scene);
  EXPECT_EQ(parse<pto::v1::GetSceneResponse>(scene->body).info().hypothesis_count(), 8);
  auto arm = f.web.Get("/api/jobs/" + id + "/arm");
  ASSERT_TRUE(arm);
  EXPECT_NE(arm->body.find("\"poses\":[]"), std::string::npos) << arm->body;  // not an arm

  auto cancelled = f.web.Post("/api/jobs/" + id + "/cancel");
  ASSERT_TRUE(cancelled);
  EXPECT_EQ(cancelled->status, 200);
  ASSERT_TRUE(f.server->jobs().find(id)->waitFinished(milliseconds(5000)));
  const auto job = parse<pto::v1::Job>(f.web.Get("/api/jobs/" + id)->body);
  EXPECT_EQ(job.state(), pto::v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(job.final().message(), "cancelled from the web view");
  EXPECT_EQ(job.best().hypothesis_costs_size(), 8);
}

TEST(WebView, ProjectsAMobileManipulatorsArmAtTheTreesNodes) {
  Fixture f;
  const pto::v1::Scene rescue =
      io::loadSceneProtoFile(std::string(PTO_SOURCE_DIR) + "/scenes/search_and_rescue.json");
  ASSERT_TRUE(f.server->registry().put("rescue", rescue).ok());
  auto submitted = f.web.Post(
      "/api/jobs", R"({"stored": {"scene_id": "rescue"}, "overrides": {"time_budget": 20, "seed": 1}})",
      "application/json");
  ASSERT_TRUE(submitted);
  ASSERT_EQ(submitted->status, 201) << submitted->body;
  const std::string id = parse<pto::v1::Job>(submitted->body).job_id();
  google::protobuf::Struct arm;
  for (int i = 0; i < 400; ++i) {
    arm = parse<google::protobuf::Struct>(f.web.Get("/api/jobs/" + id + "/arm")->body);
    if (arm.fields().at("poses").list_value().values_size() > 0) break;
    std::this_thread::sleep_for(milliseconds(50));
  }
  f.server->jobs().cancel(id);
  const auto& poses = arm.fields().at("poses").list_value();
  ASSERT_GT(poses.values_size(), 0) << "no tree within 20 s";
  const auto& first = poses.values(0).struct_value().fields();
  EXPECT_EQ(first.at("node").number_value(), 0.0);  // the start
  const auto& links = first.at("links").list_value();
  ASSERT_GT(links.values_size(), 7);  // the base and the Panda's links
  EXPECT_EQ(links.values(0).list_value().values_size(), 4);
  EXPECT_EQ(first.at("camera").list_value().values_size(), 3);
  const auto& body = first.at("body").list_value();
  ASSERT_GT(body.values_size(), 0);
  // Each body part is a pto.v1.Solid document with a shape and a pose.
  pto::v1::Solid solid;
  std::string json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(body.values(0).struct_value(), &json).ok());
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &solid).ok()) << json;
  EXPECT_NE(solid.shape_case(), pto::v1::Solid::SHAPE_NOT_SET) << json;
  // The start's first link hangs off the base, within a metre of the scene's start.
  EXPECT_NEAR(links.values(0).list_value().values(0).number_value(), rescue.start(0), 1.0);
  EXPECT_NEAR(links.values(0).list_value().values(1).number_value(), rescue.start(1), 1.0);
}

TEST(WebView, RefusesBadQueriesNamingTheParameter) {
  Fixture f;
  const auto expect = [&](const std::string& path, int status, const std::string& text) {
    const std::string body = errorOf(f.web.Get(path), status);
    EXPECT_NE(body.find(text), std::string::npos) << path << " -> " << body;
  };
  expect("/api/jobs?state=sleeping", 400, "state: unknown job state 'sleeping'");
  expect("/api/jobs?label=" + std::string(kMaxWebLabelLength + 1, 'a'), 400, "label: longer than 256 bytes");
  expect("/api/jobs?scene=" + std::string(kMaxWebQueryValueLength + 1, 'a'), 400, "scene: longer than");
  expect("/api/jobs?colour=red", 400, "colour: unknown query parameter; known: label, limit, scene, state");
  expect("/api/jobs?state=done&state=failed", 400, "state: given more than once");
  expect("/api/jobs?limit=0", 400, "limit: must be between 1 and 1000, got 0");
  expect("/api/jobs?limit=ten", 400, "limit: not an integer");
  expect("/api/jobs?a=1&b=2&c=3&d=4&e=5&f=6&g=7&h=8&i=9", 400, "query: more than 8 parameters");
  expect("/api/jobs/" + std::string(kMaxWebJobIdLength + 1, 'j'), 400, "job_id: longer than 64");
  expect("/api/jobs/job-0-none", 404, "job_id: no job 'job-0-none'");
  expect("/api/jobs/job-0-none/events", 404, "job_id: no job");
  expect("/api/scenes/" + std::string(kMaxSceneIdLength + 1, 's'), 400, "scene_id: longer than 128");
  expect("/api/nothing", 404, "path: no such page or endpoint");
  expect("/api/jobs?label=" + std::string(9000, 'a'), 414, "request: the request line is longer than 8192 bytes");
  expect("/api/scenes?page_token=" + std::string(kMaxWebQueryValueLength + 1, 'p'), 400,
         "page_token: longer than 256 bytes");
}

TEST(WebView, RefusesBadSubmissionsNamingTheField) {
  Fixture f;
  const auto expect = [&](const std::string& body, int status, const std::string& text) {
    const std::string reply = errorOf(f.web.Post("/api/jobs", body, "application/json"), status);
    EXPECT_NE(reply.find(text), std::string::npos) << body.substr(0, 80) << " -> " << reply;
  };
  expect("not json", 400, "body: not a pto.v1.PlanRequest in JSON");
  expect(R"({"stored": {"scene_id": "doors"}, "colour": 1})", 400, "body: not a pto.v1.PlanRequest");
  expect(R"({"inline_scene": {}})", 400, "scene_source: the web view plans stored scenes only");
  expect(R"({"stored": {"scene_id": "nope"}})", 404, "stored.scene_id: no scene 'nope'");
  expect(R"({"stored": {"scene_id": "doors"}, "overrides": {"time_budget": -1}})", 400,
         "overrides.time_budget");
  expect(R"({"stored": {"scene_id": "doors"}, "label": ")" + std::string(kMaxWebLabelLength + 1, 'x') + "\"}",
         400, "label: longer than 256 bytes");
  expect(std::string(kMaxWebBodyBytes + 1, ' '), 413, "body: larger than 65536 bytes");
  EXPECT_TRUE(f.server->jobs().list().empty());
}

TEST(WebView, RePlansFromAFinishedJobsNode) {
  Fixture f;
  const std::string id = submit(f.web, "1");
  for (int i = 0; i < 400 && f.server->jobs().find(id)->snapshot().state != JobState::kDone; ++i) {
    std::this_thread::sleep_for(milliseconds(50));
  }
  ASSERT_EQ(f.server->jobs().find(id)->snapshot().state, JobState::kDone);
  auto again = f.web.Post(
      "/api/jobs", R"({"from_job": {"job_id": ")" + id + R"(", "node": 0}, "overrides": {"time_budget": 0.3}})",
      "application/json");
  ASSERT_TRUE(again);
  ASSERT_EQ(again->status, 201) << again->body;
  const auto job = parse<pto::v1::Job>(again->body);
  EXPECT_EQ(job.scene().scene_id(), "doors");
  EXPECT_NE(job.job_id(), id);
  EXPECT_NE(errorOf(f.web.Post("/api/jobs", R"({"from_job": {"job_id": "job-0-none"}})",
                               "application/json"),
                    404)
                .find("from_job.job_id: no job 'job-0-none'"),
            std::string::npos);
}

TEST(WebView, TokensGuardEveryEndpointButTheStaticPage) {
  const std::string dir = tempDir("tokens");
  std::ofstream(dir + "/tokens") << "s3cret-token\n";
  ServerOptions options = webOptions();
  options.token_file = dir + "/tokens";
  Fixture f(options);
  EXPECT_NE(errorOf(f.web.Get("/api/jobs"), 401).find("authorization: missing bearer token"),
            std::string::npos);
  EXPECT_NE(errorOf(f.web.Get("/api/scenes", {{"Authorization", "Bearer wrong"}}), 401)
                .find("authorization: unknown token"),
            std::string::npos);
  EXPECT_EQ(errorOf(f.web.Post("/api/jobs", "{}", "application/json"), 401).find("job_id"),
            std::string::npos);
  EXPECT_EQ(errorOf(f.web.Get("/api/jobs/x/events"), 401).find("no job"), std::string::npos);
  auto ok = f.web.Get("/api/scenes", {{"Authorization", "Bearer s3cret-token"}});
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200);
  EXPECT_EQ(f.web.Get("/")->status, 200);  // the shell: no data, asks for the token
  EXPECT_TRUE(f.server->jobs().list().empty());
}

// Reads an event stream until `until` is in it or the stream ends; returns what it read.
std::string readEvents(int port, const std::string& path, const std::string& until,
                       std::atomic<bool>* opened = nullptr) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(20, 0);
  std::string text;
  (void)client.Get(path, [&](const char* data, std::size_t n) {
    if (opened != nullptr) *opened = true;
    text.append(data, n);
    return text.find(until) == std::string::npos;
  });
  return text;
}

TEST(WebView, StreamsTheJobAsServerSentEvents) {
  Fixture f;
  const std::string id = submit(f.web, "0.5");
  const std::string events = readEvents(f.server->webPort(), "/api/jobs/" + id + "/events",
                                        "\"final\"");
  EXPECT_EQ(events.find("event: job\ndata: {"), 0u) << events.substr(0, 200);
  EXPECT_NE(events.find("event: update\ndata: {\"job_id\":\"" + id + "\",\"improvement\""),
            std::string::npos);
  EXPECT_NE(events.find("\"final\":{\"status\":"), std::string::npos);
}

TEST(JobEventStream, StreamsOfOneJobShareEachTreesConversion) {
  Fixture f;
  const std::string id = submit(f.web, "0.3");
  const auto job = f.server->jobs().find(id);
  ASSERT_TRUE(job->waitFinished(milliseconds(10000)));
  SharedImprovementEvents shared;
  const JobSnapshot snapshot = job->snapshot();
  ASSERT_NE(snapshot.best, nullptr);
  const auto first = shared.get(snapshot);
  EXPECT_EQ(shared.get(snapshot).get(), first.get());  // converted once
  JobEventStream::Options options;
  options.shared = &shared;
  JobEventStream one(job, options);
  JobEventStream two(job, options);
  const std::string a = one.next(milliseconds(10));
  const std::string b = two.next(milliseconds(10));
  EXPECT_EQ(a, b);
  EXPECT_NE(a.find(*first), std::string::npos);
  EXPECT_TRUE(one.finished());
  EXPECT_EQ(one.next(milliseconds(10)), "");  // nothing after the final update
}

TEST(WebView, BoundsLiveConnectionsAndCountsThemInMetrics) {
  ServerOptions options = webOptions();
  options.web_max_connections = 1;
  Fixture f(options);
  const std::string id = submit(f.web, "3");
  std::atomic<bool> opened{false};
  std::thread first([&] { (void)readEvents(f.server->webPort(), "/api/jobs/" + id + "/events", "\"final\"", &opened); });
  for (int i = 0; i < 200 && !opened; ++i) std::this_thread::sleep_for(milliseconds(10));
  ASSERT_TRUE(opened);
  EXPECT_NE(errorOf(f.web.Get("/api/jobs/" + id + "/events"), 503).find("too many live connections (limit 1)"),
            std::string::npos);
  httplib::Client metrics("127.0.0.1", f.server->metricsPort());
  const std::string text = metrics.Get("/metrics")->body;
  EXPECT_NE(text.find("pto_web_live_connections 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("pto_web_connections_refused_total 1\n"), std::string::npos);
  f.server->jobs().cancel(id);
  first.join();
  for (int i = 0; i < 200 && f.server->metrics().renderPrometheus().find("pto_web_live_connections 0\n") == std::string::npos; ++i) {
    std::this_thread::sleep_for(milliseconds(10));
  }
  EXPECT_NE(f.server->metrics().renderPrometheus().find("pto_web_live_connections 0\n"), std::string::npos);
}

TEST(WebView, ServesHttpsWithTheServersCertificate) {
  const std::string d = tempDir("tls");
  const std::string command =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=localhost -addext "
      "subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout " + d + "/server.key -out " + d +
      "/server.crt >/dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << "openssl could not make a certificate";
  ServerOptions options = webOptions();
  options.tls_cert = d + "/server.crt";
  options.tls_key = d + "/server.key";
  Fixture f(options);
  httplib::SSLClient https("127.0.0.1", f.server->webPort());
  https.set_ca_cert_path((d + "/server.crt").c_str());
  https.enable_server_certificate_verification(true);
  auto r = https.Get("/api/scenes");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
  EXPECT_FALSE(f.web.Get("/api/scenes"));  // plain HTTP is not served
}

}  // namespace
}  // namespace pto::server
