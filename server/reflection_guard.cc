#include "pto/server/reflection_guard.h"

#include <cstring>

#include <grpcpp/server_context.h>

#include "pto/server/bearer_auth.h"

namespace pto::server {
namespace {

constexpr const char* kReflectionPrefix = "/grpc.reflection.";

class ReflectionGuard final : public grpc::experimental::Interceptor {
 public:
  ReflectionGuard(grpc::experimental::ServerRpcInfo* info, const BearerTokenAuthenticator& auth)
      : info_(info), auth_(auth) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    using Hook = grpc::experimental::InterceptionHookPoints;
    if (methods->QueryInterceptionHookPoint(Hook::POST_RECV_INITIAL_METADATA) &&
        !auth_.check(*methods->GetRecvInitialMetadata()).ok()) {
      info_->server_context()->TryCancel();
    }
    methods->Proceed();
  }

 private:
  grpc::experimental::ServerRpcInfo* const info_;
  const BearerTokenAuthenticator& auth_;
};

}  // namespace

grpc::experimental::Interceptor* ReflectionGuardFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  const char* method = info->method();
  if (method == nullptr || std::strncmp(method, kReflectionPrefix, std::strlen(kReflectionPrefix)) != 0) {
    return nullptr;
  }
  return new ReflectionGuard(info, auth_);
}

}  // namespace pto::server
