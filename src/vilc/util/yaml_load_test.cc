#include "vilc/util/yaml_load.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace vilc
