#include "vilc/util/file_io.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include <fmt/format.h>

namespace vilc {
namespace {

std::string ErrnoText() { return std::strerror(errno); }

// Writes all bytes, retrying on short writes and EINTR.
bool WriteAll(int fd, const std::string& contents) {
  const char* data = contents.data();
  size_t left = contents.size();
  while (left > 0) {
    const ssize_t written = ::write(fd, data, left);
    if (written < 0) {
      if (errno == EINTR) {
        continue;
      }
      return false;
    }
    data += written;
    left -= static_cast<size_t>(written);
  }
  return true;
}

}  // namespace

StatusOr<std::string> ReadTextFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return NotFound("'{}' does not exist or is not a regular file", path);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return IoError("cannot open '{}' for reading", path);
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) {
    return IoError("error while reading '{}'", path);
  }
  return buffer.str();
}

namespace {

bool SameFile(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path ca = fs::weakly_canonical(a, ec);
  const fs::path cb = ec ? fs::path() : fs::weakly_canonical(b, ec);
  if (!ec && ca == cb) {
    return true;
  }
  return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec) && !ec;
}

}  // namespace

Status CheckOutputsAreNew(const NamedPaths& inputs, const NamedPaths& outputs) {
  for (size_t i = 0; i < outputs.size(); ++i) {
    const auto& [role, path] = outputs[i];
    if (path.empty()) {
      continue;
    }
    for (const auto& [input_role, input] : inputs) {
      if (!input.empty() && SameFile(path, input)) {
        return InvalidArgument("{} {} is the input {}: an output never overwrites an input", role,
                               path, input_role);
      }
    }
    for (size_t j = i + 1; j < outputs.size(); ++j) {
      if (!outputs[j].second.empty() && SameFile(path, outputs[j].second)) {
        return InvalidArgument("{} and {} are the same file ({}): each output needs its own path",
                               role, outputs[j].first, path);
      }
    }
  }
  return Status::Ok();
}

Status WriteFileAtomic(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  // (fmt rather than operator+: GCC 12 reports a false -Wrestrict on the latter.)
  std::string temp_template =
      (dir / fmt::format(".{}.tmp.XXXXXX", target.filename().string())).string();
  const int fd = ::mkstemp(temp_template.data());
  if (fd < 0) {
    return IoError("cannot create a temporary file next to '{}': {}", path, ErrnoText());
  }
  const bool written = WriteAll(fd, contents) && ::fsync(fd) == 0;
  const std::string write_error = written ? "" : ErrnoText();
  ::fchmod(fd, 0644);
  if (::close(fd) != 0 || !written) {
    ::unlink(temp_template.c_str());
    return IoError("cannot write '{}': {}", path, written ? ErrnoText() : write_error);
  }
  if (::rename(temp_template.c_str(), path.c_str()) != 0) {
    const std::string error = ErrnoText();
    ::unlink(temp_template.c_str());
    return IoError("cannot rename the temporary file to '{}': {}", path, error);
  }
  return Status::Ok();
}

namespace {

// Removes the staging directories of `name` in `parent` whose writer is gone
// (nobody holds their flock: the kernel dropped it with the process).
void RemoveStaleStaging(const std::filesystem::path& parent, const std::string& name) {
  std::error_code ec;
  const std::string prefix = "." + name + ".partial.";
  for (const auto& entry : std::filesystem::directory_iterator(parent, ec)) {
    const std::string file = entry.path().filename().string();
    if (file.rfind(prefix, 0) != 0 || !entry.is_directory(ec)) {
      continue;
    }
    const int fd = ::open(entry.path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) {
      continue;
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      std::filesystem::remove_all(entry.path(), ec);
    }
    ::close(fd);
  }
}

// A staging directory whose commit failed, renamed out of the stale ones'
// way (.NAME.kept.XXXXXX); its path, or the old one if it cannot be renamed.
std::string Keep(const std::string& staging) {
  std::string kept = staging;
  const size_t at = kept.rfind(".partial.");
  if (at == std::string::npos) {
    return staging;
  }
  kept.replace(at, 9, ".kept.");
  return ::rename(staging.c_str(), kept.c_str()) == 0 ? kept : staging;
}

}  // namespace

StatusOr<StagedDirectory> StagedDirectory::Create(const std::string& target) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path path(target);
  if (fs::exists(path, ec) && (!fs::is_directory(path, ec) || !fs::is_empty(path, ec))) {
    return InvalidArgument("'{}' already exists and is not an empty directory; not overwriting it",
                           target);
  }
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) {
    return IoError("cannot create '{}': {}", parent.string(), ec.message());
  }
  RemoveStaleStaging(parent, path.filename().string());
  std::string staging_template =
      (parent / fmt::format(".{}.partial.XXXXXX", path.filename().string())).string();
  if (::mkdtemp(staging_template.data()) == nullptr) {
    return IoError("cannot create a staging directory next to '{}': {}", target, ErrnoText());
  }
  ::chmod(staging_template.c_str(), 0755);
  const int lock_fd = ::open(staging_template.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (lock_fd >= 0) {
    ::flock(lock_fd, LOCK_EX | LOCK_NB);
  }
  return StagedDirectory(target, staging_template, lock_fd);
}

StagedDirectory::StagedDirectory(StagedDirectory&& other) noexcept
    : target_(std::move(other.target_)),
      staging_(std::move(other.staging_)),
      lock_fd_(std::exchange(other.lock_fd_, -1)) {
  other.staging_.clear();
}

StagedDirectory::~StagedDirectory() {
  if (!staging_.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(staging_, ec);
  }
  if (lock_fd_ >= 0) {
    ::close(lock_fd_);
  }
}

Status StagedDirectory::MakeSubdirectory(const std::string& name) const {
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(staging_) / name, ec);
  if (ec) {
    return IoError("cannot create '{}' in '{}': {}", name, staging_, ec.message());
  }
  return Status::Ok();
}

Status StagedDirectory::Commit() {
  VILC_CHECK(!staging_.empty(), "StagedDirectory for '{}' committed twice", target_);
  std::error_code ec;
  // An empty target directory (checked in Create) is replaced; rmdir fails
  // if something appeared in it since, and then nothing is overwritten.
  // On failure the staging directory is kept, so no output is lost.
  if (std::filesystem::is_directory(target_, ec) && ::rmdir(target_.c_str()) != 0) {
    const std::string kept = Keep(std::exchange(staging_, ""));
    return IoError("'{}' is no longer empty; the output stays in '{}'", target_, kept);
  }
  if (::rename(staging_.c_str(), target_.c_str()) != 0) {
    const std::string error = ErrnoText();
    const std::string kept = Keep(std::exchange(staging_, ""));
    return IoError("cannot rename '{}' to '{}': {}", kept, target_, error);
  }
  staging_.clear();
  return Status::Ok();
}

StatusOr<DirectoryLock> DirectoryLock::Acquire(const std::string& dir) {
  const std::string path = dir + "/.vilc.lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    return IoError("cannot open the lock {}: {}", path, std::strerror(errno));
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd);
    if (error == EWOULDBLOCK) {
      return FailedPrecondition(
          "'{}' is in use by another vilc process (it holds {}); wait for it to end", dir, path);
    }
    return IoError("cannot lock {}: {}", path, std::strerror(error));
  }
  return DirectoryLock(fd);
}

DirectoryLock::DirectoryLock(DirectoryLock&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) {
    ::close(fd_);  // releases the lock
  }
}

}  // namespace vilc
