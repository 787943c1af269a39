#include "vilc/util/status_path.h"

namespace vilc {

Status FirstError(std::initializer_list<Status> checks) {
  for (const Status& status : checks) {
    if (!status.ok()) {
      return status;
    }
  }
  return Status::Ok();
}

Status WithPath(const Status& status, const std::string& path) {
  return status.ok() ? status : Status(status.code(), path + status.message());
}

}  // namespace vilc
