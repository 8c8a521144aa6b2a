#pragma once

// The one place where the service maps its errors onto gRPC status codes.

#include <grpcpp/support/status.h>

#include "pto/server/scene_registry.h"

namespace pto::server {

/// kInvalidArgument -> INVALID_ARGUMENT, kNotFound -> NOT_FOUND, kStorage -> INTERNAL; the
/// message is error.toString() ("field: message"), so it names the field at fault.
[[nodiscard]] grpc::Status toGrpcStatus(const RegistryError& error);

}  // namespace pto::server
