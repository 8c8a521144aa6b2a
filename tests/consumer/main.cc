// Uses the installed client library: asks a server that is not there for its health and expects
// UNAVAILABLE within the deadline; with an address argument, asks that server and expects SERVING.

#include <chrono>
#include <iostream>

#include "pto/client/pto_client.h"

int main(int argc, char** argv) {
  pto::client::ConnectionOptions options;
  options.target = argc > 1 ? argv[1] : "127.0.0.1:1";
  options.default_timeout = std::chrono::milliseconds(1500);
  options.max_retries = 1;
  pto::client::PtoClient client(options);
  bool serving = false;
  const grpc::Status status = client.health(&serving);
  std::cout << "health of " << options.target << ": " << status.error_code() << " "
            << (serving ? "SERVING" : "not serving") << "\n";
  if (argc > 1) return status.ok() && serving ? 0 : 1;
  return status.error_code() == grpc::StatusCode::UNAVAILABLE ? 0 : 1;
}
