#pragma once

// `--reflection token`: server reflection for callers with a bearer token only.
//
// gRPC's reflection service is gRPC's own, so it cannot run the services' token check
// (wire_call.h). This interceptor runs it on the metadata of every call to
// /grpc.reflection.*: a call without a token the authenticator accepts is cancelled as soon as
// its metadata arrives, before reflection reads its first request. The caller sees CANCELLED
// (a server interceptor cannot choose the status); other methods pass untouched.

#include <memory>

#include <grpcpp/support/server_interceptor.h>

namespace pto::server {

class BearerTokenAuthenticator;

class ReflectionGuardFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  /// `auth` must outlive the server.
  explicit ReflectionGuardFactory(const BearerTokenAuthenticator& auth) : auth_(auth) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override;

 private:
  const BearerTokenAuthenticator& auth_;
};

}  // namespace pto::server
