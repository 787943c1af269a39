#include "vilc/util/status.h"

namespace vilc {

const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidArgument:
      return "invalid argument";
    case StatusCode::kNotFound:
      return "not found";
    case StatusCode::kIoError:
      return "i/o error";
    case StatusCode::kParseError:
      return "parse error";
    case StatusCode::kFailedPrecondition:
      return "failed precondition";
  }
  return "unknown";
}

std::string Status::ToString() const {
  if (ok()) {
    return "ok";
  }
  return fmt::format("{}: {}", StatusCodeName(code_), message_);
}

void FailCheck(const char* expression, const char* file, int line, const std::string& message) {
  throw ContractViolation(
      fmt::format("{}:{}: check failed: {}: {}", file, line, expression, message));
}

}  // namespace vilc
