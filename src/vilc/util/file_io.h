#pragma once

// Whole-file reading and atomic writing. A file is written to a temporary
// name in the same directory, flushed to disk and renamed over the target, so
// a reader sees either the old file or the complete new one, never half.

#include <string>
#include <utility>
#include <vector>

#include "vilc/util/status.h"

namespace vilc {

StatusOr<std::string> ReadTextFile(const std::string& path);

// A command's file arguments by role, e.g. {"--out", "c.png"}.
using NamedPaths = std::vector<std::pair<std::string, std::string>>;

// Ok when no output is the same file as an input or as another output
// (paths compared after resolving `.`, `..` and symbolic links; existing
// files also by identity, so a hard link counts); otherwise an error naming
// both roles and the path. Empty paths are not given and are skipped.
Status CheckOutputsAreNew(const NamedPaths& inputs, const NamedPaths& outputs);

// Writes `contents` to `path` atomically (write temp, fsync, rename).
Status WriteFileAtomic(const std::string& path, const std::string& contents);

// A directory written as a whole: files go into a hidden staging directory
// next to the target (.NAME.partial.XXXXXX), and Commit() renames it onto
// the target, so the target appears complete or not at all. Dropped without
// Commit(), the staging directory is removed; if Commit() fails, it is kept
// as .NAME.kept.XXXXXX and the error names it. The target must not exist or
// be an empty directory (nothing is ever overwritten).
//
// A staging directory is locked (flock) while its writer lives; one left by
// a killed writer has no lock, and the next Create() for the same target
// removes it.
class StagedDirectory {
 public:
  static StatusOr<StagedDirectory> Create(const std::string& target);
  StagedDirectory(StagedDirectory&& other) noexcept;
  StagedDirectory& operator=(StagedDirectory&&) = delete;
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  ~StagedDirectory();

  // Where to write now (the staging directory).
  const std::string& path() const { return staging_; }
  const std::string& target() const { return target_; }
  // Creates a subdirectory of the staging directory.
  Status MakeSubdirectory(const std::string& name) const;
  Status Commit();

 private:
  StagedDirectory(std::string target, std::string staging, int lock_fd)
      : target_(std::move(target)), staging_(std::move(staging)), lock_fd_(lock_fd) {}
  std::string target_;
  std::string staging_;  // empty once committed or moved from
  int lock_fd_ = -1;     // holds the staging directory's flock
};

// An exclusive advisory lock (flock) on DIR/.vilc.lock while the object
// lives: one process at a time works on a session or a demo directory. The
// kernel drops the lock when its process ends, however it ends, so a killed
// run never leaves a directory locked. Not inherited by child processes.
class DirectoryLock {
 public:
  // Fails (kFailedPrecondition) while another process, or another lock
  // object of this one, holds the directory.
  static StatusOr<DirectoryLock> Acquire(const std::string& dir);
  DirectoryLock(DirectoryLock&& other) noexcept;
  DirectoryLock& operator=(DirectoryLock&&) = delete;
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;
  ~DirectoryLock();

 private:
  explicit DirectoryLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace vilc
