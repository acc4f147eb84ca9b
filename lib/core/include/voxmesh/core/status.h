// Status and Result: how every library function reports failure.
// No exceptions cross module boundaries; ITK/VTK exceptions are caught in io and
// turned into a Status whose message a user can act on.
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace voxmesh {

// One value per way input or work can fail; the CLI maps them to exit codes.
enum class ErrorCode {
  kOk = 0,
  kInvalidArgument,    // an option or parameter out of range
  kFileNotFound,       // input path does not exist / cannot be opened
  kUnsupportedFormat,  // unknown extension or unsupported voxel/element type
  kCorruptFile,        // header or data unreadable, truncated, inconsistent
  kInvalidGeometry,    // zero/negative spacing, singular direction, ...
  kTooLarge,           // would overflow the index type or exhaust memory
  kEmptyLabels,        // nothing left to mesh after label selection
  kIoError,            // writing failed (disk full, permissions, ...)
  kQualityFailure,     // mesh produced but an invariant does not hold
  kInternal,           // a bug: an invariant of our own code broke
};

const char* error_code_name(ErrorCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status ok() { return Status(); }
  static Status error(ErrorCode code, std::string message) {
    Status s;
    s.code_ = code;
    s.message_ = std::move(message);
    return s;
  }
  bool is_ok() const { return code_ == ErrorCode::kOk; }
  explicit operator bool() const { return is_ok(); }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

// A value or the Status that explains why there is none.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}          // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {}  // NOLINT
  bool is_ok() const { return value_.has_value(); }
  explicit operator bool() const { return is_ok(); }
  const Status& status() const { return status_; }
  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  T& operator*() & { return *value_; }
  const T& operator*() const& { return *value_; }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace voxmesh

// Propagate a failed Status/Result from an expression (function-local use only).
#define VOXMESH_RETURN_IF_ERROR(expr)                     \
  do {                                                    \
    auto voxmesh_status_ = (expr);                        \
    if (!voxmesh_status_.is_ok()) return voxmesh_status_; \
  } while (0)
