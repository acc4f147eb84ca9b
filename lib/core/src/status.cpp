#include "voxmesh/core/status.h"

#include <cstdio>
#include <cstdlib>

namespace voxmesh {

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk:
      return "ok";
    case ErrorCode::kInvalidArgument:
      return "invalid argument";
    case ErrorCode::kFileNotFound:
      return "file not found";
    case ErrorCode::kUnsupportedFormat:
      return "unsupported format";
    case ErrorCode::kCorruptFile:
      return "corrupt file";
    case ErrorCode::kInvalidGeometry:
      return "invalid geometry";
    case ErrorCode::kTooLarge:
      return "too large";
    case ErrorCode::kEmptyLabels:
      return "no labels to mesh";
    case ErrorCode::kIoError:
      return "i/o error";
    case ErrorCode::kQualityFailure:
      return "quality failure";
    case ErrorCode::kInternal:
      return "internal error";
  }
  return "unknown";
}

namespace detail {

void result_access_failure(const Status& status) {
  std::fprintf(stderr, "voxmesh: internal error: Result accessed without a value: %s\n",
               status.message().c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace detail

}  // namespace voxmesh
