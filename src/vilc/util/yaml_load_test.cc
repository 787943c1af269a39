#include "vilc/util/yaml_load.h"

#include <gtest/gtest.h>

#include <string>

#include "vilc/util/deep_text_testing.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

TEST(LoadYaml, RefusesARepeatedKeyNamingTheLineAndPath) {
  EXPECT_EQ(LoadYaml("law: thesis\nlaw: norm-optimal\n", "cell.yaml").status().message(),
            "cell.yaml:2: key 'law' is given twice");
  EXPECT_EQ(LoadYaml("gains:\n  kp: 0.2\n  kd: 0.1\n  kp: 0.3\n", "c.yaml").status().message(),
            "c.yaml:4: key 'gains.kp' is given twice");
  EXPECT_EQ(LoadYaml("objects:\n  - {name: a, name: b}\n", "s.yaml").status().message(),
            "s.yaml:2: key 'objects[0].name' is given twice");
}

TEST(LoadYaml, KeepsWhatIsNotRepeated) {
  StatusOr<YAML::Node> root = LoadYaml("a: {x: 1}\nb: {x: 2}\nc: [{x: 3}, {x: 4}]\n", "ok.yaml");
  ASSERT_TRUE(root.ok()) << root.status().message();
  EXPECT_EQ((*root)["b"]["x"].as<int>(), 2);
  EXPECT_EQ((*root)["c"][1]["x"].as<int>(), 4);
  EXPECT_EQ(LoadYaml("a: [1, 2\n", "bad.yaml").status().code(), StatusCode::kParseError);
}

// Every YAML file vilc reads gets the size, nesting and NUL checks of the
// camera files before yaml-cpp sees it.
TEST(LoadYaml, RefusesDeepBigOrBinaryTextBeforeParsing) {
  EXPECT_EQ(LoadYaml("a: " + testing::Repeat("[", 100) + testing::Repeat("]", 100), "deep.yaml")
                .status()
                .message(),
            "deep.yaml: nesting depth 103 exceeds the limit of 64 (YAML collections, block levels "
            "counted twice); refused before parsing");
  EXPECT_EQ(LoadYaml(std::string("a: 1\n\0b: 2\n", 11), "nul.yaml").status().message(),
            "nul.yaml: a NUL byte at offset 5: not a text file");
  EXPECT_TRUE(
      LoadYaml("a: " + testing::Repeat("[", 60) + testing::Repeat("]", 60), "ok.yaml").ok());
  testing::TempDir temp;
  const std::string big = temp.Write("big.yaml", "a: 1\n" + std::string(kMaxInputFileBytes, '#'));
  EXPECT_EQ(LoadYamlFile(big).status().message(),
            big + ": 16777221 bytes exceeds the limit of 16777216 bytes (16 MiB)");
}

}  // namespace
}  // namespace vilc
