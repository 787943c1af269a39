#pragma once

// What the fuzz targets share (docs/fuzzing.md): the fuzzer's bytes as a
// file in a scratch directory of the process, since the readers take paths,
// and a check of the properties a target asserts on what a reader accepted.
// The directory, $TMPDIR/vilc_fuzz_PID, is removed when the process exits
// normally (libFuzzer's -max_total_time and -runs end by exit()).

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "vilc/util/status.h"

namespace vilc::fuzz {

class ScratchDir {
 public:
  ScratchDir()
      : path_(std::filesystem::temp_directory_path() /
              ("vilc_fuzz_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline const ScratchDir& Scratch() {
  static const ScratchDir dir;
  return dir;
}

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Writes `text` to `name` below the scratch directory (made when missing);
// returns the file's path.
inline std::string WriteScratchFile(const std::string& name, std::string_view text) {
  const std::filesystem::path path = Scratch().path() / name;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path.string();
}

// The input as the file `name` below the scratch directory.
inline std::string WriteInput(const std::string& name, const uint8_t* data, size_t size) {
  return WriteScratchFile(name, AsText(data, size));
}

// True when the input names a device or kernel file system: a reader that
// follows a path in its file (a rig's robot and hand-eye files) would read
// /dev/zero or /proc/kcore without end, which is the path's fault, not the
// reader's.
inline bool NamesSystemFiles(std::string_view text) {
  for (std::string_view dir : {"/dev", "/proc", "/sys"}) {
    if (text.find(dir) != std::string_view::npos) {
      return true;
    }
  }
  return false;
}

// With VILC_FUZZ_VERBOSE set, prints what the reader said of the input
// ("ok", or its error): to check that a seed reads, or why it does not.
inline void Note(const Status& status) {
  if (std::getenv("VILC_FUZZ_VERBOSE") != nullptr) {
    std::fprintf(stderr, "fuzz: reader: %s\n", status.ok() ? "ok" : status.ToString().c_str());
  }
}

// A property of an accepted input that does not hold: a finding, reported
// by libFuzzer as a crash with the input saved.
[[noreturn]] inline void Fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz: %s: %s\n", what, detail.c_str());
  std::abort();
}

}  // namespace vilc::fuzz
