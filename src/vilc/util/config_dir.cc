#include "vilc/util/config_dir.h"

#include <cstdlib>
#include <system_error>

namespace vilc {

std::string LocateConfigDir(const std::string& override_dir,
                            const std::filesystem::path& executable,
                            const std::string& source_config_dir) {
  if (!override_dir.empty()) {
    return override_dir;
  }
  if (!executable.empty()) {
    // <prefix>/bin/vilc -> <prefix>/share/vilc/configs (the install layout).
    const std::filesystem::path installed =
        executable.parent_path().parent_path() / "share" / "vilc" / "configs";
    std::error_code error;
    if (std::filesystem::is_directory(installed, error)) {
      return installed.string();
    }
  }
  return source_config_dir;
}

std::string ShippedConfigDir() {
  const char* override_dir = std::getenv(kConfigDirEnv);
  std::error_code error;
  // An unreadable /proc/self/exe (no procfs) leaves the path empty: step 2 is skipped.
  const std::filesystem::path executable = std::filesystem::read_symlink("/proc/self/exe", error);
  return LocateConfigDir(override_dir == nullptr ? "" : override_dir, executable,
                         VILC_SOURCE_CONFIG_DIR);
}

}  // namespace vilc
