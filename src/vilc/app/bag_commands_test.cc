// `vilc bag export | import` from the command line, on the small session of
// drivers/ros_bag_testing.h (made without rendering).

#include "vilc/app/bag_commands.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/core.hpp>

#include "vilc/app/cli_testing.h"
#include "vilc/drivers/ros_bag_testing.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using testing::BagTestSession;
using ::testing::HasSubstr;
using testing::Vilc;

TEST(BagCommands, ExportThenImportGivesTheSessionsRecordings) {
  testing::TempDir tmp;
  const BagTestSession original(tmp / "session");
  const std::string bag = tmp / "s.bag";
  const testing::CommandRun exported =
      Vilc({"bag", "export", tmp / "session", bag, "--compression", "bz2"});
  ASSERT_EQ(exported.code, 0) << exported.err;
  EXPECT_THAT(exported.out, HasSubstr("3 runs of"));
  EXPECT_THAT(exported.out, HasSubstr("(12 images, 7 deviations; 1 failed estimates not written)"));
  EXPECT_TRUE(fs::exists(bag));

  const std::string out = tmp / "imported";
  const testing::CommandRun imported = Vilc({"bag", "import", bag, "--out", out});
  ASSERT_EQ(imported.code, 0) << imported.err;
  EXPECT_THAT(imported.out, HasSubstr("3 runs of 4 waypoints"));
  EXPECT_THAT(imported.out, HasSubstr("vilc resume " + out));
  StatusOr<Session> session = Session::Open(out, SessionAccess::kRead);
  ASSERT_TRUE(session.ok()) << session.status().ToString();
  StatusOr<RunRecord> record = session->ReadRecord(2, BagTestSession::kWaypoints, 6);
  ASSERT_TRUE(record.ok()) << record.status().ToString();
  EXPECT_EQ(record->joints.joints, BagTestSession::Recorded(2));
  EXPECT_EQ(cv::norm(record->images[3], BagTestSession::Image(2, 3), cv::NORM_INF), 0.0);
}

TEST(BagCommands, BadArgumentsAndMissingTopicsAreClearErrors) {
  testing::TempDir tmp;
  const BagTestSession original(tmp / "session");
  const std::string bag = tmp / "s.bag";
  const testing::CommandRun compression =
      Vilc({"bag", "export", tmp / "session", bag, "--compression", "zip"});
  EXPECT_EQ(compression.code, 2);
  EXPECT_THAT(compression.err, HasSubstr("unknown bag compression 'zip': use none, lz4 or bz2"));
  const testing::CommandRun no_session = Vilc({"bag", "export", tmp / "none", bag});
  EXPECT_EQ(no_session.code, 2);
  EXPECT_THAT(no_session.err, HasSubstr("is not a vilc session"));
  ASSERT_EQ(Vilc({"bag", "export", tmp / "session", bag}).code, 0);

  const testing::CommandRun topic =
      Vilc({"bag", "import", bag, "--out", tmp / "x", "--image-topic", "/camera/image_raw"});
  EXPECT_EQ(topic.code, 2);
  EXPECT_THAT(topic.err, HasSubstr("no image topic /camera/image_raw; the bag has: "));
  EXPECT_THAT(topic.err, HasSubstr("/vilc/camera/image_raw (sensor_msgs/Image, 12)"));
  EXPECT_FALSE(fs::exists(tmp / "x"));
  const testing::CommandRun tolerance =
      Vilc({"bag", "import", bag, "--out", tmp / "x", "--tolerance", "0"});
  EXPECT_EQ(tolerance.code, 2);
  EXPECT_THAT(tolerance.err, HasSubstr("must be positive"));
}

}  // namespace
}  // namespace vilc
