#pragma once

// The one place where the service maps its errors onto gRPC status codes: registry errors, and
// exceptions escaping a handler (both services use the same mapping).

#include <string>

#include <grpcpp/support/status.h>

#include "pto/server/scene_registry.h"

namespace pto::server {

/// kInvalidArgument -> INVALID_ARGUMENT, kNotFound -> NOT_FOUND, kStorage -> INTERNAL; the
/// message is error.toString() ("field: message"), so it names the field at fault.
[[nodiscard]] grpc::Status toGrpcStatus(const RegistryError& error);

/// The status for the exception being handled; call only inside a catch block.
/// core::InvalidInputError -> INVALID_ARGUMENT with its "field: message"; any other exception ->
/// INTERNAL "internal error: ...".
[[nodiscard]] grpc::Status statusFromCurrentException();

/// Runs `handler` (returning a grpc::Status) and maps any exception it throws as above: no
/// exception ever reaches gRPC.
template <typename Handler>
[[nodiscard]] grpc::Status guarded(Handler&& handler) {
  try {
    return handler();
  } catch (...) {
    return statusFromCurrentException();
  }
}

}  // namespace pto::server
