// Sessions to and from ROS 1 bags: the export read back by Debian's Python
// rosbag (an implementation independent of rosbag_storage), the import of
// an exported bag against the session it came from, and bad bags.

#include "vilc/drivers/ros_bag.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/drivers/ros_bag_import.h"
#include "vilc/drivers/ros_bag_io.h"
#include "vilc/drivers/ros_bag_testing.h"
#include "vilc/robot/rig.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using testing::BagTestSession;
using ::testing::HasSubstr;
using testing::RunPython;

TEST(BagRunBases, RunsFollowEachOtherWithTheGap) {
  const std::vector<int64_t> bases = BagRunBases({2.5, 1.0, 3.0});
  ASSERT_EQ(bases.size(), 3U);
  EXPECT_EQ(bases[0], kBagEpochNs);
  EXPECT_EQ(bases[1], kBagEpochNs + 2'500'000'000 + kBagRunGapNs);
  EXPECT_EQ(bases[2], bases[1] + 1'000'000'000 + kBagRunGapNs);
}

TEST(BagExport, PythonRosbagReadsEveryTopicStampAndPixel) {
  testing::TempDir tmp;
  const BagTestSession session(tmp / "session");
  const std::string bag = tmp / "out.bag";
  StatusOr<BagExportSummary> summary = ExportSessionBag(session.session(), bag);
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->runs, BagTestSession::kRuns);
  const int images = BagTestSession::kRuns * BagTestSession::kWaypoints;
  EXPECT_EQ(summary->images, images);
  // Run 2's waypoint 1 failed.
  EXPECT_EQ(summary->failed_deviations, 1);
  EXPECT_EQ(summary->deviations, 2 * BagTestSession::kWaypoints - 1);

  const nlohmann::json dump = RunPython(bag, tmp / "py");
  const nlohmann::json& topics = dump["topics"];
  const auto count = [&](const char* topic) { return topics[topic]["count"].get<int>(); };
  EXPECT_EQ(topics[kBagImageTopic]["type"], "sensor_msgs/Image");
  EXPECT_EQ(count(kBagImageTopic), images);
  EXPECT_EQ(count(kBagCameraInfoTopic), images);
  EXPECT_EQ(count(kBagJointTopic), images);
  EXPECT_EQ(count(kBagTruePoseTopic), images);
  EXPECT_EQ(count(kBagTfTopic), images + summary->deviations);
  EXPECT_EQ(count(kBagDeviationTopic), summary->deviations);
  EXPECT_EQ(count(kBagCommandedTopic), BagTestSession::kRuns);
  EXPECT_EQ(count(kBagRunAteTopic), BagTestSession::kRuns - 1);
  EXPECT_EQ(count(kBagRigTopic), 1);
  EXPECT_EQ(count(kBagConfigTopic), 1);

  // Stamps: base(r) + the recorded waypoint time, to the nanosecond.
  std::vector<double> last_times;
  for (int run = 0; run < BagTestSession::kRuns; ++run) {
    last_times.push_back(session.Times(run).back());
  }
  const std::vector<int64_t> bases = BagRunBases(last_times);
  std::vector<int64_t> expected;
  for (int run = 0; run < BagTestSession::kRuns; ++run) {
    for (double t : session.Times(run)) {
      expected.push_back(bases[static_cast<size_t>(run)] + std::llround(t * 1e9));
    }
  }
  EXPECT_EQ(dump["image_stamps"].get<std::vector<int64_t>>(), expected);
  EXPECT_EQ(dump["joint_stamps"].get<std::vector<int64_t>>(), expected);
  EXPECT_EQ(dump["trajectory_stamps"].get<std::vector<int64_t>>(),
            std::vector<int64_t>(bases.begin(), bases.end()));

  // Image 1 of run 1 (message 5 + 1), pixel for pixel against its PNG.
  const cv::Mat png =
      cv::imread(session.session().RunDir(1) + "/images/0001.png", cv::IMREAD_UNCHANGED);
  const nlohmann::json& image = dump["image"];
  EXPECT_EQ(image["encoding"], "mono8");
  ASSERT_EQ(image["width"].get<int>(), png.cols);
  ASSERT_EQ(image["height"].get<int>(), png.rows);
  StatusOr<std::string> raw = ReadTextFile(tmp / "py/image.raw");
  ASSERT_TRUE(raw.ok());
  ASSERT_EQ(raw->size(), png.total());
  EXPECT_EQ(std::memcmp(raw->data(), png.data, png.total()), 0);
  // The camera_info of the session's camera.
  const nlohmann::json& info = dump["camera_info"];
  EXPECT_EQ(info["distortion_model"], "plumb_bob");
  EXPECT_NEAR(info["K"][0].get<double>(), 136.36, 1e-12);
  EXPECT_NEAR(info["K"][5].get<double>(), 67.5, 1e-12);
  EXPECT_EQ(info["width"].get<int>(), 256);
  // The joint names are the rig's, the joints the recorded ones.
  EXPECT_EQ(dump["joint_names"].get<std::vector<std::string>>(), session.JointNames());
  EXPECT_EQ(dump["joint_positions"].get<std::vector<double>>(), session.RecordedJoint(1, 1));
  EXPECT_THAT(dump["run_ate"].get<std::string>(), HasSubstr("\"run\":1"));
  EXPECT_EQ(dump["rosbag_info_rc"].get<int>(), 0);
  // The mode of any new file, and no temporary file left.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  EXPECT_EQ(static_cast<mode_t>(fs::status(bag).permissions()), 0666 & ~mask);
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 4)
      << "session, inputs_src, out.bag, py";
}

TEST(BagExport, AFailedExportLeavesNoBag) {
  testing::TempDir tmp;
  const BagTestSession session(tmp / "session");
  const std::string bag = tmp / "no_such_dir/out.bag";
  StatusOr<BagExportSummary> summary = ExportSessionBag(session.session(), bag);
  ASSERT_FALSE(summary.ok());
  EXPECT_THAT(summary.status().message(), HasSubstr("no_such_dir"));
  EXPECT_FALSE(fs::exists(bag));
}

// The imported session holds what the exported one recorded: joints (bit
// for bit), times (to the nanosecond of the bag's stamps), images (pixel for
// pixel) and the true poses; its camera, rig and task are the session's.
TEST(BagImport, AnExportedBagImportsToTheSessionItCameFrom) {
  testing::TempDir tmp;
  const BagTestSession original(tmp / "session");
  const std::string bag = tmp / "out.bag";
  ASSERT_TRUE(ExportSessionBag(original.session(), bag).ok());
  const std::string out = tmp / "imported";
  StatusOr<BagImportSummary> summary = ImportBagSession(bag, {}, out);
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->runs, BagTestSession::kRuns);
  EXPECT_EQ(summary->waypoints, BagTestSession::kWaypoints);
  EXPECT_TRUE(summary->warnings.empty()) << summary->warnings.front();
  StatusOr<Session> imported = Session::Open(out, SessionAccess::kRead);
  ASSERT_TRUE(imported.ok()) << imported.status().ToString();
  EXPECT_EQ(imported->config().robot.driver, "files");
  EXPECT_EQ(imported->config().camera_driver.driver, "files");
  EXPECT_EQ(imported->config().copied_from.camera, bag + ":camera.yaml");
  EXPECT_EQ(imported->config().copied_from.rig, bag + ":rig.yaml");
  StatusOr<JointTable> task = ReadJointTable(out + "/inputs/trajectory.csv");
  ASSERT_TRUE(task.ok());
  EXPECT_EQ(task->joints, BagTestSession::Command(0));
  // The rig reads back to the session's, bit for bit.
  StatusOr<Rig> rig = LoadRig(out + "/inputs/rig.yaml");
  StatusOr<Rig> original_rig = LoadRig(testing::kConfigs + "/rigs/irb120_photonfocus.yaml");
  ASSERT_TRUE(rig.ok() && original_rig.ok());
  EXPECT_EQ(rig->flange_from_camera.matrix(), original_rig->flange_from_camera.matrix());
  EXPECT_EQ(rig->robot.name(), original_rig->robot.name());
  StatusOr<CameraInfo> camera = ReadCameraInfo(out + "/inputs/camera.yaml");
  ASSERT_TRUE(camera.ok());
  EXPECT_EQ(camera->camera.fx, 136.36);
  EXPECT_EQ(camera->camera.cy, 67.5);
  for (int run = 0; run < BagTestSession::kRuns; ++run) {
    StatusOr<RunRecord> a = original.session().ReadRecord(run, BagTestSession::kWaypoints, 6);
    StatusOr<RunRecord> b = imported->ReadRecord(run, BagTestSession::kWaypoints, 6);
    ASSERT_TRUE(a.ok() && b.ok()) << b.status().ToString();
    EXPECT_EQ(b->joints.joints, a->joints.joints) << "run " << run;
    ASSERT_EQ(b->true_camera_poses.size(), a->true_camera_poses.size());
    for (size_t k = 0; k < a->images.size(); ++k) {
      EXPECT_NEAR(b->joints.times[k], a->joints.times[k], 1e-9);
      EXPECT_EQ(cv::norm(a->images[k], b->images[k], cv::NORM_INF), 0.0) << run << " " << k;
      EXPECT_TRUE(b->true_camera_poses[k].pose.isApprox(a->true_camera_poses[k].pose, 1e-12));
    }
  }
  // An existing session directory is refused.
  StatusOr<BagImportSummary> again = ImportBagSession(bag, {}, out);
  ASSERT_FALSE(again.ok());
  EXPECT_THAT(again.status().message(), HasSubstr("exists and is not an empty directory"));
}

// ---- a bag as a real cell records it ----

namespace io = rosbag_io;

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kJointPeriod = 10 * kMs;  // 100 Hz
constexpr int64_t kImagePeriod = 50 * kMs;  // 20 Hz
constexpr int64_t kRest = 400 * kMs;        // at each waypoint
constexpr int64_t kMove = 1000 * kMs;       // between waypoints
constexpr int64_t kPause = 3000 * kMs;      // between runs (> kDefaultRunGapS)

// A continuous joint stream through the task's waypoints, twice, resting at
// each and pausing between the runs, with images of 20 Hz throughout: image
// i is 16x12, its left half i / 256 and its right half i % 256 (grey,
// and the same in every channel of a colour image).
struct CellBag {
  std::vector<std::vector<std::pair<int64_t, int64_t>>> rests;  // per run, waypoint: [from, to]
  int images = 0;
};

// A path of joint samples, from `t` on, to `q` over `duration`, then resting there for `rest`.
struct PathWriter {
  io::BagWriter* bag;
  std::vector<std::string> names;
  JointVector q;
  int64_t t = kBagEpochNs;

  void To(const JointVector& target, int64_t duration, int64_t rest) {
    const JointVector from = q;
    for (int64_t s = kJointPeriod; s <= duration + rest; s += kJointPeriod) {
      const double a = std::min(1.0, static_cast<double>(s) / static_cast<double>(duration));
      q = from + a * (target - from);
      Write(t + s);
    }
    t += duration + rest;
  }
  void Write(int64_t stamp) {
    bag->WriteJointState("/joint_states",
                         {stamp, names, std::vector<double>(q.data(), q.data() + q.size()), {}});
  }
};

io::ImageMessage CellImage(int i, int64_t stamp, const std::string& encoding) {
  const bool colour = encoding == "rgb8" || encoding == "bgr8" || encoding == "yuv422";
  const uint32_t bytes = encoding == "mono16" ? 2 : colour ? 3 : 1;
  io::ImageMessage m{stamp, "camera", 16, 12, 16 * bytes, encoding, false, {}};
  for (uint32_t r = 0; r < m.height; ++r) {
    for (uint32_t c = 0; c < m.width; ++c) {
      const auto v = static_cast<uint8_t>(c < m.width / 2 ? i / 256 : i % 256);
      for (uint32_t b = 0; b < bytes; ++b) {
        m.data.push_back(bytes == 2 && b == 0 ? 7 : v);  // mono16: v * 256 + 7, little endian
      }
    }
  }
  return m;
}

// Writes the bag; `short_of` > 0 makes run 1 stop that far (rad, joint 1)
// short of waypoint 2.
// With `trajectories`, each run starts with its commanded trajectory, its
// joints named as the rig's but in reverse order.
CellBag WriteCellBag(const std::string& path, const std::string& encoding, double short_of = 0.0,
                     uint32_t info_width = 16, bool trajectories = false) {
  io::BagWriter bag;
  EXPECT_EQ(bag.Open(path, io::Compression::kNone), "");
  std::vector<std::string> names;
  for (int j = 1; j <= 6; ++j) {
    names.push_back(fmt::format("rob1_{}", j));  // not the rig's names
  }
  const std::vector<JointVector> task = BagTestSession::Command(0);
  PathWriter path_writer{&bag, names, task[0]};
  path_writer.Write(path_writer.t);
  path_writer.t += kPause;
  CellBag cell;
  for (int run = 0; run < 2; ++run) {
    if (trajectories) {
      io::JointTrajectoryMessage command{path_writer.t, BagTestSession::JointNames(), {}};
      std::reverse(command.names.begin(), command.names.end());
      for (const JointVector& q : task) {
        std::vector<double> p(q.data(), q.data() + q.size());
        std::reverse(p.begin(), p.end());
        command.points.push_back({p, 0, {}});
      }
      bag.WriteJointTrajectory(kBagCommandedTopic, command);
    }
    cell.rests.emplace_back();
    for (size_t k = 0; k < task.size(); ++k) {
      JointVector target = task[k];
      if (run == 1 && k == 2) {
        target[0] += short_of;
      }
      const int64_t move = k == 0 ? (run == 0 ? 0 : kMove) : kMove;
      const int64_t arrive = path_writer.t + move;
      if (move == 0) {
        path_writer.To(target, kJointPeriod, kRest);
      } else {
        path_writer.To(target, move, kRest);
      }
      // The robot rests at the last waypoint until the next run.
      const int64_t rest = k + 1 == task.size() ? kRest + kPause : kRest;
      cell.rests.back().push_back({arrive, arrive + rest});
    }
    path_writer.To(task.back(), kJointPeriod, kPause);
  }
  io::CameraInfoMessage info;
  info.width = info_width;
  info.height = 12;
  info.distortion_model = "plumb_bob";
  info.d = {0, 0, 0, 0, 0};
  info.k = {20, 0, 7.5, 0, 20, 5.5, 0, 0, 1};
  info.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.p = {20, 0, 7.5, 0, 0, 20, 5.5, 0, 0, 0, 1, 0};
  for (int64_t t = kBagEpochNs; t <= path_writer.t; t += kImagePeriod, ++cell.images) {
    bag.WriteImage("/camera/image_raw", CellImage(cell.images, t, encoding));
    info.stamp_ns = t;
    bag.WriteCameraInfo("/camera/camera_info", info);
  }
  EXPECT_EQ(bag.Close(), "");
  return cell;
}

BagImportOptions CellOptions() {
  BagImportOptions o;
  o.image_topic = "/camera/image_raw";
  o.camera_info_topic = "/camera/camera_info";
  o.waypoints = "";
  o.rig = testing::kConfigs + "/rigs/irb120_photonfocus.yaml";
  return o;
}

// The index of the image a session holds (CellImage).
int64_t ImageIndex(const cv::Mat& image) {
  return 256 * image.at<uint8_t>(6, 3) + image.at<uint8_t>(6, 12);
}

StatusOr<BagImportSummary> ImportCellBag(const testing::TempDir& tmp, const std::string& encoding,
                                         CellBag* cell, double short_of = 0.0) {
  const std::string bag = tmp / (encoding + ".bag");
  *cell = WriteCellBag(bag, encoding, short_of);
  EXPECT_TRUE(WriteJointTable(tmp / "task.csv", {BagTestSession::Command(0), {}}).ok());
  BagImportOptions options = CellOptions();
  options.waypoints = tmp / "task.csv";
  return ImportBagSession(bag, options, tmp / ("s_" + encoding));
}

TEST(BagImport, ARealCellBagIsCutAtThePausesAndEachWaypointGetsAnImageOfItsRest) {
  testing::TempDir tmp;
  CellBag cell;
  StatusOr<BagImportSummary> summary = ImportCellBag(tmp, "mono8", &cell);
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->runs, 2);
  ASSERT_EQ(summary->warnings.size(), 1U);
  EXPECT_THAT(summary->warnings[0],
              HasSubstr("joints [rob1_1, rob1_2, rob1_3, rob1_4, "
                        "rob1_5, rob1_6] taken in order as the rig's [joint_1,"));
  StatusOr<Session> session = Session::Open(tmp / "s_mono8", SessionAccess::kRead);
  ASSERT_TRUE(session.ok());
  for (int run = 0; run < 2; ++run) {
    StatusOr<RunRecord> record = session->ReadRecord(run, BagTestSession::kWaypoints, 6);
    ASSERT_TRUE(record.ok()) << record.status().ToString();
    EXPECT_EQ(record->joints.joints, BagTestSession::Command(0));
    EXPECT_TRUE(record->true_camera_poses.empty());
    for (size_t k = 1; k < BagTestSession::kWaypoints; ++k) {
      // The image is one taken while the robot rested at the waypoint.
      const int64_t stamp = kBagEpochNs + ImageIndex(record->images[k]) * kImagePeriod;
      const auto [from, to] = cell.rests[static_cast<size_t>(run)][k];
      EXPECT_GE(stamp, from) << run << " " << k;
      EXPECT_LE(stamp, to) << run << " " << k;
    }
  }
}

TEST(BagImport, AWaypointNotReachedIsReportedNotGuessed) {
  testing::TempDir tmp;
  CellBag cell;
  StatusOr<BagImportSummary> summary = ImportCellBag(tmp, "mono8", &cell, 0.05);
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().message().substr(summary.status().message().find("1 waypoints")),
            "1 waypoints without a recording: run 1 waypoint 2: not reached within 0.01 rad");
  EXPECT_FALSE(fs::exists(tmp / "s_mono8"));
}

// The images of run 1 imported from a bag of `encoding`.
std::vector<cv::Mat> ImportedImages(const std::string& encoding,
                                    std::vector<std::string>* warnings) {
  testing::TempDir tmp;
  CellBag cell;
  StatusOr<BagImportSummary> summary = ImportCellBag(tmp, encoding, &cell);
  EXPECT_TRUE(summary.ok()) << encoding << ": " << summary.status().ToString();
  if (!summary.ok()) {
    return {};
  }
  *warnings = summary->warnings;
  StatusOr<Session> session = Session::Open(tmp / ("s_" + encoding), SessionAccess::kRead);
  StatusOr<RunRecord> record = session->ReadRecord(1, BagTestSession::kWaypoints, 6);
  EXPECT_TRUE(record.ok());
  return record.ok() ? record->images : std::vector<cv::Mat>();
}

// Each conversion gives the grey levels of the mono8 bag (away from the
// edge between the halves, which demosaicing blurs).
TEST(BagImport, ColourBayerAndMono16AreConvertedWithACountedWarning) {
  std::vector<std::string> warnings;
  const std::vector<cv::Mat> mono8 = ImportedImages("mono8", &warnings);
  ASSERT_EQ(mono8.size(), 4U);
  const std::pair<const char*, const char*> cases[] = {
      {"rgb8", "8 images were rgb8: converted to grey"},
      {"bgr8", "8 images were bgr8: converted to grey"},
      {"bayer_rggb8", "8 images were bayer_rggb8: demosaiced to grey"},
      {"mono16", "8 images were mono16: scaled to 8 bit (v / 256)"}};
  for (const auto& [encoding, warning] : cases) {
    const std::vector<cv::Mat> images = ImportedImages(encoding, &warnings);
    EXPECT_THAT(warnings, ::testing::Contains(std::string(warning)));
    ASSERT_EQ(images.size(), mono8.size()) << encoding;
    for (size_t k = 0; k < images.size(); ++k) {
      for (const cv::Point p : {cv::Point(3, 6), cv::Point(12, 6)}) {
        EXPECT_EQ(images[k].at<uint8_t>(p), mono8[k].at<uint8_t>(p)) << encoding << " " << k;
      }
    }
  }
}

TEST(BagImport, AnUnknownEncodingIsAnErrorNamingIt) {
  testing::TempDir tmp;
  CellBag cell;
  StatusOr<BagImportSummary> summary = ImportCellBag(tmp, "yuv422", &cell);
  ASSERT_FALSE(summary.ok());
  EXPECT_THAT(summary.status().message(), HasSubstr("unsupported encoding 'yuv422'"));
  EXPECT_FALSE(fs::exists(tmp / "s_yuv422"));
}

// ---- damaged bags ----

// An exported bag's bytes.
std::string ExportedBag(const testing::TempDir& tmp) {
  const BagTestSession session(tmp / "session");
  EXPECT_TRUE(ExportSessionBag(session.session(), tmp / "good.bag").ok());
  StatusOr<std::string> bytes = ReadTextFile(tmp / "good.bag");
  return bytes.ok() ? *bytes : "";
}

std::string ImportError(const std::string& bag, const BagImportOptions& options,
                        const std::string& out) {
  StatusOr<BagImportSummary> summary = ImportBagSession(bag, options, out);
  EXPECT_FALSE(summary.ok());
  EXPECT_FALSE(fs::exists(out));
  return summary.ok() ? "" : summary.status().message();
}

TEST(BagImport, TruncatedAndUnindexedBagsAreClearErrors) {
  testing::TempDir tmp;
  const std::string bytes = ExportedBag(tmp);
  ASSERT_GT(bytes.size(), 1000U);
  // Cut in the middle: the index at the end is gone.
  const std::string truncated = tmp.Write("truncated.bag", bytes.substr(0, bytes.size() / 2));
  EXPECT_THAT(ImportError(truncated, {}, tmp / "a"),
              HasSubstr(truncated + " is truncated (its index should start at byte "));
  // Complete data, but the file header's index position is 0, as a
  // recorder that was killed leaves it.
  std::string unindexed = bytes;
  const size_t at = unindexed.find("index_pos=");
  ASSERT_NE(at, std::string::npos);
  std::fill_n(unindexed.begin() + static_cast<std::ptrdiff_t>(at + 10), 8, '\0');
  const std::string path = tmp.Write("unindexed.bag", unindexed);
  EXPECT_THAT(ImportError(path, {}, tmp / "b"),
              HasSubstr(path +
                        " is not indexed (a truncated bag, or its recorder did not close "
                        "it): `rosbag reindex " +
                        path + "` rebuilds the index"));
  const std::string text = tmp.Write("text.bag", "not a bag\n");
  EXPECT_THAT(ImportError(text, {}, tmp / "c"), HasSubstr("cannot read bag " + text));
  EXPECT_THAT(ImportError(tmp / "none.bag", {}, tmp / "d"),
              HasSubstr("no bag file " + tmp / "none.bag"));
}

TEST(BagImport, MissingTopicsAndWrongTypesNameTheTopic) {
  testing::TempDir tmp;
  ExportedBag(tmp);
  const std::string bag = tmp / "good.bag";
  BagImportOptions info;
  info.camera_info_topic = "/camera/camera_info";
  const std::string missing = ImportError(bag, info, tmp / "a");
  EXPECT_THAT(missing, HasSubstr("no camera_info topic /camera/camera_info; the bag has: "
                                 "/joint_states (sensor_msgs/JointState, 12), /tf "
                                 "(tf2_msgs/TFMessage, 19), "));
  BagImportOptions type;
  type.image_topic = kBagJointTopic;
  EXPECT_THAT(ImportError(bag, type, tmp / "b"),
              HasSubstr("topic /joint_states is sensor_msgs/JointState, not sensor_msgs/Image"));
  // Without commanded trajectories the waypoints file is needed.
  BagImportOptions no_commands;
  no_commands.commanded_topic = "/none";
  EXPECT_THAT(ImportError(bag, no_commands, tmp / "c"),
              HasSubstr("no commanded trajectory on /none: give the task's waypoints "
                        "(--waypoints)"));
  // Images of another size than the camera_info's.
  WriteCellBag(tmp / "size.bag", "mono8", 0.0, 20);
  BagImportOptions size = CellOptions();
  EXPECT_TRUE(WriteJointTable(tmp / "task.csv", {BagTestSession::Command(0), {}}).ok());
  size.waypoints = tmp / "task.csv";
  EXPECT_THAT(ImportError(tmp / "size.bag", size, tmp / "e"),
              HasSubstr(": a 16x12 image, but /camera/camera_info is 20x12"));
  // A bag without /vilc/rig needs --rig.
  CellBag cell;
  WriteCellBag(tmp / "cell.bag", "mono8");
  BagImportOptions no_rig = CellOptions();
  no_rig.rig = "";
  EXPECT_THAT(ImportError(tmp / "cell.bag", no_rig, tmp / "d"),
              HasSubstr("no rig (/vilc/rig is missing): give the rig file (--rig)"));
}

// The commanded trajectories give the runs and their waypoints, their
// joints mapped to the rig's by name.
TEST(BagImport, CommandedTrajectoriesGiveTheRunsAndWaypointsByJointName) {
  testing::TempDir tmp;
  WriteCellBag(tmp / "cell.bag", "mono8", 0.0, 16, true);
  StatusOr<BagImportSummary> summary = ImportBagSession(tmp / "cell.bag", CellOptions(), tmp / "s");
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->runs, 2);
  ASSERT_EQ(summary->warnings.size(), 1U);  // the joint states' names only
  EXPECT_THAT(summary->warnings[0], HasSubstr("/joint_states: joints [rob1_1"));
  StatusOr<JointTable> task = ReadJointTable(tmp / "s/inputs/trajectory.csv");
  ASSERT_TRUE(task.ok());
  EXPECT_EQ(task->joints, BagTestSession::Command(0));
  StatusOr<Session> session = Session::Open(tmp / "s", SessionAccess::kRead);
  ASSERT_TRUE(session.ok());
  StatusOr<RunRecord> record = session->ReadRecord(1, BagTestSession::kWaypoints, 6);
  ASSERT_TRUE(record.ok()) << record.status().ToString();
  EXPECT_EQ(record->joints.joints, BagTestSession::Command(0));
}

// A URDF robot travels as /robot_description, and the imported rig names
// the session's copy of it.
TEST(BagImport, AUrdfRobotTravelsAsTheRobotDescription) {
  testing::TempDir tmp;
  const std::string urdf = testing::kConfigs + "/robots/irb120.urdf";
  const std::string rig_file =
      tmp.Write("urdf_rig.yaml", fmt::format("robot: {}\ntip_link: tool0\nflange_from_camera:\n"
                                             "  translation: [0.0, -0.06, 0.05]\n"
                                             "  rotation_vector: [0.0, 0.0, -1.5707963267948966]\n",
                                             urdf));
  const BagTestSession session(tmp / "session", rig_file);
  const std::string bag = tmp / "out.bag";
  ASSERT_TRUE(ExportSessionBag(session.session(), bag).ok());
  StatusOr<BagImportSummary> summary = ImportBagSession(bag, {}, tmp / "imported");
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  StatusOr<std::string> copy = ReadTextFile(tmp / "imported/inputs/robot.urdf");
  StatusOr<std::string> original = ReadTextFile(urdf);
  ASSERT_TRUE(copy.ok() && original.ok());
  EXPECT_EQ(*copy, *original);
  StatusOr<Rig> imported = LoadRig(tmp / "imported/inputs/rig.yaml");
  StatusOr<Rig> expected = LoadRig(rig_file);
  ASSERT_TRUE(imported.ok() && expected.ok()) << imported.status().ToString();
  EXPECT_EQ(imported->robot.num_joints(), 6);
  JointVector q = BagTestSession::Command(0)[2];
  EXPECT_EQ(imported->WorldFromCamera(q).matrix(), expected->WorldFromCamera(q).matrix());
}

}  // namespace
}  // namespace vilc
