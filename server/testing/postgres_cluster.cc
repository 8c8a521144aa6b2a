#include "pto/server/testing/postgres_cluster.h"

#include <netinet/in.h>
#include <pwd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace pto::server::testing {
namespace {

constexpr const char* kPostgresBin = "/usr/lib/postgresql/15/bin";

int freePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof(address);
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    port = ntohs(address.sin_port);
  }
  ::close(fd);
  return port;
}

std::string shellQuoted(const std::string& text) { return "'" + text + "'"; }

}  // namespace

PostgresCluster::PostgresCluster() : bin_(kPostgresBin) {
  if (!std::filesystem::exists(bin_ + "/initdb")) {
    error_ = bin_ + "/initdb not found (Debian package postgresql-15)";
    return;
  }
  char pattern[] = "/tmp/pto-postgres-XXXXXX";
  if (::mkdtemp(pattern) == nullptr) {
    error_ = "cannot create a temporary directory";
    return;
  }
  dir_ = pattern;
  const bool root = ::geteuid() == 0;
  user_ = root ? "postgres" : "";
  if (root && std::system(("chown postgres " + shellQuoted(dir_)).c_str()) != 0) {
    error_ = "cannot give " + dir_ + " to the postgres user";
    return;
  }
  port_ = freePort();
  const std::string port = std::to_string(port_);
  // mkdtemp's path holds no blanks or quotes, so the commands need no quoting of their own.
  if (!run(bin_ + "/initdb -D " + dir_ + "/data -A trust -U postgres > " + dir_ +
           "/initdb.log 2>&1") ||
      !startServer() ||
      !run(bin_ + "/createdb -h 127.0.0.1 -p " + port + " -U postgres pto")) {
    error_ = "the cluster did not start; see " + dir_;
    return;
  }
  url_ = databaseUrl("pto");
}

PostgresCluster::~PostgresCluster() {
  if (dir_.empty()) return;
  if (port_ != 0 && std::filesystem::exists(dir_ + "/data/postmaster.pid")) {
    (void)run(bin_ + "/pg_ctl -D " + dir_ + "/data -m immediate stop > /dev/null");
  }
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

bool PostgresCluster::startServer() {
  const std::string port = std::to_string(port_);
  return run(bin_ + "/pg_ctl -D " + dir_ + "/data -o \"-p " + port + " -k " + dir_ +
             " -c listen_addresses=127.0.0.1 -c fsync=off\" -l " + dir_ + "/log -w start > /dev/null");
}

bool PostgresCluster::restart() {
  if (!run(bin_ + "/pg_ctl -D " + dir_ + "/data -m immediate stop > /dev/null")) return false;
  return startServer();
}

std::string PostgresCluster::freshDatabase(const std::string& name) const {
  const std::string port = std::to_string(port_);
  if (!run(bin_ + "/createdb -h 127.0.0.1 -p " + port + " -U postgres " + name)) return "";
  return databaseUrl(name);
}

std::string PostgresCluster::databaseUrl(const std::string& name) const {
  return "postgresql://postgres@127.0.0.1:" + std::to_string(port_) + "/" + name;
}

bool PostgresCluster::run(const std::string& command) const {
  const std::string line =
      user_.empty() ? command : "runuser -u " + user_ + " -- sh -c " + shellQuoted(command);
  return std::system(line.c_str()) == 0;
}

}  // namespace pto::server::testing
