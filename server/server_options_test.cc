#include "pto/server/server_options.h"

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace pto::server {
namespace {

using Env = std::map<std::string, std::string>;

ParsedOptions parse(const std::vector<std::string>& args, const Env& env = {}) {
  std::vector<const char*> argv = {"pto-server"};
  for (const std::string& arg : args) argv.push_back(arg.c_str());
  return parseServerOptions(static_cast<int>(argv.size()), argv.data(),
                            [&env](const std::string& name) -> std::optional<std::string> {
                              const auto found = env.find(name);
                              if (found == env.end()) return std::nullopt;
                              return found->second;
                            });
}

::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << part << "' not in:\n" << text;
}

// Every field, so that one comparison covers all of them.
void expectSameOptions(const ServerOptions& actual, const ServerOptions& expected) {
  EXPECT_EQ(actual.listen, expected.listen);
  EXPECT_EQ(actual.data_dir, expected.data_dir);
  EXPECT_EQ(actual.roadmap_dir, expected.roadmap_dir);
  EXPECT_EQ(actual.workers, expected.workers);
  EXPECT_EQ(actual.max_queued, expected.max_queued);
  EXPECT_DOUBLE_EQ(actual.max_job_seconds, expected.max_job_seconds);
  EXPECT_EQ(actual.max_job_vertices, expected.max_job_vertices);
  EXPECT_EQ(actual.max_job_memory_mb, expected.max_job_memory_mb);
  EXPECT_EQ(actual.max_message_mb, expected.max_message_mb);
  EXPECT_EQ(actual.tls_cert, expected.tls_cert);
  EXPECT_EQ(actual.tls_key, expected.tls_key);
  EXPECT_EQ(actual.tls_client_ca, expected.tls_client_ca);
  EXPECT_EQ(actual.token_file, expected.token_file);
  EXPECT_EQ(actual.log_level, expected.log_level);
  EXPECT_EQ(actual.log_format, expected.log_format);
  EXPECT_EQ(actual.metrics_address, expected.metrics_address);
  EXPECT_DOUBLE_EQ(actual.shutdown_grace_seconds, expected.shutdown_grace_seconds);
  EXPECT_DOUBLE_EQ(actual.lease_seconds, expected.lease_seconds);
}

// Values for every setting, other than the defaults, as flag name -> value text.
const std::map<std::string, std::string>& customValues() {
  static const std::map<std::string, std::string> values = {
      {"listen", "127.0.0.1:0"},
      {"data-dir", "/var/lib/pto"},
      {"roadmap-dir", "/var/cache/pto-roadmaps"},
      {"workers", "3"},
      {"max-queued", "0"},
      {"max-job-time", "12.5"},
      {"max-job-vertices", "200000"},
      {"max-job-memory-mb", "2048"},
      {"max-message-mb", "16"},
      {"tls-cert", "/etc/pto/cert.pem"},
      {"tls-key", "/etc/pto/key.pem"},
      {"tls-client-ca", "/etc/pto/ca.pem"},
      {"token-file", "/etc/pto/tokens"},
      {"log-level", "debug"},
      {"log-format", "json"},
      {"metrics-address", "[::1]:9090"},
      {"shutdown-grace", "0"},
      {"lease-seconds", "1.5"},
  };
  return values;
}

ServerOptions expectedCustomOptions() {
  ServerOptions o;
  o.listen = "127.0.0.1:0";
  o.data_dir = "/var/lib/pto";
  o.roadmap_dir = "/var/cache/pto-roadmaps";
  o.workers = 3;
  o.max_queued = 0;
  o.max_job_seconds = 12.5;
  o.max_job_vertices = 200000;
  o.max_job_memory_mb = 2048;
  o.max_message_mb = 16;
  o.tls_cert = "/etc/pto/cert.pem";
  o.tls_key = "/etc/pto/key.pem";
  o.tls_client_ca = "/etc/pto/ca.pem";
  o.token_file = "/etc/pto/tokens";
  o.log_level = "debug";
  o.log_format = "json";
  o.metrics_address = "[::1]:9090";
  o.shutdown_grace_seconds = 0;
  o.lease_seconds = 1.5;
  return o;
}

std::string envName(const std::string& flag) {
  std::string name = "PTO_";
  for (const char c : flag) name += c == '-' ? '_' : static_cast<char>(c - 'a' + 'A');
  return name;
}

TEST(ServerOptionsTest, Defaults) {
  const ParsedOptions parsed = parse({});
  EXPECT_EQ(parsed.exit_code, -1);
  EXPECT_EQ(parsed.output, "");
  const ServerOptions& o = parsed.options;
  EXPECT_EQ(o.listen, "0.0.0.0:50051");
  EXPECT_EQ(o.data_dir, "");
  EXPECT_EQ(o.roadmap_dir, "");
  EXPECT_EQ(o.workers, 0);
  EXPECT_EQ(o.max_queued, 64U);
  EXPECT_DOUBLE_EQ(o.max_job_seconds, 300.0);
  EXPECT_EQ(o.max_job_vertices, 0U);
  EXPECT_EQ(o.max_job_memory_mb, 0U);
  EXPECT_EQ(o.max_message_mb, 64);
  EXPECT_EQ(o.tls_cert, "");
  EXPECT_EQ(o.token_file, "");
  EXPECT_EQ(o.log_level, "info");
  EXPECT_EQ(o.log_format, "text");
  EXPECT_EQ(o.metrics_address, "");
  EXPECT_DOUBLE_EQ(o.shutdown_grace_seconds, 10.0);
  EXPECT_DOUBLE_EQ(o.lease_seconds, 3.0);
}

TEST(ServerOptionsTest, Flags) {
  std::vector<std::string> args;
  for (const auto& [flag, value] : customValues()) {
    args.push_back("--" + flag);
    args.push_back(value);
  }
  const ParsedOptions parsed = parse(args);
  ASSERT_EQ(parsed.exit_code, -1) << parsed.output;
  expectSameOptions(parsed.options, expectedCustomOptions());
}

TEST(ServerOptionsTest, FlagsWithEqualsSign) {
  const ParsedOptions parsed = parse({"--workers=5", "--listen=unix:/run/pto.sock"});
  ASSERT_EQ(parsed.exit_code, -1) << parsed.output;
  EXPECT_EQ(parsed.options.workers, 5);
  EXPECT_EQ(parsed.options.listen, "unix:/run/pto.sock");
}

TEST(ServerOptionsTest, RoadmapPersistenceFlags) {
  EXPECT_TRUE(parse({}).options.roadmap_cache_persist);
  EXPECT_EQ(parse({}).options.roadmap_cache_disk_mb, 2048u);
  const ParsedOptions parsed =
      parse({"--roadmap-cache-persist=false", "--roadmap-cache-disk-mb", "64"});
  ASSERT_EQ(parsed.exit_code, -1) << parsed.output;
  EXPECT_FALSE(parsed.options.roadmap_cache_persist);
  EXPECT_EQ(parsed.options.roadmap_cache_disk_mb, 64u);
  EXPECT_TRUE(parse({"--roadmap-cache-persist", "true"}).options.roadmap_cache_persist);
  const ParsedOptions bad = parse({"--roadmap-cache-persist=no"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--roadmap-cache-persist: must be true or false, not 'no'"),
            std::string::npos) << bad.output;
  const ParsedOptions negative = parse({"--roadmap-cache-disk-mb=-1"});
  EXPECT_EQ(negative.exit_code, 2);
  EXPECT_NE(negative.output.find("--roadmap-cache-disk-mb: must be between 0 and 16777216"),
            std::string::npos) << negative.output;
}

TEST(ServerOptionsTest, RoadmapDirDefaultsToTheDataDirsAndGivesAReplicaOneOfItsOwn) {
  EXPECT_EQ(roadmapDir(parse({}).options), "");  // scenes in memory: no files
  EXPECT_EQ(roadmapDir(parse({"--data-dir", "/d"}).options), "/d/roadmaps");
  EXPECT_EQ(roadmapDir(parse({"--database-url", "postgresql:///pto"}).options), "");
  const ParsedOptions replica =
      parse({"--database-url", "postgresql:///pto"}, {{"PTO_ROADMAP_DIR", "/cache/pto"}});
  ASSERT_EQ(replica.exit_code, -1) << replica.output;
  EXPECT_EQ(replica.options.roadmap_dir, "/cache/pto");
  EXPECT_EQ(roadmapDir(replica.options), "/cache/pto");
  EXPECT_EQ(roadmapDir(parse({"--data-dir", "/d", "--roadmap-dir", "r"}).options), "r");
  // An empty variable is unset (no error without a scene store), as for every flag.
  const ParsedOptions empty = parse({}, {{"PTO_ROADMAP_DIR", ""}});
  ASSERT_EQ(empty.exit_code, -1) << empty.output;
  EXPECT_EQ(roadmapDir(empty.options), "");
  // The switches that turn persistence off win over the directory (it is not touched).
  for (const std::string off : {"--roadmap-cache-persist=false", "--roadmap-cache-mb=0"}) {
    const ParsedOptions parsed = parse({"--database-url", "x", "--roadmap-dir", "/r", off});
    ASSERT_EQ(parsed.exit_code, -1) << parsed.output;
    EXPECT_EQ(roadmapDir(parsed.options), "") << off;
  }
}

TEST(ServerOptionsTest, EnvironmentVariables) {
  Env env;
  for (const auto& [flag, value] : customValues()) env[envName(flag)] = value;
  EXPECT_EQ(env.count("PTO_MAX_JOB_MEMORY_MB"), 1U);
  const ParsedOptions parsed = parse({}, env);
  ASSERT_EQ(parsed.exit_code, -1) << parsed.output;
  expectSameOptions(parsed.options, expectedCustomOptions());
}

TEST(ServerOptionsTest, FlagBeatsEnvironment) {
  const ParsedOptions parsed =
      parse({"--workers", "2", "--listen", "127.0.0.1:7000"},
            {{"PTO_WORKERS", "abc"}, {"PTO_LISTEN", "0.0.0.0:1"}, {"PTO_DATA_DIR", "/data"}});
  ASSERT_EQ(parsed.exit_code, -1) << parsed.output;
  EXPECT_EQ(parsed.options.workers, 2);  // the bad variable is not even looked at
  EXPECT_EQ(parsed.options.listen, "127.0.0.1:7000");
  EXPECT_EQ(parsed.options.data_dir, "/data");
}

TEST(ServerOptionsTest, EmptyVariableCountsAsUnset) {
  const ParsedOptions parsed = parse({}, {{"PTO_LISTEN", ""}, {"PTO_WORKERS", ""}});
  ASSERT_EQ(parsed.exit_code, -1) << parsed.output;
  EXPECT_EQ(parsed.options.listen, "0.0.0.0:50051");
  EXPECT_EQ(parsed.options.workers, 0);
}

TEST(ServerOptionsTest, ValueFromEitherSourceCompletesACombination) {
  const ParsedOptions parsed =
      parse({"--tls-cert", "cert.pem"}, {{"PTO_TLS_KEY", "key.pem"}, {"PTO_TLS_CLIENT_CA", "ca"}});
  ASSERT_EQ(parsed.exit_code, -1) << parsed.output;
  EXPECT_EQ(parsed.options.tls_key, "key.pem");
  EXPECT_EQ(parsed.options.tls_client_ca, "ca");
}

struct BadCase {
  std::vector<std::string> args;
  Env env;
  std::string message;  // the start of the output
};

TEST(ServerOptionsTest, BadValuesAreUsageErrorsNamingTheFlagOrVariable) {
  const std::vector<BadCase> cases = {
      {{"--workers", "257"}, {}, "--workers: must be between 0 and 256"},
      {{"--workers", "-1"}, {}, "--workers: must be between 0 and 256"},
      {{"--workers", "abc"}, {}, "--workers: not an integer: 'abc'"},
      {{"--workers", "2.5"}, {}, "--workers: not an integer: '2.5'"},
      {{"--workers", "99999999999999999999"}, {}, "--workers: must be between 0 and 256"},
      {{}, {{"PTO_WORKERS", "abc"}}, "PTO_WORKERS: not an integer: 'abc'"},
      {{}, {{"PTO_WORKERS", "1000"}}, "PTO_WORKERS: must be between 0 and 256"},
      {{"--max-queued", "-1"}, {}, "--max-queued: must be between 0 and 1000000"},
      {{}, {{"PTO_MAX_QUEUED", "many"}}, "PTO_MAX_QUEUED: not an integer: 'many'"},
      {{"--max-job-time", "0"}, {}, "--max-job-time: must be > 0 and at most 604800 (seconds)"},
      {{"--max-job-time", "-3"}, {}, "--max-job-time: must be > 0"},
      {{"--max-job-time", "1e9"}, {}, "--max-job-time: must be > 0"},
      {{"--max-job-time", "nan"}, {}, "--max-job-time: not a number of seconds: 'nan'"},
      {{"--max-job-time", "inf"}, {}, "--max-job-time: not a number of seconds: 'inf'"},
      {{"--max-job-time", "10s"}, {}, "--max-job-time: not a number of seconds: '10s'"},
      {{}, {{"PTO_MAX_JOB_TIME", "x"}}, "PTO_MAX_JOB_TIME: not a number of seconds: 'x'"},
      {{"--max-job-vertices", "-1"}, {}, "--max-job-vertices: must be between 0 and"},
      {{"--max-job-vertices", "1e6"}, {}, "--max-job-vertices: not an integer: '1e6'"},
      {{"--max-job-memory-mb", "-5"}, {}, "--max-job-memory-mb: must be between 0 and 16777216"},
      {{"--max-message-mb", "0"}, {}, "--max-message-mb: must be between 1 and 1024"},
      {{"--max-message-mb", "1025"}, {}, "--max-message-mb: must be between 1 and 1024"},
      {{"--listen", ""}, {}, "--listen: must not be empty"},
      {{"--listen", "50051"}, {}, "--listen: '50051': expected host:port"},
      {{"--listen", "localhost:99999"}, {}, "--listen: 'localhost:99999': the port must be"},
      {{"--listen", "unix:"}, {}, "--listen: 'unix:': the socket path is missing"},
      {{}, {{"PTO_LISTEN", "::1:80"}}, "PTO_LISTEN: '::1:80': an IPv6 host must be written in"},
      {{"--metrics-address", "9090"}, {}, "--metrics-address: '9090': expected host:port"},
      {{}, {{"PTO_METRICS_ADDRESS", ":9090"}}, "PTO_METRICS_ADDRESS: ':9090': expected host:port"},
      {{"--shutdown-grace", "-1"}, {}, "--shutdown-grace: must be between 0 and at most 3600"},
      {{}, {{"PTO_SHUTDOWN_GRACE", "soon"}}, "PTO_SHUTDOWN_GRACE: not a number of seconds"},
      {{"--lease-seconds", "0.2"}, {}, "--lease-seconds: must be at least 0.5 (seconds)"},
      {{"--lease-seconds", "61"}, {}, "--lease-seconds: must be > 0 and at most 60 (seconds)"},
      {{}, {{"PTO_LEASE_SECONDS", "1x"}}, "PTO_LEASE_SECONDS: not a number of seconds"},
      {{"--log-level", "loud"},
       {},
       "--log-level: must be one of trace|debug|info|warn|error|off, not 'loud'"},
      {{}, {{"PTO_LOG_FORMAT", "xml"}}, "PTO_LOG_FORMAT: must be one of text|json, not 'xml'"},
      {{"--tls-cert", "c.pem"}, {}, "--tls-cert: requires --tls-key"},
      {{}, {{"PTO_TLS_CERT", "c.pem"}}, "PTO_TLS_CERT: requires --tls-key"},
      {{"--tls-key", "k.pem"}, {}, "--tls-key: requires --tls-cert"},
      {{"--tls-client-ca", "ca.pem"}, {}, "--tls-client-ca: requires --tls-cert and --tls-key"},
      {{"--reflection", "token"}, {}, "--reflection: 'token' requires --token-file"},
      {{"--database-url", "postgresql:///pto", "--data-dir", "/tmp/x"}, {},
       "--database-url: cannot be used with --data-dir (one scene store)"},
      {{"--roadmap-dir", "/tmp/r"}, {}, "--roadmap-dir: requires --data-dir or --database-url"},
      {{}, {{"PTO_ROADMAP_DIR", "/tmp/r"}}, "PTO_ROADMAP_DIR: requires --data-dir or"},
      {{"--roadmap-dir", "/tmp/r", "--roadmap-cache-persist=false"}, {},
       "--roadmap-dir: requires --data-dir or --database-url"},
      {{"--database-url", "postgresql:///pto", "--roadmap-dir", std::string(4097, 'r')}, {},
       "--roadmap-dir: must be at most 4096 bytes, got 4097"},
      {{"--data-dir", "/" + std::string(5000, 'd')}, {},
       "--data-dir: must be at most 4096 bytes, got 5001"},
      {{}, {{"PTO_TOKEN_FILE", std::string(4097, 't')}},
       "PTO_TOKEN_FILE: must be at most 4096 bytes, got 4097"},
  };
  for (const BadCase& bad : cases) {
    const ParsedOptions parsed = parse(bad.args, bad.env);
    EXPECT_EQ(parsed.exit_code, 2) << bad.message;
    EXPECT_EQ(parsed.output.rfind(bad.message, 0), 0U) << parsed.output;
    EXPECT_TRUE(contains(parsed.output, "--help"));
  }
}

TEST(ServerOptionsTest, CommandLineMistakesAreUsageErrorsNamingTheFlag) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--bogus", "1"}, "--bogus"},
      {{"--workers"}, "--workers"},
      {{"stray"}, "stray"},
  };
  for (const auto& [args, named] : cases) {
    const ParsedOptions parsed = parse(args);
    EXPECT_EQ(parsed.exit_code, 2) << named;
    EXPECT_TRUE(contains(parsed.output, named));
  }
}

TEST(ServerOptionsTest, HelpListsFlagsAndVariables) {
  for (const std::string help : {"--help", "-h"}) {
    const ParsedOptions parsed = parse({help}, {{"PTO_WORKERS", "abc"}});
    EXPECT_EQ(parsed.exit_code, 0);
    EXPECT_TRUE(contains(parsed.output, "pto-server"));
    for (const auto& [flag, value] : customValues()) {
      EXPECT_TRUE(contains(parsed.output, "--" + flag));
      EXPECT_TRUE(contains(parsed.output, envName(flag)));
    }
    EXPECT_TRUE(contains(parsed.output, "0.0.0.0:50051"));  // a default
  }
}

}  // namespace
}  // namespace pto::server
