#include "vilc/drivers/ur_rtde.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace vilc {
namespace {

using ::testing::HasSubstr;

std::string Bytes(std::initializer_list<int> bytes) {
  std::string out;
  for (int b : bytes) {
    out += static_cast<char>(b);
  }
  return out;
}

// The RTDE guide's request of protocol version 2: size 5, 'V', uint16 2.
TEST(RtdePackages, ProtocolVersionRequestIsTheGuidesBytes) {
  EXPECT_EQ(EncodeRtdePackage(RtdePackageType::kRequestProtocolVersion, RtdeWriter().U16(2).data()),
            Bytes({0x00, 0x05, 0x56, 0x00, 0x02}));
  EXPECT_EQ(EncodeRtdePackage(RtdePackageType::kGetUrControlVersion, ""),
            Bytes({0x00, 0x03, 0x76}));
  EXPECT_EQ(EncodeRtdePackage(RtdePackageType::kStart, ""), Bytes({0x00, 0x03, 0x53}));
}

// v2 output setup: the frequency as a big-endian binary64 (125 = 0x405F400000000000),
// then the names.
TEST(RtdePackages, OutputSetupCarriesTheFrequencyThenTheNames) {
  RtdeWriter w;
  w.F64(125.0).Bytes("timestamp,actual_q");
  const std::string package = EncodeRtdePackage(RtdePackageType::kSetupOutputs, w.data());
  const std::string expected =
      Bytes({0x00, 3 + 8 + 18, 'O', 0x40, 0x5F, 0x40, 0, 0, 0, 0, 0}) + "timestamp,actual_q";
  EXPECT_EQ(package, expected);
}

TEST(RtdePackages, DataPackageDecodesBigEndianValues) {
  // recipe 7 | DOUBLE 1.5 | INT32 -2 | UINT32 2 | UINT64 8 | UINT8 1 | VECTOR6D 0.5 x 6
  std::string payload = Bytes({7, 0x3F, 0xF8, 0, 0, 0, 0, 0, 0, 0xFF, 0xFF, 0xFF, 0xFE,
                               0, 0,    0,    2, 0, 0, 0, 0, 0, 0,    0,    8,    1});
  for (int i = 0; i < 6; ++i) {
    payload += Bytes({0x3F, 0xE0, 0, 0, 0, 0, 0, 0});
  }
  const std::vector<RtdeVariableType> types = {
      RtdeVariableType::kDouble, RtdeVariableType::kInt32, RtdeVariableType::kUint32,
      RtdeVariableType::kUint64, RtdeVariableType::kUint8, RtdeVariableType::kVector6d};
  uint8_t recipe = 0;
  StatusOr<std::vector<RtdeValue>> values = DecodeRtdeData(payload, 2, types, &recipe);
  ASSERT_TRUE(values.ok()) << values.status().ToString();
  EXPECT_EQ(recipe, 7);
  EXPECT_EQ((*values)[0].number, 1.5);
  EXPECT_EQ((*values)[1].signed_integer, -2);
  EXPECT_EQ((*values)[2].unsigned_integer, 2U);
  EXPECT_EQ((*values)[3].unsigned_integer, 8U);
  EXPECT_EQ((*values)[4].unsigned_integer, 1U);
  EXPECT_EQ((*values)[5].vector6d[5], 0.5);
  // Encoding gives the same bytes back.
  EXPECT_EQ(EncodeRtdeData(2, 7, *values), payload);
  // Protocol 1 has no recipe id: the same values are one byte shorter.
  EXPECT_EQ(EncodeRtdeData(1, 7, *values), payload.substr(1));
  // A payload that does not match the recipe is refused.
  StatusOr<std::vector<RtdeValue>> short_one = DecodeRtdeData(payload.substr(0, 10), 2, types);
  ASSERT_FALSE(short_one.ok());
  EXPECT_THAT(short_one.status().message(), HasSubstr("does not match the recipe (6 variables)"));
}

TEST(RtdePackages, TextMessagesOfBothProtocols) {
  const std::string v2 = Bytes({5, 'h', 'e', 'l', 'l', 'o', 3, 's', 'r', 'c', 1});
  StatusOr<RtdeTextMessage> m = DecodeRtdeTextMessage(v2, 2);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->message, "hello");
  EXPECT_EQ(m->source, "src");
  EXPECT_EQ(m->level, 1);
  EXPECT_EQ(EncodeRtdeTextMessage(2, *m), v2);
  StatusOr<RtdeTextMessage> v1 = DecodeRtdeTextMessage(Bytes({2, 'o', 'k'}), 1);
  ASSERT_TRUE(v1.ok());
  EXPECT_EQ(v1->level, 2);
  EXPECT_EQ(v1->message, "ok");
  EXPECT_FALSE(DecodeRtdeTextMessage(Bytes({9, 'x'}), 2).ok());
}

TEST(RtdePackages, NamesTypesAndModes) {
  EXPECT_EQ(SplitRtdeNames("a,b,,c"), (std::vector<std::string>{"a", "b", "", "c"}));
  StatusOr<RtdeVariableType> t = ParseRtdeVariableType("VECTOR6D");
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(*t, RtdeVariableType::kVector6d);
  EXPECT_THAT(ParseRtdeVariableType("VECTOR3D").status().message(),
              HasSubstr("'VECTOR3D' is not one the driver reads"));
  EXPECT_EQ(UrRobotModeName(7), "RUNNING");
  EXPECT_EQ(UrRobotModeName(-1), "NO_CONTROLLER");
  EXPECT_EQ(UrSafetyModeName(3), "PROTECTIVE_STOP");
  EXPECT_EQ(UrSafetyModeName(7), "ROBOT_EMERGENCY_STOP");
  EXPECT_EQ(UrSafetyModeName(99), "safety mode 99");
  EXPECT_EQ(UrRuntimeStateName(2), "PLAYING");
}

}  // namespace
}  // namespace vilc
