#include "pto/server/status_mapping.h"

#include <exception>

#include "pto/core/base/errors.h"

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

grpc::Status statusFromCurrentException() {
  try {
    throw;
  } catch (const core::InvalidInputError& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  } catch (const std::exception& e) {
    return {grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what()};
  } catch (...) {
    return {grpc::StatusCode::INTERNAL, "internal error"};
  }
}

}  // namespace pto::server
