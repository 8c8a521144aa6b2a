// pto: the command line client of pto-server. `pto --help`; docs/cli.md.

#include <unistd.h>

#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>

#include "pto/client/cli.h"

int main(int argc, char** argv) {
  pto::client::CliEnvironment environment;
  environment.getenv = [](const std::string& name) -> std::optional<std::string> {
    const char* value = std::getenv(name.c_str());
    if (value == nullptr || *value == '\0') return std::nullopt;
    return std::string(value);
  };
  environment.interactive = isatty(STDOUT_FILENO) != 0;
  return pto::client::runCli(argc, argv, std::cout, std::cerr, environment);
}
