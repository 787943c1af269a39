#pragma once

// Where the shipped configuration files (configs/: cameras, rigs, scenes,
// scenarios, the demo plan) are found at run time. ShippedConfigDir() takes
// the first of:
//   1. the environment variable VILC_CONFIG_DIR, when it is set and not empty
//      (used as given, whether or not the directory exists: a wrong override
//      is reported by the file that is then not found, never silently replaced);
//   2. <directory of the running executable>/../share/vilc/configs, when that
//      directory exists: an installed vilc (`cmake --install`, the Debian
//      package), e.g. /usr/bin/vilc reads /usr/share/vilc/configs, wherever
//      the prefix was moved to;
//   3. configs/ of the source tree the library was built from: a program run
//      from its build tree.

#include <filesystem>
#include <string>

namespace vilc {

// The environment variable that overrides the shipped configuration directory.
inline constexpr char kConfigDirEnv[] = "VILC_CONFIG_DIR";

// The directory of the shipped configuration files, found as described above
// (the running executable is read from /proc/self/exe).
std::string ShippedConfigDir();

// The lookup of ShippedConfigDir() on given inputs: `override_dir` is the value
// of VILC_CONFIG_DIR (empty: not set), `executable` the absolute path of the
// running program (empty: unknown), `source_config_dir` configs/ of the source
// tree. Only the existence of <executable>/../share/vilc/configs is read from
// the file system.
std::string LocateConfigDir(const std::string& override_dir,
                            const std::filesystem::path& executable,
                            const std::string& source_config_dir);

}  // namespace vilc
