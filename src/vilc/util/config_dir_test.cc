#include "vilc/util/config_dir.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;

const std::string kSourceConfigs = "/src/vilc/configs";

class ConfigDirTest : public ::testing::Test {
 protected:
  testing::TempDir temp_;
  // An install prefix laid out as `cmake --install` does: bin/vilc, share/vilc/configs.
  const fs::path prefix_ = temp_.path() / "prefix";
  const fs::path executable_ = prefix_ / "bin" / "vilc";
  const fs::path installed_ = prefix_ / "share" / "vilc" / "configs";
};

TEST_F(ConfigDirTest, OverrideComesFirst) {
  fs::create_directories(installed_);
  EXPECT_EQ(LocateConfigDir("/elsewhere/configs", executable_, kSourceConfigs),
            "/elsewhere/configs");
}

TEST_F(ConfigDirTest, InstalledConfigsBesideTheExecutable) {
  fs::create_directories(installed_);
  EXPECT_EQ(LocateConfigDir("", executable_, kSourceConfigs), installed_.string());
}

TEST_F(ConfigDirTest, SourceTreeWithoutAnInstalledDirectory) {
  fs::create_directories(prefix_ / "bin");
  EXPECT_EQ(LocateConfigDir("", executable_, kSourceConfigs), kSourceConfigs);
  // A file where the directory would be is not a configuration directory.
  fs::create_directories(installed_.parent_path());
  temp_.Write("prefix/share/vilc/configs", "");
  EXPECT_EQ(LocateConfigDir("", executable_, kSourceConfigs), kSourceConfigs);
}

TEST_F(ConfigDirTest, UnknownExecutable) {
  EXPECT_EQ(LocateConfigDir("", "", kSourceConfigs), kSourceConfigs);
}

TEST(ShippedConfigDirTest, EnvironmentOverride) {
  ASSERT_EQ(::setenv(kConfigDirEnv, "/from/the/environment", 1), 0);
  EXPECT_EQ(ShippedConfigDir(), "/from/the/environment");
  // Set but empty counts as not set.
  ASSERT_EQ(::setenv(kConfigDirEnv, "", 1), 0);
  EXPECT_EQ(ShippedConfigDir(), std::string(VILC_SOURCE_DIR) + "/configs");
  ASSERT_EQ(::unsetenv(kConfigDirEnv), 0);
}

TEST(ShippedConfigDirTest, BuildTreeFindsTheSourceConfigs) {
  // This test runs from the build tree, which has no share/vilc/configs.
  ASSERT_EQ(::unsetenv(kConfigDirEnv), 0);
  const std::string dir = ShippedConfigDir();
  EXPECT_EQ(dir, std::string(VILC_SOURCE_DIR) + "/configs");
  EXPECT_TRUE(fs::is_directory(fs::path(dir) / "scenarios"));
}

}  // namespace
}  // namespace vilc
