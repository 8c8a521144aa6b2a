#include "server_process.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <thread>

#include "pto/io/read_file.h"

namespace pto::testing {
namespace {

using std::chrono::milliseconds;

int exitStatus(int status) {
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::vector<char*> argvOf(std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return argv;
}

}  // namespace

ServerProcess::ServerProcess(const std::vector<std::string>& flags, const std::string& log_path) {
  int out[2];
  if (pipe(out) != 0) return;
  pid_ = fork();
  if (pid_ == 0) {
    dup2(out[1], STDOUT_FILENO);
    const int log = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (log >= 0) dup2(log, STDERR_FILENO);
    close(out[0]);
    close(out[1]);
    std::vector<std::string> args = {PTO_SERVER_BINARY};
    args.insert(args.end(), flags.begin(), flags.end());
    std::vector<char*> argv = argvOf(args);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(out[1]);
  out_ = fdopen(out[0], "r");
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0 && !reaped_) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  if (out_ != nullptr) fclose(out_);
}

int ServerProcess::readPort() {
  char line[512];
  while (out_ != nullptr && std::fgets(line, sizeof(line), out_) != nullptr) {
    const std::string text(line);
    const std::string marker = "pto-server listening on ";
    if (text.rfind(marker, 0) == 0) return std::stoi(text.substr(text.rfind(':') + 1));
  }
  return 0;
}

int ServerProcess::readMetricsPort() { return nextLinePort("metrics on "); }

int ServerProcess::readWebPort() { return nextLinePort("web view on "); }

int ServerProcess::nextLinePort(const std::string& marker) {
  char line[512];
  if (out_ == nullptr || std::fgets(line, sizeof(line), out_) == nullptr) return 0;
  const std::string text(line);
  if (text.rfind(marker, 0) != 0) return 0;
  return std::stoi(text.substr(text.rfind(':') + 1));
}

int ServerProcess::stop(int signal, milliseconds timeout) {
  kill(pid_, signal);
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      reaped_ = true;
      return exitStatus(status);
    }
    std::this_thread::sleep_for(milliseconds(10));
  }
  return -1;
}

int ServerProcess::wait() {
  int status = 0;
  waitpid(pid_, &status, 0);
  reaped_ = true;
  return exitStatus(status);
}

CommandResult runCommand(const std::vector<std::string>& command,
                         const std::vector<std::string>& env, milliseconds timeout) {
  CommandResult result;
  char out_path[] = "/tmp/pto-cmd-out-XXXXXX";
  char err_path[] = "/tmp/pto-cmd-err-XXXXXX";
  const int out_fd = mkstemp(out_path);
  const int err_fd = mkstemp(err_path);
  if (out_fd < 0 || err_fd < 0) return result;
  const pid_t pid = fork();
  if (pid == 0) {
    const int in = open("/dev/null", O_RDONLY);
    if (in >= 0) dup2(in, STDIN_FILENO);
    dup2(out_fd, STDOUT_FILENO);
    dup2(err_fd, STDERR_FILENO);
    for (const std::string& e : env) putenv(const_cast<char*>(e.c_str()));
    std::vector<std::string> args = command;
    std::vector<char*> argv = argvOf(args);
    execv(argv[0], argv.data());
    _exit(127);
  }
  const auto end = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) != pid) {
    if (std::chrono::steady_clock::now() > end) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(milliseconds(5));
  }
  result.exit_code = exitStatus(status);
  close(out_fd);
  close(err_fd);
  result.out = readFile(out_path);
  result.err = readFile(err_path);
  unlink(out_path);
  unlink(err_path);
  return result;
}

std::string httpGet(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return {};
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string response;
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0) {
    const std::string request = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
    if (write(fd, request.data(), request.size()) == static_cast<ssize_t>(request.size())) {
      char buffer[4096];
      ssize_t n = 0;
      while ((n = read(fd, buffer, sizeof(buffer))) > 0) response.append(buffer, n);
    }
  }
  close(fd);
  return response;
}

std::string readFile(const std::string& path) { return io::readWholeFile(path).value_or(""); }

}  // namespace pto::testing
