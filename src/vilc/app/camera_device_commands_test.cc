// `vilc camera list | grab` against aravis' GigE Vision camera simulator on
// loopback, run in this process and showing a known image
// (drivers/gv_camera_testing.h).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/app/camera_device_commands.h"
#include "vilc/app/cli_testing.h"
#include "vilc/drivers/gv_camera_testing.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::Vilc;

// A 640x480 image no frame of the simulator's own ramp looks like.
cv::Mat TestImage() {
  cv::Mat image(480, 640, CV_8UC1);
  cv::RNG rng(11);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

class CameraDeviceCommands : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(gv_.running());
    gv_.Show(image_);
  }

  testing::SimulatedGvCamera gv_{"VILCCLI"};
  cv::Mat image_ = TestImage();
};

TEST_F(CameraDeviceCommands, ListFindsTheCameraOnLoopback) {
  const testing::CommandRun run = Vilc({"camera", "list", "--json"});
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json cameras = nlohmann::json::parse(run.out)["cameras"];
  const auto it = std::find_if(cameras.begin(), cameras.end(),
                               [](const nlohmann::json& c) { return c["serial"] == "VILCCLI"; });
  ASSERT_NE(it, cameras.end()) << run.out;
  EXPECT_EQ((*it)["address"], testing::kGvAddress);
  EXPECT_EQ((*it)["interface"], "GigEVision");
  EXPECT_EQ((*it)["id"], "Aravis-Fake-VILCCLI");
}

TEST_F(CameraDeviceCommands, GrabWritesTheFramesTheCameraSent) {
  testing::TempDir tmp;
  const std::string out = tmp / "frames";
  const testing::CommandRun run =
      Vilc({"camera", "grab", "--device", "VILCCLI", "--frames", "5", "--out", out, "--width",
            "640", "--height", "480", "--trigger", "software", "--json"});
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json report = nlohmann::json::parse(run.out);
  EXPECT_EQ(report["written"], 5);
  EXPECT_EQ(report["dropped"], 0);
  EXPECT_EQ(report["incomplete"], 0);
  EXPECT_EQ(report["pixel_format"], "Mono8");
  ASSERT_EQ(report["frames"].size(), 5U);
  int64_t last_device_ns = 0;
  for (const nlohmann::json& frame : report["frames"]) {
    EXPECT_EQ(frame["status"], "ok");
    EXPECT_GT(frame["device_timestamp_ns"].get<int64_t>(), last_device_ns);
    last_device_ns = frame["device_timestamp_ns"].get<int64_t>();
    const cv::Mat grabbed = cv::imread(frame["file"].get<std::string>(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(grabbed.size(), image_.size()) << frame.dump();
    EXPECT_EQ(cv::norm(grabbed, image_, cv::NORM_INF), 0.0) << frame.dump();
  }
  EXPECT_GE(gv_.frames_filled(), 5);
}

TEST_F(CameraDeviceCommands, GrabFromAnAbsentCameraFailsAndWritesNothing) {
  testing::TempDir tmp;
  const std::string out = tmp / "frames";
  const testing::CommandRun run =
      Vilc({"camera", "grab", "--device", "NOSUCHCAM", "--frames", "2", "--out", out});
  EXPECT_NE(run.code, 0);
  EXPECT_THAT(run.err, HasSubstr("NOSUCHCAM"));
  EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));
}

TEST_F(CameraDeviceCommands, GrabRefusesABadTriggerMode) {
  testing::TempDir tmp;
  const testing::CommandRun run = Vilc({"camera", "grab", "--device", "VILCCLI", "--frames", "1",
                                        "--out", tmp / "f", "--trigger", "sometimes"});
  EXPECT_NE(run.code, 0);
  EXPECT_THAT(run.err, HasSubstr("sometimes"));
}

// JSON has no NaN: a grab whose figures are not numbers is an error naming
// the figure, never null.
TEST(CameraGrabJson, ANonFiniteFigureIsAnErrorNamingIt) {
  GrabReport report;
  report.trigger = "software";
  report.frames = {{.file = "0000.png",
                    .frame_id = 1,
                    .device_ns = 10,
                    .host_ns = 20,
                    .status = "ok",
                    .trigger_latency_s = 2e-3}};
  report.fps = 25.0;
  const StatusOr<std::string> good = GrabReportJson(report);
  ASSERT_TRUE(good.ok()) << good.status().ToString();
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(*good)["frames"][0]["trigger_latency_ms"].get<double>(),
                   2.0);
  report.frames[0].trigger_latency_s = std::nan("");
  const StatusOr<std::string> bad = GrabReportJson(report);
  EXPECT_EQ(bad.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(bad.status().message(),
            "the grab report: frames[0].trigger_latency_ms is not a finite number: the result is "
            "not usable");
}

}  // namespace
}  // namespace vilc
