#include "vilc/drivers/aravis_camera.h"

#include <arv.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/drivers/camera_grab.h"
#include "vilc/drivers/gv_camera_testing.h"
#include "vilc/session/experiment_config.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

// The fake cameras' test pattern (aravis arvfakecamera.c, diagonal ramp):
// Mono8 pixel (x, y) of frame f is ((x + y + f) mod 255) * scale, scale =
// 1 + gain + log10(exposure_us / 10000), clamped to 0..255.
int RampValue(int x, int y, uint64_t frame_id, double scale) {
  const double v = static_cast<double>((x + y + frame_id) % 255) * scale;
  return static_cast<int>(std::clamp(v, 0.0, 255.0));
}

// Pixels of `grey` that differ from the ramp of `frame_id`.
int RampMismatches(const cv::Mat& grey, uint64_t frame_id, double scale) {
  int bad = 0;
  for (int y = 0; y < grey.rows; ++y) {
    for (int x = 0; x < grey.cols; ++x) {
      bad += grey.at<uchar>(y, x) != RampValue(x, y, frame_id, scale) ? 1 : 0;
    }
  }
  return bad;
}

RobotMotion MotionWithTimes(const std::vector<double>& times) {
  RobotMotion motion;
  motion.measured.times = times;
  for (size_t i = 0; i < times.size(); ++i) {
    motion.measured.joints.push_back(JointVector::Zero(6));
  }
  return motion;
}

RunPlan PlanOf(size_t waypoints) {
  return RunPlan{1, std::vector<JointVector>(waypoints, JointVector::Zero(6)), ""};
}

// ------------------------------------------------ matching, clock, settings

TEST(MatchFramesToWaypoints, PairsFramesShiftedByOneOffset) {
  const std::vector<double> waypoints = {0.0, 0.5, 1.25, 2.0};
  const std::vector<double> frames = {10.01, 10.51, 11.26, 12.0};
  StatusOr<std::vector<int>> match = MatchFramesToWaypoints(frames, {1, 2, 3, 4}, waypoints, 0.05);
  ASSERT_TRUE(match.ok()) << match.status().message();
  EXPECT_EQ(*match, (std::vector<int>{0, 1, 2, 3}));
}

TEST(MatchFramesToWaypoints, NamesTheWaypointWithoutAFrame) {
  const std::vector<double> waypoints = {0.0, 0.5, 1.25, 2.0};
  // The frame of waypoint 0 never came: the others still fit one offset.
  StatusOr<std::vector<int>> first =
      MatchFramesToWaypoints({3.5, 4.25, 5.0}, {2, 3, 4}, waypoints, 0.05);
  ASSERT_FALSE(first.ok());
  EXPECT_EQ(first.status().message(), "missing frame at waypoint 0 (3 frames for 4 waypoints)");
  StatusOr<std::vector<int>> middle =
      MatchFramesToWaypoints({3.0, 3.5, 5.0}, {1, 2, 4}, waypoints, 0.05);
  ASSERT_FALSE(middle.ok());
  EXPECT_THAT(middle.status().message(), HasSubstr("missing frame at waypoint 2"));
}

TEST(MatchFramesToWaypoints, NamesTheExtraFrame) {
  const std::vector<double> waypoints = {0.0, 0.5, 1.0};
  StatusOr<std::vector<int>> match =
      MatchFramesToWaypoints({0.0, 0.5, 0.75, 1.0}, {7, 8, 9, 10}, waypoints, 0.05);
  ASSERT_FALSE(match.ok());
  EXPECT_EQ(match.status().message(), "extra frame id 9 at 0.750 s (4 frames for 3 waypoints)");
  EXPECT_THAT(MatchFramesToWaypoints({}, {}, waypoints, 0.05).status().message(),
              HasSubstr("no frame arrived for the 3 waypoints"));
}

TEST(ClockMap, TakesTheSmallestArrivalDelayAsTheOffset) {
  ClockMap clock(125'000'000);  // 8 ns ticks
  EXPECT_EQ(clock.DeviceNs(1'000'000'001), 8'000'000'008);
  clock.Observe(1000, 5'000'000);  // device 8000 ns, 4 992 000 ns delay+offset
  clock.Observe(2000, 4'990'000);  // a faster frame
  clock.Observe(3000, 6'000'000);
  EXPECT_TRUE(clock.valid());
  EXPECT_EQ(clock.HostNs(2000), 4'990'000);
  EXPECT_EQ(clock.HostNs(3000), 4'990'000 + 8000);
}

TEST(AravisSettings, ReadsAndChecksTheDriverSettings) {
  DriverConfig config{"aravis",
                      {{"device", "GV01"},
                       {"trigger", "hardware"},
                       {"exposure_us", "2500"},
                       {"binning", "2"},
                       {"trigger_source", "Line2"}}};
  StatusOr<AravisCameraOptions> o = AravisOptionsFromSettings(config);
  ASSERT_TRUE(o.ok()) << o.status().message();
  EXPECT_EQ(o->device, "GV01");
  EXPECT_EQ(o->trigger, TriggerMode::kHardware);
  EXPECT_EQ(o->trigger_source, "Line2");
  EXPECT_DOUBLE_EQ(*o->exposure_us, 2500.0);
  EXPECT_EQ(o->binning, 2);
  config.settings["trigger"] = "sometimes";
  EXPECT_EQ(AravisOptionsFromSettings(config).status().message(),
            "trigger 'sometimes' is unknown (software | hardware | free)");
  config.settings = {{"device", "GV01"}, {"gian", "2"}};
  EXPECT_EQ(AravisOptionsFromSettings(config).status().message(),
            "the aravis driver has no setting 'gian'");
  config.settings = {{"trigger", "free"}};
  EXPECT_THAT(AravisOptionsFromSettings(config).status().message(), HasSubstr("needs a 'device'"));
}

TEST(AravisSettings, AnExperimentConfigurationNamesTheCamera) {
  StatusOr<ExperimentConfig> config = ParseExperimentConfig(
      "robot: {driver: sim}\ncamera: {driver: aravis, device: GV01, trigger: software}\n", "x.yaml",
      ".");
  ASSERT_TRUE(config.ok()) << config.status().message();
  EXPECT_EQ(config->camera_driver.driver, "aravis");
  EXPECT_EQ(config->camera_driver.settings.at("device"), "GV01");
  StatusOr<ExperimentConfig> back =
      ParseExperimentConfig(FormatExperimentConfig(*config), "y.yaml", ".");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->camera_driver, config->camera_driver);
}

// A uniform colour sampled on the PFNC mosaic `pattern` demosaics to the
// colour's luma, 0.299 R + 0.587 G + 0.114 B (ITU-R BT.601).
TEST(BayerToGrey, FollowsThePfncPatternNames) {
  const double r = 200.0;
  const double g = 100.0;
  const double b = 20.0;
  const double luma = 0.299 * r + 0.587 * g + 0.114 * b;
  // The 2x2 tiles of PFNC BayerRG8, GR8, GB8, BG8: rows 0 and 1.
  const std::vector<std::pair<std::string, std::string>> tiles = {
      {"RG", "GB"}, {"GR", "BG"}, {"GB", "RG"}, {"BG", "GR"}};
  for (const auto& [pattern, second_row] : tiles) {
    cv::Mat mosaic(16, 16, CV_8UC1);
    for (int y = 0; y < 16; ++y) {
      for (int x = 0; x < 16; ++x) {
        const char colour = (y % 2 == 0 ? pattern : second_row)[static_cast<size_t>(x % 2)];
        mosaic.at<uchar>(y, x) = static_cast<uchar>(colour == 'R' ? r : colour == 'G' ? g : b);
      }
    }
    const cv::Mat grey = BayerToGrey(mosaic, pattern);
    EXPECT_NEAR(grey.at<uchar>(8, 8), luma, 1.0) << pattern;
  }
}

// Hand-packed samples: pixels 0xABC and 0x123 (12 bits), 0x3FF 0x001 0x2AA
// 0x155 (10 bits), whose 8-bit grey is their top 8 bits.
TEST(PackedMono, UnpacksTheGigEVisionAndPfncLayoutsToTheirTopBits) {
  const auto grey = [](const std::vector<uint8_t>& bytes, int width, uint32_t format) {
    StatusOr<cv::Mat> g = PackedMonoToGrey(bytes.data(), bytes.size(), width, 1, format);
    EXPECT_TRUE(g.ok()) << g.status().message();
    return g.ok() ? std::vector<uint8_t>(g->begin<uint8_t>(), g->end<uint8_t>())
                  : std::vector<uint8_t>();
  };
  // Mono12Packed: high byte of p0, the two low nibbles (p0's low), high byte of p1.
  EXPECT_EQ(grey({0xAB, 0x3C, 0x12}, 2, kMono12Packed), (std::vector<uint8_t>{0xAB, 0x12}));
  // Mono12p: the bit stream 0xABC, 0x123 from the lowest bit of byte 0.
  EXPECT_EQ(grey({0xBC, 0x3A, 0x12}, 2, kMono12p), (std::vector<uint8_t>{0xAB, 0x12}));
  // Mono10Packed: p0 = 0x3FF, p1 = 0x001 (low bits 11 and 01 in byte 1).
  EXPECT_EQ(grey({0xFF, 0x13, 0x00}, 2, kMono10Packed), (std::vector<uint8_t>{0xFF, 0x00}));
  // Mono10p: four pixels in five bytes.
  EXPECT_EQ(grey({0xFF, 0x07, 0xA0, 0x6A, 0x55}, 4, kMono10p),
            (std::vector<uint8_t>{0xFF, 0x00, 0xAA, 0x55}));
  // An odd pixel count: the last pair is half used, its three bytes are there.
  EXPECT_EQ(grey({0xAB, 0x3C, 0x12, 0x77, 0x00, 0x00}, 3, kMono12Packed),
            (std::vector<uint8_t>{0xAB, 0x12, 0x77}));
}

TEST(AravisCameraOptions, ValidateNamesTheBadValue) {
  AravisCameraOptions o;
  o.device = "cam";
  EXPECT_TRUE(o.Validate().ok());
  AravisCameraOptions bad = o;
  bad.frame_timeout_s = 0.0;
  EXPECT_THAT(bad.Validate().message(), HasSubstr("timeout_s must be positive"));
  bad = o;
  bad.buffers = 0;
  EXPECT_THAT(bad.Validate().message(), HasSubstr("buffers must be at least 1"));
  bad = o;
  bad.exposure_us = -5.0;
  EXPECT_THAT(bad.Validate().message(), HasSubstr("exposure_us must be positive"));
  bad = o;
  bad.offset_x = -2;
  EXPECT_FALSE(bad.Validate().ok());
  bad = o;
  bad.device.clear();
  EXPECT_THAT(AravisCamera::Open(bad).status().message(), HasSubstr("needs a 'device'"));
}

TEST(PackedMono, ShortBuffersAndOtherFormatsAreErrors) {
  const std::vector<uint8_t> bytes = {0xAB, 0x3C};
  StatusOr<cv::Mat> short_buffer = PackedMonoToGrey(bytes.data(), bytes.size(), 2, 1, kMono12p);
  ASSERT_FALSE(short_buffer.ok());
  EXPECT_THAT(short_buffer.status().message(), HasSubstr("2 bytes for 2x1 pixels"));
  EXPECT_FALSE(PackedMonoToGrey(bytes.data(), bytes.size(), 1, 1, 0x01080001).ok());  // Mono8
  EXPECT_TRUE(IsPackedMono(kMono10p));
  EXPECT_FALSE(IsPackedMono(0x01100005));  // Mono12, unpacked
}

// ------------------------------------------------ aravis' in-process Fake camera

AravisCameraOptions FakeOptions() {
  AravisCameraOptions o;
  o.device = "Fake_1";
  o.fake = true;
  o.trigger = TriggerMode::kFree;
  o.frame_rate = 100.0;
  return o;
}

TEST(AravisFake, ListsTheInProcessCamera) {
  const std::vector<CameraDeviceInfo> cameras = ListCameras(true);
  const auto fake = std::find_if(cameras.begin(), cameras.end(),
                                 [](const CameraDeviceInfo& c) { return c.id == "Fake_1"; });
  ASSERT_NE(fake, cameras.end());
  EXPECT_EQ(fake->vendor, "Aravis");
  EXPECT_EQ(fake->interface, "Fake");
}

TEST(AravisFake, GrabsTheRampPatternInTheConfiguredRegion) {
  AravisCameraOptions o = FakeOptions();
  o.width = 320;
  o.height = 240;
  o.exposure_us = 20000.0;  // scale = 1 + log10(2)
  StatusOr<std::unique_ptr<AravisCamera>> camera = AravisCamera::Open(o);
  ASSERT_TRUE(camera.ok()) << camera.status().message();
  ASSERT_TRUE((*camera)->Start().ok());
  uint64_t last_id = 0;
  for (int i = 0; i < 3; ++i) {
    StatusOr<CameraFrame> frame = (*camera)->NextFrame(2.0);
    ASSERT_TRUE(frame.ok() && frame->ok()) << (frame.ok() ? frame->status : "");
    EXPECT_EQ(frame->grey.cols, 320);
    EXPECT_EQ(frame->grey.rows, 240);
    EXPECT_EQ(RampMismatches(frame->grey, frame->frame_id, 1.0 + std::log10(2.0)), 0);
    EXPECT_GT(frame->frame_id, last_id);
    last_id = frame->frame_id;
  }
  EXPECT_EQ((*camera)->stats().completed, 3);
}

// An RGB8 frame of the in-process Fake camera through aravis directly (vilc
// refuses RGB8): the colours the Bayer mosaic samples.
cv::Mat FakeRgbFrame(uint64_t* frame_id) {
  arv_enable_interface("Fake");
  ArvCamera* camera = arv_camera_new("Fake_1", nullptr);
  arv_camera_set_pixel_format_from_string(camera, "RGB8", nullptr);
  ArvStream* stream = arv_camera_create_stream(camera, nullptr, nullptr, nullptr);
  arv_stream_push_buffer(stream, arv_buffer_new_allocate(arv_camera_get_payload(camera, nullptr)));
  arv_camera_start_acquisition(camera, nullptr);
  ArvBuffer* buffer = arv_stream_timeout_pop_buffer(stream, 2'000'000);
  cv::Mat rgb;
  if (buffer != nullptr && arv_buffer_get_status(buffer) == ARV_BUFFER_STATUS_SUCCESS) {
    size_t size = 0;
    const void* data = arv_buffer_get_image_data(buffer, &size);
    rgb = cv::Mat(arv_buffer_get_image_height(buffer), arv_buffer_get_image_width(buffer), CV_8UC3,
                  const_cast<void*>(data))  // NOLINT(cppcoreguidelines-pro-type-const-cast)
              .clone();
    *frame_id = arv_buffer_get_frame_id(buffer);
  }
  arv_camera_stop_acquisition(camera, nullptr);
  if (buffer != nullptr) {
    g_object_unref(buffer);
  }
  g_object_unref(stream);
  g_object_unref(camera);
  return rgb;
}

TEST(AravisFake, DemosaicsBayerToTheGreyOfTheColour) {
  uint64_t rgb_id = 0;
  const cv::Mat rgb = FakeRgbFrame(&rgb_id);
  ASSERT_FALSE(rgb.empty());
  cv::Mat reference;
  // aravis' fake camera lays its "RG" mosaic out with blue at the first
  // pixel (arvfakecamera.c), red and blue swapped against PFNC BayerRG8 (red
  // first), which vilc follows: its grey is that of the colours swapped.
  cv::cvtColor(rgb, reference, cv::COLOR_BGR2GRAY);
  AravisCameraOptions o = FakeOptions();
  o.pixel_format = "BayerRG8";
  StatusOr<std::unique_ptr<AravisCamera>> camera = AravisCamera::Open(o);
  ASSERT_TRUE(camera.ok()) << camera.status().message();
  ASSERT_TRUE((*camera)->Start().ok());
  StatusOr<CameraFrame> frame = (*camera)->NextFrame(2.0);
  ASSERT_TRUE(frame.ok() && frame->ok());
  // The colour of (x, y) in frame f is that of (x + f - f_rgb, y) in the RGB
  // frame: compare along rows, away from the ramp's wrap (a jump the
  // demosaicing blurs) and the borders.
  const int shift = static_cast<int>((frame->frame_id - rgb_id) % 255);
  std::vector<double> errors;
  for (int y = 8; y < 200; y += 3) {
    for (int x = 8; x + shift < 500; x += 3) {
      const int index = RampValue(x, y, frame->frame_id, 1.0);
      if (index > 4 && index < 250) {
        errors.push_back(std::abs(frame->grey.at<uchar>(y, x) - reference.at<uchar>(y, x + shift)));
      }
    }
  }
  ASSERT_GT(errors.size(), 1000U);
  std::sort(errors.begin(), errors.end());
  // Bilinear demosaicing of a smooth ramp: a few grey levels at most (red and
  // blue swapped, a wrong Bayer code, is off by up to 0.185 * 255 = 47).
  constexpr double kGreyTolerance = 6.0;
  EXPECT_LE(errors[errors.size() * 95 / 100], kGreyTolerance);
}

TEST(AravisFake, WrongPixelFormatAndSizeAreErrorsNamingThem) {
  AravisCameraOptions o = FakeOptions();
  o.pixel_format = "Mono12";
  EXPECT_THAT(AravisCamera::Open(o).status().message(),
              HasSubstr("camera Fake_1: pixel format Mono12:"));
  AravisCameraDriver driver(FakeOptions(), 640, 480);
  EXPECT_EQ(driver.State().health, DriverHealth::kDisconnected);
  const Status armed = driver.Arm(PlanOf(2));
  EXPECT_EQ(armed.message(),
            "camera Fake_1 delivers 512x512 pixels but the camera file says 640x480 (set "
            "width/height, binning or offsets, or calibrate at the camera's size)");
  EXPECT_EQ(driver.State().health, DriverHealth::kFault);
  AravisCameraOptions absent = FakeOptions();
  absent.device = "NOPE-42";
  EXPECT_THAT(AravisCamera::Open(absent).status().message(),
              HasSubstr("camera 'NOPE-42' not found; cameras found: "));
}

TEST(AravisFake, FreeRunDriverGivesOneImagePerWaypoint) {
  AravisCameraDriver driver(FakeOptions(), 512, 512);
  ASSERT_TRUE(driver.Arm(PlanOf(3)).ok());
  EXPECT_TRUE(driver.State().ready());
  StatusOr<std::optional<std::vector<cv::Mat>>> images =
      driver.Collect(PlanOf(3), MotionWithTimes({0.0, 0.1, 0.2}));
  ASSERT_TRUE(images.ok()) << images.status().message();
  ASSERT_TRUE(images->has_value());
  ASSERT_EQ((*images)->size(), 3U);
  EXPECT_EQ((**images)[0].type(), CV_8UC1);
  EXPECT_EQ((**images)[2].cols, 512);
}

// ------------------------------------------------ the GigE Vision simulator on loopback

// arv-fake-gv-camera-0.8 -i 127.0.0.1, taking turns on its UDP port with
// the other tests that run a simulator (drivers/gv_camera_testing.h).
using testing::kGvAddress;

class FakeGvCamera : public ::testing::Test {
 protected:
  void TearDown() override { StopCamera(); }

  // Starts the simulator with `extra` arguments and waits until it answers.
  void StartCamera(const std::vector<std::string>& extra = {}) {
    if (!lock_) {  // kept over a restart (KillCamera, StartCamera)
      lock_ = std::make_unique<testing::GvCameraLock>();
    }
    ASSERT_TRUE(lock_->held());
    std::vector<std::string> args = {"arv-fake-gv-camera-0.8", "-i", kGvAddress, "-s", serial_};
    args.insert(args.end(), extra.begin(), extra.end());
    // Built before fork: the child of a threaded process only execs.
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (std::string& a : args) {
      argv.push_back(a.data());
    }
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      const int devnull = open("/dev/null", O_WRONLY);
      dup2(devnull, STDOUT_FILENO);
      dup2(devnull, STDERR_FILENO);
      execvp(argv[0], argv.data());
      _exit(127);
    }
    ASSERT_GT(pid_, 0);
    ASSERT_TRUE(testing::WaitForGvCamera(kGvAddress, 5.0))
        << "arv-fake-gv-camera-0.8 did not answer on " << kGvAddress;
  }

  void KillCamera() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }

  void StopCamera() {
    KillCamera();
    lock_.reset();
  }

  AravisCameraOptions Options(TriggerMode trigger) const {
    AravisCameraOptions o;
    o.device = kGvAddress;
    o.trigger = trigger;
    o.frame_rate = 200.0;
    o.frame_timeout_s = 1.0;
    return o;
  }

  std::string serial_ = "VILC01";
  pid_t pid_ = -1;
  std::unique_ptr<testing::GvCameraLock> lock_;
};

TEST_F(FakeGvCamera, IsDiscoveredAndOpenedBySerial) {
  StartCamera();
  const std::vector<CameraDeviceInfo> cameras = ListCameras();
  const auto it = std::find_if(cameras.begin(), cameras.end(),
                               [](const CameraDeviceInfo& c) { return c.serial == "VILC01"; });
  ASSERT_NE(it, cameras.end());
  EXPECT_EQ(it->id, "Aravis-Fake-VILC01");
  EXPECT_EQ(it->address, kGvAddress);
  EXPECT_EQ(it->interface, "GigEVision");
  AravisCameraOptions o = Options(TriggerMode::kSoftware);
  o.device = "VILC01";
  o.width = 640;
  o.height = 480;
  o.binning = 1;
  StatusOr<std::unique_ptr<AravisCamera>> camera = AravisCamera::Open(o);
  ASSERT_TRUE(camera.ok()) << camera.status().message();
  EXPECT_EQ((*camera)->info().model, "Fake");
  EXPECT_EQ((*camera)->width(), 640);
  EXPECT_EQ((*camera)->pixel_format(), "Mono8");
  EXPECT_GT((*camera)->packet_size(), 0);
}

TEST_F(FakeGvCamera, SoftwareTriggerGivesOneRampFramePerTrigger) {
  StartCamera();
  AravisCameraOptions o = Options(TriggerMode::kSoftware);
  o.gain = 1.0;  // scale 2
  StatusOr<std::unique_ptr<AravisCamera>> camera = AravisCamera::Open(o);
  ASSERT_TRUE(camera.ok()) << camera.status().message();
  ASSERT_TRUE((*camera)->Start().ok());
  int64_t last_host = 0;
  for (int i = 0; i < 4; ++i) {
    const int64_t triggered = AravisCamera::HostNowNs();
    ASSERT_TRUE((*camera)->Trigger().ok());
    StatusOr<CameraFrame> frame = (*camera)->NextFrame(2.0);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    ASSERT_TRUE(frame->ok()) << frame->status;
    EXPECT_EQ(frame->grey.size(), cv::Size(512, 512));
    EXPECT_EQ(RampMismatches(frame->grey, frame->frame_id, 2.0), 0);
    // The simulator stamps with the host's clock: the mapped time lies
    // between the trigger and now.
    EXPECT_GE(frame->host_ns, triggered - 1'000'000);
    EXPECT_LE(frame->host_ns, AravisCamera::HostNowNs());
    EXPECT_GT(frame->host_ns, last_host);
    last_host = frame->host_ns;
  }
  const CameraStats stats = (*camera)->stats();
  EXPECT_EQ(stats.completed, 4);
  EXPECT_EQ(stats.dropped, 0);
  EXPECT_EQ(stats.incomplete, 0);
}

TEST_F(FakeGvCamera, FreeRunGrabWritesEveryFrameWithIncreasingTimestamps) {
  StartCamera();
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "vilc_free_grab";
  std::filesystem::remove_all(dir);
  StatusOr<GrabReport> report = GrabFrames(Options(TriggerMode::kFree), 10, dir.string());
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->error, "");
  EXPECT_EQ(report->written, 10);
  EXPECT_EQ(report->stats.dropped, 0);
  for (size_t i = 1; i < report->frames.size(); ++i) {
    EXPECT_GT(report->frames[i].device_ns, report->frames[i - 1].device_ns);
    EXPECT_EQ(report->frames[i].frame_id % 65535, report->frames[i - 1].frame_id % 65535 + 1);
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "0009.png"));
  EXPECT_GT(report->fps, 50.0);
}

TEST_F(FakeGvCamera, SoftwareDriverTakesOneImagePerWaypoint) {
  StartCamera();
  AravisCameraDriver driver(Options(TriggerMode::kSoftware), 512, 512);
  ASSERT_TRUE(driver.Arm(PlanOf(3)).ok());
  StatusOr<std::optional<std::vector<cv::Mat>>> images =
      driver.Collect(PlanOf(3), MotionWithTimes({0.0, 0.05, 0.1}));
  ASSERT_TRUE(images.ok()) << images.status().message();
  ASSERT_EQ((*images)->size(), 3U);
  EXPECT_EQ((**images)[1].size(), cv::Size(512, 512));
}

// The controller output of the hardware trigger, played by software
// triggers at the waypoint times (the simulator has no input line).
void PulseAt(AravisCamera* camera, const std::vector<double>& times) {
  const auto start = std::chrono::steady_clock::now();
  for (double t : times) {
    std::this_thread::sleep_until(start + std::chrono::duration<double>(t));
    ASSERT_TRUE(camera->Trigger().ok());
  }
}

TEST_F(FakeGvCamera, HardwareTriggerMatchesFramesAndReportsAMissingOne) {
  StartCamera();
  AravisCameraOptions o = Options(TriggerMode::kHardware);
  o.trigger_source = "Software";
  // The simulator looks at its trigger 25 times a second: a frame comes up
  // to 40 ms after its pulse (more on a loaded host).
  o.match_tolerance_s = 0.1;
  AravisCameraDriver driver(o, 512, 512);
  const std::vector<double> times = {0.0, 0.3, 0.6, 0.9};
  ASSERT_TRUE(driver.Arm(PlanOf(4)).ok());
  PulseAt(driver.camera(), times);
  StatusOr<std::optional<std::vector<cv::Mat>>> images =
      driver.Collect(PlanOf(4), MotionWithTimes(times));
  ASSERT_TRUE(images.ok()) << images.status().message();
  EXPECT_EQ((*images)->size(), 4U);
  // The pulse of waypoint 2 never reached the camera.
  ASSERT_TRUE(driver.Arm(PlanOf(4)).ok());
  PulseAt(driver.camera(), {0.0, 0.3, 0.9});
  StatusOr<std::optional<std::vector<cv::Mat>>> missing =
      driver.Collect(PlanOf(4), MotionWithTimes(times));
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.status().message(),
              HasSubstr("run 1: missing frame at waypoint 2 (3 frames for 4 waypoints)"));
}

TEST_F(FakeGvCamera, LostPacketsAreResentOrCountedNeverWritten) {
  // 2 % of the GVSP packets lost. The simulator does not resend packets, so
  // a frame of n packets comes whole with probability 0.98^n: 64 x 64 px are
  // 3 data packets + leader and trailer (89 %), retried up to 3 times.
  StartCamera({"-r", "20"});
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "vilc_lossy_grab";
  std::filesystem::remove_all(dir);
  AravisCameraOptions o = Options(TriggerMode::kSoftware);
  o.width = 64;
  o.height = 64;
  StatusOr<GrabReport> report = GrabFrames(o, 10, dir.string());
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->written, 10);
  // Every retry follows a bad buffer; a bad buffer may also come late (after
  // the frame's retry has been answered) and then needs none.
  EXPECT_LE(report->retried, report->stats.incomplete);
  for (const GrabbedFrame& f : report->frames) {
    EXPECT_EQ(f.file.empty(), f.status != "ok") << f.status;
    if (!f.file.empty()) {
      const cv::Mat grey = cv::imread(f.file, cv::IMREAD_UNCHANGED);
      EXPECT_EQ(RampMismatches(grey, f.frame_id, 1.0), 0) << f.file;
    }
  }
}

TEST_F(FakeGvCamera, ACameraKilledMidRunFailsTheRunNamingIt) {
  StartCamera();
  AravisCameraDriver driver(Options(TriggerMode::kSoftware), 512, 512);
  ASSERT_TRUE(driver.Arm(PlanOf(3)).ok());
  KillCamera();
  StatusOr<std::optional<std::vector<cv::Mat>>> images =
      driver.Collect(PlanOf(3), MotionWithTimes({0.0, 0.05, 0.1}));
  ASSERT_FALSE(images.ok());
  EXPECT_THAT(images.status().message(), HasSubstr("run 1: camera 127.0.0.1: software trigger"));
  EXPECT_EQ(driver.State().health, DriverHealth::kFault);
  // Resumable: once the camera is back, the run is executed again. The
  // simulator is restarted without giving up the lock, so no other test's
  // simulator comes in between. On a loaded machine the first frames of a
  // restarted simulator can be lost, so the run is tried twice, as a second
  // `vilc resume` would.
  KillCamera();
  StartCamera();
  Status last = Status::Ok();
  for (int attempt = 0; attempt < 2; ++attempt) {
    ASSERT_TRUE(driver.Arm(PlanOf(3)).ok());
    StatusOr<std::optional<std::vector<cv::Mat>>> again =
        driver.Collect(PlanOf(3), MotionWithTimes({0.0, 0.05, 0.1}));
    last = again.status();
    if (again.ok()) {
      break;
    }
  }
  EXPECT_TRUE(last.ok()) << last.message();
}

TEST_F(FakeGvCamera, ASecondControllerIsRefusedAsBusy) {
  StartCamera();
  StatusOr<std::unique_ptr<AravisCamera>> first = AravisCamera::Open(Options(TriggerMode::kFree));
  ASSERT_TRUE(first.ok()) << first.status().message();
  StatusOr<std::unique_ptr<AravisCamera>> second = AravisCamera::Open(Options(TriggerMode::kFree));
  ASSERT_FALSE(second.ok());
  EXPECT_THAT(second.status().message(),
              HasSubstr("camera 127.0.0.1 is busy: another program controls it"));
}

}  // namespace
}  // namespace vilc
