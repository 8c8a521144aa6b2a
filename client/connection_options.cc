#include "pto/client/connection_options.h"

#include <optional>
#include <stdexcept>
#include <utility>

#include "pto/io/read_file.h"

namespace pto::client {
namespace {

std::string readPem(const std::string& path, const char* what) {
  std::optional<std::string> text = io::readWholeFile(path);
  if (!text) throw std::runtime_error(std::string(what) + ": cannot read '" + path + "'");
  return std::move(*text);
}

/// The load-balancing policy's name, checked: gRPC would ignore an unknown one silently.
std::string loadBalancingPolicy(const std::string& name) {
  if (name.empty() || name == "pick_first" || name == "round_robin") return name;
  throw std::runtime_error("load balancing: '" + name.substr(0, 64) +
                           "' is not a policy (pick_first or round_robin)");
}

}  // namespace

std::shared_ptr<grpc::Channel> makeChannel(const ConnectionOptions& options) {
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (options.tls) {
    grpc::SslCredentialsOptions ssl;
    if (!options.ca_file.empty()) ssl.pem_root_certs = readPem(options.ca_file, "CA file");
    if (!options.cert_file.empty() || !options.key_file.empty()) {
      if (options.cert_file.empty() || options.key_file.empty()) {
        throw std::runtime_error("a client certificate needs both its certificate and its key file");
      }
      ssl.pem_cert_chain = readPem(options.cert_file, "client certificate");
      ssl.pem_private_key = readPem(options.key_file, "client key");
    }
    credentials = grpc::SslCredentials(ssl);
  } else {
    credentials = grpc::InsecureChannelCredentials();
  }
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(options.max_message_mb * 1024 * 1024);
  arguments.SetMaxSendMessageSize(options.max_message_mb * 1024 * 1024);
  const std::string policy = loadBalancingPolicy(options.load_balancing);
  if (!policy.empty()) arguments.SetLoadBalancingPolicyName(policy);
  return grpc::CreateCustomChannel(options.target, credentials, arguments);
}

}  // namespace pto::client
