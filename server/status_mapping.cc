#include "pto/server/status_mapping.h"

namespace pto::server {

grpc::Status toGrpcStatus(const RegistryError& error) {
  grpc::StatusCode code = grpc::StatusCode::INTERNAL;
  switch (error.code) {
    case RegistryErrorCode::kInvalidArgument:
      code = grpc::StatusCode::INVALID_ARGUMENT;
      break;
    case RegistryErrorCode::kNotFound:
      code = grpc::StatusCode::NOT_FOUND;
      break;
    case RegistryErrorCode::kStorage:
      code = grpc::StatusCode::INTERNAL;
      break;
  }
  return {code, error.toString()};
}

}  // namespace pto::server
