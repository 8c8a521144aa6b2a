#pragma once

// How both services take their requests: as bytes, so that a call's bearer token is checked on
// its metadata before its message is parsed.
//
// Every method of pto.v1.PlannerService and pto.v1.SceneService is registered as a raw callback
// method (grpc::ByteBuffer in and out). gRPC has received the request's bytes when a handler
// runs, but nothing has parsed them: a request without a valid token is refused UNAUTHENTICATED
// at the cost of a metadata lookup, whatever its size (a 30 MB scene costs no parse and no
// message objects). Only then is the message parsed; bytes that are not a valid message (for
// example a string field holding invalid UTF-8) get INVALID_ARGUMENT "request: ..." rather than
// gRPC C++'s bare UNIMPLEMENTED.
//
// With TLS, the token is checked earlier still, in gRPC's AuthMetadataProcessor (pto_server.cc),
// before the message is read at all; both checks are BearerTokenAuthenticator::check.

#include <string>
#include <utility>

#include <grpcpp/grpcpp.h>
#include <grpcpp/support/byte_buffer.h>
#include <grpcpp/support/proto_buffer_reader.h>
#include <grpcpp/support/proto_buffer_writer.h>
#include <grpcpp/impl/codegen/proto_utils.h>

#include "pto/server/bearer_auth.h"
#include "pto/server/metrics.h"
#include "pto/server/status_mapping.h"

namespace pto::server {

/// UNAUTHENTICATED (BearerTokenAuthenticator::check) unless `auth` is null or accepts the call.
[[nodiscard]] inline grpc::Status authorizeCall(const BearerTokenAuthenticator* auth,
                                                const grpc::CallbackServerContext& context) {
  return auth == nullptr ? grpc::Status::OK : auth->check(context.client_metadata());
}

/// Parses a request's bytes; INVALID_ARGUMENT naming the message type when they do not parse.
template <typename Message>
[[nodiscard]] grpc::Status parseWire(const grpc::ByteBuffer& bytes, Message& out) {
  grpc::ByteBuffer copy(bytes);  // shares the slices; the reader consumes its own buffer
  grpc::ProtoBufferReader reader(&copy);
  if (!reader.status().ok() || !out.ParseFromZeroCopyStream(&reader)) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "request: not a valid " + out.GetTypeName() +
                " message (is every string field valid UTF-8?)"};
  }
  return grpc::Status::OK;
}

/// The token checked first (authorizeCall), then the request parsed into `out` (parseWire).
template <typename Message>
[[nodiscard]] grpc::Status authorizedRequest(const BearerTokenAuthenticator* auth,
                                             const grpc::CallbackServerContext& context,
                                             const grpc::ByteBuffer& bytes, Message& out) {
  grpc::Status status = authorizeCall(auth, context);
  return status.ok() ? parseWire(bytes, out) : status;
}

/// Serializes a message into `out` (replacing what it held).
template <typename Message>
void toWire(const Message& message, grpc::ByteBuffer& out) {
  out.Clear();
  bool own_buffer = false;
  const grpc::Status status =
      grpc::SerializationTraits<Message>::Serialize(message, &out, &own_buffer);
  GPR_ASSERT(status.ok());
}

/// One unary call: checks the token, parses the request, runs `handler(request, response)`
/// (returning a grpc::Status; exceptions are mapped by guarded()), serializes the response when
/// the call succeeds, counts the call in `metrics` and finishes it.
template <typename Request, typename Response, typename Handler>
grpc::ServerUnaryReactor* answerUnary(grpc::CallbackServerContext* context,
                                      const BearerTokenAuthenticator* auth, Metrics* metrics,
                                      const char* method, const grpc::ByteBuffer& request_bytes,
                                      grpc::ByteBuffer& response_bytes, Handler&& handler) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  Request request;
  Response response;
  grpc::Status status = authorizedRequest(auth, *context, request_bytes, request);
  if (status.ok()) status = guarded([&] { return handler(request, response); });
  if (status.ok()) toWire(response, response_bytes);
  if (metrics != nullptr) metrics->rpcFinished(method, status.error_code());
  reactor->Finish(status);
  return reactor;
}

}  // namespace pto::server
