#pragma once

// Status values for operations that can fail on valid input (a numerical
// failure, a missing file), and the check macro for broken contracts.
//
// Three kinds of check (docs/method.md, "Errors"):
//  - invalid user input at a module boundary -> a Status with a message;
//  - numerical outcome of an algorithm       -> a result struct with a status;
//  - a broken internal contract              -> VILC_CHECK, which throws.

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>

namespace vilc {

enum class StatusCode {
  kOk,
  kInvalidArgument,  // the caller passed something malformed
  kNotFound,         // a file, link or key does not exist
  kIoError,          // reading or writing failed
  kParseError,       // a file exists but its contents are malformed
  kFailedPrecondition,
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }
  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "invalid argument: <message>", or "ok".
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

template <typename... Args>
Status InvalidArgument(fmt::format_string<Args...> format, Args&&... args) {
  return {StatusCode::kInvalidArgument, fmt::format(format, std::forward<Args>(args)...)};
}
template <typename... Args>
Status NotFound(fmt::format_string<Args...> format, Args&&... args) {
  return {StatusCode::kNotFound, fmt::format(format, std::forward<Args>(args)...)};
}
template <typename... Args>
Status IoError(fmt::format_string<Args...> format, Args&&... args) {
  return {StatusCode::kIoError, fmt::format(format, std::forward<Args>(args)...)};
}
template <typename... Args>
Status FailedPrecondition(fmt::format_string<Args...> format, Args&&... args) {
  return {StatusCode::kFailedPrecondition, fmt::format(format, std::forward<Args>(args)...)};
}
template <typename... Args>
Status ParseError(fmt::format_string<Args...> format, Args&&... args) {
  return {StatusCode::kParseError, fmt::format(format, std::forward<Args>(args)...)};
}

// A value or the Status explaining why there is none.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}         // NOLINT(google-explicit-constructor)
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT(google-explicit-constructor)
    if (status_.ok()) {
      throw std::logic_error("StatusOr constructed from an ok Status without a value");
    }
  }

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  const T& value() const& {
    EnsureValue();
    return *value_;
  }
  T& value() & {
    EnsureValue();
    return *value_;
  }
  T&& value() && {
    EnsureValue();
    return std::move(*value_);
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  void EnsureValue() const {
    if (!value_) {
      throw std::logic_error("StatusOr has no value: " + status_.ToString());
    }
  }
  Status status_;
  std::optional<T> value_;
};

// Thrown by VILC_CHECK: a broken contract, i.e. a bug in the caller.
class ContractViolation : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] void FailCheck(const char* expression, const char* file, int line,
                            const std::string& message);

}  // namespace vilc

// Contract check: throws vilc::ContractViolation with the expression, the
// location and a formatted message. Not for user input (return a Status).
#define VILC_CHECK(condition, ...)                                                   \
  do {                                                                               \
    if (!(condition)) {                                                              \
      ::vilc::FailCheck(#condition, __FILE__, __LINE__, ::fmt::format(__VA_ARGS__)); \
    }                                                                                \
  } while (false)
