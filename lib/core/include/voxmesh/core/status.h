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

namespace detail {
// Prints "voxmesh: internal error: Result accessed without a value: <message>" on
// stderr and aborts. Out of line so the check costs one compare at each access.
[[noreturn]] void result_access_failure(const Status& status);
}  // namespace detail

// A value or the Status that explains why there is none: never both, never neither.
// Reading the value of an error Result (value(), operator*, operator->) is a bug in
// the caller; it is checked and aborts with the error's message rather than being
// undefined. Check first (`if (!r) return r.status();`) or use value_or().
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  // An OK Status carries no value, so it becomes a kInternal error rather than an
  // empty Result.
  Result(Status status)  // NOLINT: implicit by design
      : status_(status.is_ok() ? Status::error(ErrorCode::kInternal,
                                               "Result constructed from an OK Status (no value)")
                               : std::move(status)) {}

  bool is_ok() const { return value_.has_value(); }
  explicit operator bool() const { return is_ok(); }
  // OK when a value is held, else the error.
  const Status& status() const { return status_; }

  T& value() & { return checked(); }
  const T& value() const& { return checked(); }
  T&& value() && { return std::move(checked()); }
  T* operator->() { return &checked(); }
  const T* operator->() const { return &checked(); }
  T& operator*() & { return checked(); }
  const T& operator*() const& { return checked(); }
  T&& operator*() && { return std::move(checked()); }

  // The value, or `fallback` converted to T when this is an error.
  template <class U>
  T value_or(U&& fallback) const& {
    return value_ ? *value_ : static_cast<T>(std::forward<U>(fallback));
  }
  template <class U>
  T value_or(U&& fallback) && {
    return value_ ? std::move(*value_) : static_cast<T>(std::forward<U>(fallback));
  }

 private:
  T& checked() {
    if (!value_) detail::result_access_failure(status_);
    return *value_;
  }
  const T& checked() const {
    if (!value_) detail::result_access_failure(status_);
    return *value_;
  }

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
