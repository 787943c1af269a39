#include "vilc/robot/joint_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

JointTable SampleTable(bool with_times) {
  JointTable table;
  for (int i = 0; i < 3; ++i) {
    JointVector q(6);
    for (int k = 0; k < 6; ++k) {
      // Values that need all 17 digits to round-trip.
      q[k] = std::sin(1.0 + i * 6 + k) / 3.0;
    }
    table.joints.push_back(q);
    if (with_times) {
      table.times.push_back(0.1 * i + 1.0 / 7.0);
    }
  }
  return table;
}

TEST(JointTable, RoundTripIsBitIdentical) {
  for (const bool with_times : {false, true}) {
    const JointTable table = SampleTable(with_times);
    const std::string text = FormatJointTable(table);
    EXPECT_EQ(text.substr(0, text.find('\n')),
              with_times ? "waypoint,time,q1,q2,q3,q4,q5,q6" : "waypoint,q1,q2,q3,q4,q5,q6");
    StatusOr<JointTable> back = ParseJointTable(text, 6);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ASSERT_EQ(back->joints.size(), 3U);
    EXPECT_EQ(back->has_times(), with_times);
    for (size_t i = 0; i < 3; ++i) {
      for (int k = 0; k < 6; ++k) {
        EXPECT_EQ(back->joints[i][k], table.joints[i][k]);
      }
      if (with_times) {
        EXPECT_EQ(back->times[i], table.times[i]);
      }
    }
  }
}

TEST(JointTable, ParsesHandWrittenFileWithCommentsAndSpaces) {
  StatusOr<JointTable> table =
      ParseJointTable("# commanded waypoints\nwaypoint, q1, q2\n0, 0.5, -1\n\n1, 0.25, 2e-1\n");
  ASSERT_TRUE(table.ok()) << table.status().ToString();
  ASSERT_EQ(table->joints.size(), 2U);
  EXPECT_EQ(table->joint_count(), 2);
  EXPECT_DOUBLE_EQ(table->joints[1][1], 0.2);
  EXPECT_FALSE(table->has_times());
}

TEST(JointTable, RejectsMalformedInputNamingTheLine) {
  const struct {
    const char* text;
    const char* message;
  } cases[] = {
      {"", "no header"},
      {"q1,q2\n0,1\n", "must start with 'waypoint'"},
      {"waypoint\n0\n", "no joint column"},
      {"waypoint,q1,q3\n", "expected 'q2'"},
      {"waypoint,q1,q2\n", "no waypoint rows"},
      {"waypoint,q1,q2\n0,1\n", "line 2: 2 values, expected 3"},
      {"waypoint,q1,q2\n0,1,2\n2,1,2\n", "line 3: waypoint 2 out of sequence"},
      {"waypoint,q1,q2\n0,1,nan\n", "line 2: column 3"},
      {"waypoint,q1,q2\n0,1,abc\n", "line 2: column 3"},
      // Physically impossible: a joint at 1e308 rad, times going back.
      {"waypoint,q1,q2\n0,1,1e308\n", "line 2: q2 = 1e+308 is not a joint position"},
      {"waypoint,time,q1\n0,0.5,1\n1,0.4,1\n", "line 3: time 0.4 s is not after"},
      {"waypoint,time,q1\n0,-999998.9,1\n", "line 2: time -999998.9 s is not after"},
      {"waypoint,q1,q2,q3,q4,q5,q6,q7,q8,q9,q10,q11,q12,q13\n",
       "line 1: 13 joint columns, expected 12"},
  };
  for (const auto& c : cases) {
    StatusOr<JointTable> table = ParseJointTable(c.text);
    ASSERT_FALSE(table.ok()) << c.text;
    EXPECT_NE(table.status().message().find(c.message), std::string::npos)
        << table.status().message();
  }
  StatusOr<JointTable> wrong_count = ParseJointTable("waypoint,q1,q2\n0,1,2\n", 6);
  ASSERT_FALSE(wrong_count.ok());
  EXPECT_NE(wrong_count.status().message().find("2 joint columns, expected 6"), std::string::npos);
}

TEST(JointTable, FileErrorsNameThePath) {
  const testing::TempDir dir;
  const std::string path = dir / "bad.csv";
  std::ofstream(path) << "waypoint,q1\n0,x\n";
  StatusOr<JointTable> table = ReadJointTable(path);
  ASSERT_FALSE(table.ok());
  EXPECT_NE(table.status().message().find(path), std::string::npos);
  const JointTable good = SampleTable(true);
  ASSERT_TRUE(WriteJointTable(dir / "good.csv", good).ok());
  StatusOr<JointTable> back = ReadJointTable(dir / "good.csv", 6);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->joints.back()[5], good.joints.back()[5]);
}

}  // namespace
}  // namespace vilc
