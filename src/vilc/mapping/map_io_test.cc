// The map file (map_io.cc): round trip, header, checksum and the checks of
// its contents.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <string>

#include <zlib.h>

#include "vilc/mapping/feature_map.h"
#include "vilc/mapping/map_testing.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using testing::SmallMap;

// Header: magic (8), version (4), payload size (8), CRC-32 (4); the payload
// starts with width, height (int32) and the 10 intrinsics (double).
constexpr size_t kHeader = 24;
constexpr size_t kCxOffset = kHeader + 8 + 2 * 8;
constexpr size_t kK2Offset = kHeader + 8 + 6 * 8;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void PutDouble(std::string* bytes, size_t offset, double value) {
  std::memcpy(bytes->data() + offset, &value, sizeof(value));
}

// Rewrites the header's CRC-32 for the payload as it is now (a tool that
// edits the map and keeps its checksum right).
void Reseal(std::string* bytes) {
  const uint32_t crc = static_cast<uint32_t>(
      crc32_z(crc32_z(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(bytes->data() + kHeader),
              bytes->size() - kHeader));
  std::memcpy(bytes->data() + 20, &crc, sizeof(crc));
}

TEST(MapIoTest, SaveLoadRoundTrip) {
  const testing::TempDir dir;
  const FeatureMap map = SmallMap();
  ASSERT_TRUE(SaveFeatureMap(map, dir / "map.vmap").ok());
  const FeatureMap back = LoadFeatureMap(dir / "map.vmap").value();
  EXPECT_EQ(back.camera.Intrinsics(), map.camera.Intrinsics());
  EXPECT_EQ(back.camera.width, 64);
  EXPECT_EQ(back.method, TriangulationMethod::kThesis);
  ASSERT_EQ(back.images.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.images[i].name, map.images[i].name);
    EXPECT_TRUE(back.images[i].world_from_camera.isApprox(map.images[i].world_from_camera, 1e-12));
    EXPECT_EQ(back.images[i].track, map.images[i].track);
    EXPECT_EQ(back.images[i].depth, map.images[i].depth);
    EXPECT_EQ(cv::norm(back.images[i].features.descriptors, map.images[i].features.descriptors,
                       cv::NORM_INF),
              0.0);
    for (size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(back.images[i].features.keypoints[k].pixel,
                map.images[i].features.keypoints[k].pixel);
      EXPECT_EQ(back.images[i].features.keypoints[k].octave,
                map.images[i].features.keypoints[k].octave);
      EXPECT_EQ(back.images[i].features.keypoints[k].orientation,
                map.images[i].features.keypoints[k].orientation);
    }
  }
  ASSERT_EQ(back.tracks.size(), 3u);
  for (size_t t = 0; t < 3; ++t) {
    EXPECT_EQ(back.tracks[t].point_in_world, map.tracks[t].point_in_world);
    EXPECT_EQ(back.tracks[t].inlier, map.tracks[t].inlier);
    EXPECT_EQ(back.tracks[t].triangulated, map.tracks[t].triangulated);
    EXPECT_EQ(back.tracks[t].color, map.tracks[t].color);
    EXPECT_EQ(back.tracks[t].observations[1].keypoint, map.tracks[t].observations[1].keypoint);
  }
}

TEST(MapIoTest, RejectsForeignTruncatedAndNewerFiles) {
  const testing::TempDir dir;
  ASSERT_TRUE(SaveFeatureMap(SmallMap(), dir / "map.vmap").ok());
  const std::string bytes = ReadTextFile(dir / "map.vmap").value();

  ASSERT_TRUE(WriteFileAtomic(dir / "text.vmap", "ply\nformat ascii 1.0\n").ok());
  EXPECT_THAT(LoadFeatureMap(dir / "text.vmap").status().message(), HasSubstr("bad magic"));

  ASSERT_TRUE(WriteFileAtomic(dir / "cut.vmap", bytes.substr(0, bytes.size() - 7)).ok());
  StatusOr<FeatureMap> cut = LoadFeatureMap(dir / "cut.vmap");
  ASSERT_FALSE(cut.ok());
  EXPECT_EQ(cut.status().code(), StatusCode::kParseError);
  EXPECT_THAT(cut.status().message(), HasSubstr("truncated"));

  std::string newer = bytes;
  newer[8] = 3;  // the version word follows the 8-byte magic
  ASSERT_TRUE(WriteFileAtomic(dir / "newer.vmap", newer).ok());
  EXPECT_THAT(LoadFeatureMap(dir / "newer.vmap").status().message(),
              HasSubstr("format version 3, this build reads version 2"));

  ASSERT_TRUE(WriteFileAtomic(dir / "longer.vmap", bytes + "x").ok());
  EXPECT_THAT(LoadFeatureMap(dir / "longer.vmap").status().message(),
              HasSubstr("bytes were appended"));

  EXPECT_EQ(LoadFeatureMap(dir / "missing.vmap").status().code(), StatusCode::kNotFound);
}

TEST(MapIoTest, PlyHasOneColouredVertexPerTriangulatedTrack) {
  const testing::TempDir dir;
  ASSERT_TRUE(ExportPly(SmallMap(), dir / "points.ply").ok());
  const std::string ply = ReadTextFile(dir / "points.ply").value();
  EXPECT_THAT(ply, HasSubstr("element vertex 2\n"));
  EXPECT_THAT(ply, HasSubstr("property uchar red\n"));
  EXPECT_THAT(ply, HasSubstr("end_header\n0 -0.2 1.5 0 20 30\n0.1 -0.2 2.5 10 20 30\n"));
}

// The case of the issue: a map whose cx and k2 were overwritten (cx = 5,
// k2 = 1e6) is refused by its checksum, not used with the wrong camera.
TEST(MapIoTest, CorruptedIntrinsicsAreACheckSumError) {
  const testing::TempDir dir;
  ASSERT_TRUE(SaveFeatureMap(SmallMap(), dir / "map.vmap").ok());
  std::string bytes = ReadTextFile(dir / "map.vmap").value();
  ASSERT_EQ(SmallMap().camera.cx, [&] {
    double cx = 0.0;
    std::memcpy(&cx, bytes.data() + kCxOffset, sizeof(cx));
    return cx;
  }());
  PutDouble(&bytes, kCxOffset, 5.0);
  PutDouble(&bytes, kK2Offset, 1e6);
  ASSERT_TRUE(WriteFileAtomic(dir / "bad.vmap", bytes).ok());
  const StatusOr<FeatureMap> bad = LoadFeatureMap(dir / "bad.vmap");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kParseError);
  EXPECT_THAT(bad.status().message(), HasSubstr("bad.vmap' is corrupt: the CRC-32"));
  // One flipped bit of a descriptor, far from the header, too.
  std::string flipped = ReadTextFile(dir / "map.vmap").value();
  flipped[flipped.size() / 2] ^= 0x10;
  ASSERT_TRUE(WriteFileAtomic(dir / "flipped.vmap", flipped).ok());
  EXPECT_THAT(LoadFeatureMap(dir / "flipped.vmap").status().message(), HasSubstr("corrupt"));
}

// Version 1 had no checksum: refused, with the way to rebuild the map.
TEST(MapIoTest, AVersionOneFileIsRefusedWithHowToRebuildIt) {
  const testing::TempDir dir;
  ASSERT_TRUE(SaveFeatureMap(SmallMap(), dir / "map.vmap").ok());
  const std::string bytes = ReadTextFile(dir / "map.vmap").value();
  // Version 1: magic, version, then the payload directly.
  std::string v1 = bytes.substr(0, 8) + std::string("\x01\0\0\0", 4) + bytes.substr(kHeader);
  ASSERT_TRUE(WriteFileAtomic(dir / "v1.vmap", v1).ok());
  const StatusOr<FeatureMap> old = LoadFeatureMap(dir / "v1.vmap");
  ASSERT_FALSE(old.ok());
  EXPECT_THAT(old.status().message(),
              HasSubstr("v1.vmap' has format version 1, which has no checksum, and this build "
                        "reads version 2: rebuild the map"));
  EXPECT_THAT(old.status().message(), HasSubstr("remove its reference/map directory"));
}

// Contents that pass the checksum (written so, or resealed) are still
// checked value by value; each message names the file and the element.
TEST(MapIoTest, NonFiniteValuesAndBadIndicesAreErrorsNamingThem) {
  const struct {
    void (*spoil)(FeatureMap*);
    const char* message;
  } cases[] = {
      {[](FeatureMap* m) { m->images[1].world_from_camera.translation().x() = kNaN; },
       "image 'im1': the camera position is not finite"},
      {[](FeatureMap* m) { m->images[0].features.keypoints[2].pixel.y() = kNaN; },
       "image 'im0': keypoint 2 at (12.25, nan)"},
      {[](FeatureMap* m) { m->images[0].features.keypoints[1].pixel.x() = 70.0; },
       "keypoint 1 at (70, 20.5), size 3.5, orientation 0.3, response 0.02 is not a finite "
       "keypoint inside the 64x48 image"},
      {[](FeatureMap* m) { m->images[1].depth[0] = -1.0f; },
       "image 'im1': keypoint 0 has depth -1, not a finite depth >= 0 m"},
      {[](FeatureMap* m) { m->images[1].depth[1] = std::numeric_limits<float>::infinity(); },
       "image 'im1': keypoint 1 has depth inf"},
      {[](FeatureMap* m) { m->images[0].features.descriptors.at<float>(1, 7) = kNaN; },
       "image 'im0': a descriptor value is not finite"},
      {[](FeatureMap* m) { m->images[0].track[1] = 3; }, "image 'im0' refers to track 3 of 3"},
      {[](FeatureMap* m) { m->tracks[1].point_in_world.z() = kNaN; },
       "track 1: point (0.1, -0.2, nan) or reprojection error 0.25 px is not finite"},
      {[](FeatureMap* m) { m->camera.fx = kNaN; }, "invalid camera: camera fx"},
      {[](FeatureMap* m) { m->camera.distortion.p1 = 5.0; },
       "invalid camera: distortion_coefficients: p1 = 5 is outside"},
  };
  const testing::TempDir dir;
  for (const auto& c : cases) {
    FeatureMap map = SmallMap();
    c.spoil(&map);
    EXPECT_THAT(ValidateFeatureMap(map).message(), HasSubstr(c.message));
    ASSERT_TRUE(SaveFeatureMap(map, dir / "map.vmap").ok());
    const StatusOr<FeatureMap> loaded = LoadFeatureMap(dir / "map.vmap");
    ASSERT_FALSE(loaded.ok()) << c.message;
    EXPECT_EQ(loaded.status().code(), StatusCode::kParseError);
    EXPECT_THAT(loaded.status().message(), HasSubstr("map.vmap': "));
    EXPECT_THAT(loaded.status().message(), HasSubstr(c.message));
  }
  EXPECT_TRUE(ValidateFeatureMap(SmallMap()).ok());
  // An observation outside the images, resealed so that the checksum holds.
  ASSERT_TRUE(SaveFeatureMap(SmallMap(), dir / "map.vmap").ok());
  std::string bytes = ReadTextFile(dir / "map.vmap").value();
  // The last track's last observation: image (int32), keypoint (int32), inlier (uint8).
  const int32_t image = 2;
  std::memcpy(bytes.data() + bytes.size() - 9, &image, sizeof(image));
  Reseal(&bytes);
  ASSERT_TRUE(WriteFileAtomic(dir / "obs.vmap", bytes).ok());
  EXPECT_THAT(LoadFeatureMap(dir / "obs.vmap").status().message(),
              HasSubstr("an observation (outside the images)"));
  // cx = 5, k2 = 1e6 resealed: the file is sound, but k2 is no lens's; with
  // cx = 5 alone (inside the image) the camera check names the value.
  bytes = ReadTextFile(dir / "map.vmap").value();
  PutDouble(&bytes, kCxOffset, 5.0);
  PutDouble(&bytes, kK2Offset, 1e6);
  Reseal(&bytes);
  ASSERT_TRUE(WriteFileAtomic(dir / "resealed.vmap", bytes).ok());
  EXPECT_THAT(LoadFeatureMap(dir / "resealed.vmap").status().message(),
              HasSubstr("resealed.vmap': invalid camera: distortion_coefficients: k2 = 1000000 is "
                        "outside the accepted range [-1000, 1000]"));
  PutDouble(&bytes, kK2Offset, 0.0);
  Reseal(&bytes);
  ASSERT_TRUE(WriteFileAtomic(dir / "resealed.vmap", bytes).ok());
  const StatusOr<FeatureMap> resealed = LoadFeatureMap(dir / "resealed.vmap");
  ASSERT_TRUE(resealed.ok()) << resealed.status().ToString();
  EXPECT_EQ(CheckMapCamera(resealed->camera, "m.vmap", SmallMap().camera, "cam.yaml").message(),
            "cam.yaml has cx = 31.5, the map m.vmap was built with cx = 5: the map is of "
            "another camera or calibration (rebuild it, or use the camera it was built with)");
}

TEST(MapIoTest, TheCameraCheckNamesTheFirstValueThatDiffers) {
  const CameraModel camera = SmallMap().camera;
  EXPECT_TRUE(CheckMapCamera(camera, "m.vmap", camera, "cam.yaml").ok());
  CameraModel other = camera;
  other.distortion.k2 = 1e6;
  EXPECT_THAT(CheckMapCamera(other, "m.vmap", camera, "cam.yaml").message(),
              HasSubstr("cam.yaml has k2 = 0, the map m.vmap was built with k2 = 1000000"));
  other = camera;
  other.height = 50;
  EXPECT_EQ(CheckMapCamera(other, "m.vmap", camera, "cam.yaml").message(),
            "cam.yaml is 64x48, the camera of the map m.vmap 64x50");
  // Within the tolerance (rounding of a printed value) it is one camera.
  other = camera;
  other.fx *= 1.0 + 0.1 * kMapCameraTolerance;
  EXPECT_TRUE(CheckMapCamera(other, "m.vmap", camera, "cam.yaml").ok());
  other.fx = camera.fx * (1.0 + 10.0 * kMapCameraTolerance);
  EXPECT_FALSE(CheckMapCamera(other, "m.vmap", camera, "cam.yaml").ok());
}

}  // namespace
}  // namespace vilc
