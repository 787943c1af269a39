// Binary map file and PLY export (feature_map.h).

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <fmt/format.h>
#include <zlib.h>
#include <Eigen/Geometry>

#include "vilc/mapping/feature_map.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the map format is little-endian and written in native byte order");

constexpr char kMagic[8] = {'V', 'I', 'L', 'C', 'M', 'A', 'P', '\0'};
// The header before the payload: magic, version, payload size (uint64) and
// the payload's CRC-32 (uint32).
constexpr size_t kHeaderBytes = sizeof(kMagic) + 4 + 8 + 4;
// Version 1 had no payload size and no checksum.
constexpr uint32_t kVersionWithoutChecksum = 1;

// The CRC-32 of zlib (ISO-HDLC / IEEE 802.3, the one of gzip and PNG).
uint32_t Crc32(const char* data, size_t size) {
  const uLong initial = crc32_z(0L, Z_NULL, 0);
  return static_cast<uint32_t>(crc32_z(initial, reinterpret_cast<const Bytef*>(data), size));
}

class Writer {
 public:
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const char* p = reinterpret_cast<const char*>(&value);
    buffer_.append(p, sizeof(T));
  }
  void PutBytes(const void* data, size_t size) {
    buffer_.append(static_cast<const char*>(data), size);
  }
  void PutString(const std::string& s) {
    Put(static_cast<uint32_t>(s.size()));
    buffer_.append(s);
  }
  const std::string& buffer() const { return buffer_; }

 private:
  std::string buffer_;
};

class Reader {
 public:
  explicit Reader(std::string_view data) : data_(data) {}

  template <typename T>
  bool Get(T* value) {
    static_assert(std::is_trivially_copyable_v<T>);
    return GetBytes(value, sizeof(T));
  }
  bool GetBytes(void* out, size_t size) {
    if (size > data_.size() - offset_) {
      return false;
    }
    std::memcpy(out, data_.data() + offset_, size);
    offset_ += size;
    return true;
  }
  bool GetString(std::string* s) {
    uint32_t size = 0;
    if (!Get(&size) || size > data_.size() - offset_) {
      return false;
    }
    s->assign(data_.data() + offset_, size);
    offset_ += size;
    return true;
  }
  // Guards counts read from the file before allocating for them.
  bool Fits(uint64_t count, uint64_t bytes_each) const {
    return bytes_each == 0 || count <= (data_.size() - offset_) / bytes_each;
  }
  bool AtEnd() const { return offset_ == data_.size(); }
  size_t offset() const { return offset_; }

 private:
  std::string_view data_;
  size_t offset_ = 0;
};

void PutPose(Writer* w, const Pose& pose) {
  const Eigen::Quaterniond q(pose.linear());
  for (double v : {pose.translation().x(), pose.translation().y(), pose.translation().z(), q.x(),
                   q.y(), q.z(), q.w()}) {
    w->Put(v);
  }
}

// A stored rotation is a unit quaternion to this tolerance; others make the file invalid.
constexpr double kQuaternionNormTolerance = 1e-6;

bool GetPose(Reader* r, Pose* pose) {
  double v[7];
  for (double& x : v) {
    if (!r->Get(&x)) {
      return false;
    }
  }
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (!(std::abs(q.norm() - 1.0) < kQuaternionNormTolerance)) {
    return false;
  }
  *pose = MakePose(q.normalized().toRotationMatrix(), Eigen::Vector3d(v[0], v[1], v[2]));
  return true;
}

// Bytes per keypoint record: 5 doubles, octave, track, depth.
constexpr uint64_t kKeypointBytes = 5 * 8 + 4 + 4 + 4;

Status Truncated(const std::string& path, const Reader& r, const char* what) {
  return ParseError("map file '{}': truncated or corrupt while reading {} (offset {})", path, what,
                    r.offset());
}

// Reads one image record; false names what was truncated.
const char* ReadImage(Reader* r, ReferenceImage* image) {
  uint8_t usable = 0;
  uint32_t n = 0;
  if (!r->GetString(&image->name) || !GetPose(r, &image->world_from_camera) || !r->Get(&usable) ||
      !r->Get(&n) || !r->Fits(n, kKeypointBytes + kSiftDescriptorSize * sizeof(float))) {
    return "an image header";
  }
  image->usable = usable != 0;
  image->features.keypoints.resize(n);
  image->track.resize(n);
  image->depth.resize(n);
  for (uint32_t k = 0; k < n; ++k) {
    Keypoint& kp = image->features.keypoints[k];
    int32_t octave = 0;
    int32_t track = 0;
    if (!(r->Get(&kp.pixel.x()) && r->Get(&kp.pixel.y()) && r->Get(&kp.size) &&
          r->Get(&kp.orientation) && r->Get(&kp.response) && r->Get(&octave) && r->Get(&track) &&
          r->Get(&image->depth[k]))) {
      return "a keypoint";
    }
    kp.octave = octave;
    image->track[k] = track;
  }
  image->features.descriptors = cv::Mat(static_cast<int>(n), kSiftDescriptorSize, CV_32FC1);
  if (n > 0 && !r->GetBytes(image->features.descriptors.data,
                            static_cast<size_t>(n) * kSiftDescriptorSize * sizeof(float))) {
    return "descriptors";
  }
  return nullptr;
}

// Reads one track record (its observations must refer to keypoints of
// map.images); nullptr on success, else what was truncated.
const char* ReadTrack(Reader* r, const FeatureMap& map, Track* track) {
  uint8_t triangulated = 0;
  uint32_t n = 0;
  bool good = r->Get(&triangulated);
  for (int i = 0; i < 3 && good; ++i) {
    good = r->Get(&track->point_in_world[i]);
  }
  good = good && r->Get(&track->mean_reprojection_px) && r->GetBytes(track->color.data(), 3) &&
         r->Get(&n) && r->Fits(n, 9);
  if (!good) {
    return "a track";
  }
  track->triangulated = triangulated != 0;
  track->observations.resize(n);
  track->inlier.resize(n);
  for (uint32_t k = 0; k < n; ++k) {
    int32_t image = 0;
    int32_t keypoint = 0;
    uint8_t inlier = 0;
    if (!(r->Get(&image) && r->Get(&keypoint) && r->Get(&inlier))) {
      return "an observation";
    }
    if (image < 0 || image >= static_cast<int32_t>(map.images.size()) || keypoint < 0 ||
        keypoint >= map.images[image].features.size()) {
      return "an observation (outside the images)";
    }
    track->observations[k] = {image, keypoint};
    track->inlier[k] = inlier != 0;
  }
  return nullptr;
}

// A uint32 count, guarded against the bytes left (each record takes at
// least min_bytes), then that many records read by read_one.
template <typename T, typename ReadOne>
Status ReadList(Reader* r, const std::string& path, const char* what, uint64_t min_bytes,
                std::vector<T>* out, const ReadOne& read_one) {
  uint32_t count = 0;
  if (!r->Get(&count) || !r->Fits(count, min_bytes)) {
    return Truncated(path, *r, fmt::format("the {} count", what).c_str());
  }
  out->resize(count);
  for (T& item : *out) {
    if (const char* problem = read_one(r, &item); problem != nullptr) {
      return Truncated(path, *r, problem);
    }
  }
  return Status::Ok();
}

void PutImage(Writer* w, const ReferenceImage& image) {
  w->PutString(image.name);
  PutPose(w, image.world_from_camera);
  w->Put(static_cast<uint8_t>(image.usable ? 1 : 0));
  const int n = image.features.size();
  VILC_CHECK(static_cast<int>(image.track.size()) == n && static_cast<int>(image.depth.size()) == n,
             "image '{}': one track and depth per keypoint", image.name);
  w->Put(static_cast<uint32_t>(n));
  for (int k = 0; k < n; ++k) {
    const Keypoint& kp = image.features.keypoints[k];
    for (double v : {kp.pixel.x(), kp.pixel.y(), kp.size, kp.orientation, kp.response}) {
      w->Put(v);
    }
    w->Put(static_cast<int32_t>(kp.octave));
    w->Put(static_cast<int32_t>(image.track[k]));
    w->Put(image.depth[k]);
  }
  if (n > 0) {
    const cv::Mat d = image.features.descriptors.isContinuous()
                          ? image.features.descriptors
                          : image.features.descriptors.clone();
    w->PutBytes(d.data, static_cast<size_t>(n) * kSiftDescriptorSize * sizeof(float));
  }
}

void PutTrack(Writer* w, const Track& track) {
  w->Put(static_cast<uint8_t>(track.triangulated ? 1 : 0));
  for (int i = 0; i < 3; ++i) {
    w->Put(track.point_in_world[i]);
  }
  w->Put(track.mean_reprojection_px);
  w->PutBytes(track.color.data(), 3);
  w->Put(static_cast<uint32_t>(track.observations.size()));
  for (size_t k = 0; k < track.observations.size(); ++k) {
    w->Put(static_cast<int32_t>(track.observations[k].image));
    w->Put(static_cast<int32_t>(track.observations[k].keypoint));
    const bool inlier = k < track.inlier.size() && track.inlier[k];
    w->Put(static_cast<uint8_t>(inlier ? 1 : 0));
  }
}

// Everything after the header: the camera, the method, the images, the tracks.
std::string Payload(const FeatureMap& map) {
  Writer w;
  w.Put(static_cast<int32_t>(map.camera.width));
  w.Put(static_cast<int32_t>(map.camera.height));
  const IntrinsicsVector intrinsics = map.camera.Intrinsics();
  for (int i = 0; i < kNumIntrinsics; ++i) {
    w.Put(intrinsics[i]);
  }
  w.Put(static_cast<uint8_t>(map.method));
  w.Put(static_cast<uint32_t>(map.images.size()));
  for (const ReferenceImage& image : map.images) {
    PutImage(&w, image);
  }
  w.Put(static_cast<uint32_t>(map.tracks.size()));
  for (const Track& track : map.tracks) {
    PutTrack(&w, track);
  }
  return w.buffer();
}

// The payload of a map file after its header is checked: the magic, the
// version, the payload size and the CRC-32. A version-1 file (no checksum)
// is refused with the way to rebuild it.
StatusOr<std::string_view> CheckedPayload(const std::string& path, const std::string& data) {
  Reader r(data);
  char magic[8];
  if (!r.GetBytes(magic, sizeof(magic)) || std::memcmp(magic, kMagic, sizeof(magic)) != 0) {
    return ParseError("'{}' is not a vilc map file (bad magic)", path);
  }
  uint32_t version = 0;
  if (!r.Get(&version)) {
    return Truncated(path, r, "the version");
  }
  if (version == kVersionWithoutChecksum) {
    return ParseError(
        "map file '{}' has format version 1, which has no checksum, and this build reads version "
        "{}: rebuild the map (the same `vilc map` command; in a session, remove its reference/map "
        "directory and run `vilc resume` or `vilc session update`, which rebuild it from the "
        "reference images)",
        path, kFeatureMapVersion);
  }
  if (version != kFeatureMapVersion) {
    return ParseError("map file '{}' has format version {}, this build reads version {}", path,
                      version, kFeatureMapVersion);
  }
  uint64_t size = 0;
  uint32_t stored = 0;
  if (!r.Get(&size) || !r.Get(&stored)) {
    return Truncated(path, r, "the header");
  }
  const std::string_view payload = std::string_view(data).substr(kHeaderBytes);
  if (payload.size() != size) {
    return ParseError("map file '{}' is {} bytes after its header, its header says {}: {}", path,
                      payload.size(), size,
                      payload.size() < size ? "truncated" : "bytes were appended");
  }
  if (const uint32_t computed = Crc32(payload.data(), payload.size()); computed != stored) {
    return ParseError(
        "map file '{}' is corrupt: the CRC-32 of its contents is {:08x}, its header says {:08x}; "
        "rebuild the map",
        path, computed, stored);
  }
  return payload;
}

// The camera and the method at the start of the payload.
Status ReadCamera(Reader* r, const std::string& path, FeatureMap* map) {
  int32_t width = 0;
  int32_t height = 0;
  IntrinsicsVector intrinsics;
  bool ok = r->Get(&width) && r->Get(&height);
  for (int i = 0; i < kNumIntrinsics && ok; ++i) {
    ok = r->Get(&intrinsics[i]);
  }
  uint8_t method = 0;
  ok = ok && r->Get(&method);
  if (!ok) {
    return Truncated(path, *r, "the camera");
  }
  map->camera.width = width;
  map->camera.height = height;
  map->camera.SetIntrinsics(intrinsics);
  if (method > static_cast<uint8_t>(TriangulationMethod::kStrong)) {
    return ParseError("map file '{}': unknown triangulation method {}", path, method);
  }
  map->method = static_cast<TriangulationMethod>(method);
  return Status::Ok();
}

StatusOr<FeatureMap> ParsePayload(const std::string& path, std::string_view payload) {
  Reader r(payload);
  FeatureMap map;
  if (Status s = ReadCamera(&r, path, &map); !s.ok()) {
    return s;
  }
  // Smallest records: an image with an empty name and no keypoints, a track
  // without observations.
  if (Status s = ReadList(&r, path, "image", 4 + 56 + 1 + 4, &map.images, ReadImage); !s.ok()) {
    return s;
  }
  const auto read_track = [&map](Reader* reader, Track* track) {
    return ReadTrack(reader, map, track);
  };
  if (Status s = ReadList(&r, path, "track", 1 + 32 + 3 + 4, &map.tracks, read_track); !s.ok()) {
    return s;
  }
  if (!r.AtEnd()) {
    return ParseError("map file '{}': {} unexpected bytes after the tracks", path,
                      payload.size() - r.offset());
  }
  return map;
}

// A keypoint may lie this far (pixels) outside the image: sub-pixel
// refinement near the border.
constexpr double kKeypointBorderPx = 1.0;

// Finite keypoints inside the image, finite non-negative depths and
// descriptors, and tracks in range.
Status CheckImage(const ReferenceImage& image, const CameraModel& camera, int num_tracks) {
  const size_t n = image.features.keypoints.size();
  if (image.track.size() != n || image.depth.size() != n ||
      image.features.descriptors.rows != static_cast<int>(n)) {
    return ParseError("image '{}': {} keypoints, {} tracks, {} depths and {} descriptors",
                      image.name, n, image.track.size(), image.depth.size(),
                      image.features.descriptors.rows);
  }
  const Eigen::Vector3d t = image.world_from_camera.translation();
  if (!t.allFinite()) {
    return ParseError("image '{}': the camera position is not finite", image.name);
  }
  for (size_t k = 0; k < n; ++k) {
    const Keypoint& kp = image.features.keypoints[k];
    const bool inside =
        kp.pixel.x() >= -kKeypointBorderPx && kp.pixel.x() <= camera.width + kKeypointBorderPx &&
        kp.pixel.y() >= -kKeypointBorderPx && kp.pixel.y() <= camera.height + kKeypointBorderPx;
    if (!inside || !(kp.size >= 0.0) || !std::isfinite(kp.size) || !std::isfinite(kp.orientation) ||
        !std::isfinite(kp.response)) {
      return ParseError(
          "image '{}': keypoint {} at ({}, {}), size {}, orientation {}, response {} is not a "
          "finite keypoint inside the {}x{} image",
          image.name, k, kp.pixel.x(), kp.pixel.y(), kp.size, kp.orientation, kp.response,
          camera.width, camera.height);
    }
    if (!(image.depth[k] >= 0.0F) || !std::isfinite(image.depth[k])) {
      return ParseError("image '{}': keypoint {} has depth {}, not a finite depth >= 0 m",
                        image.name, k, image.depth[k]);
    }
    if (image.track[k] < -1 || image.track[k] >= num_tracks) {
      return ParseError("image '{}' refers to track {} of {}", image.name, image.track[k],
                        num_tracks);
    }
  }
  if (!image.features.descriptors.empty() && !cv::checkRange(image.features.descriptors)) {
    return ParseError("image '{}': a descriptor value is not finite", image.name);
  }
  return Status::Ok();
}

}  // namespace

Status ValidateFeatureMap(const FeatureMap& map) {
  // The camera a camera file could hold (camera/camera_model.h): cx = 5 is
  // inside a 64 px image, k2 = 1e6 is no lens.
  if (Status s = CheckPlausibleIntrinsics(map.camera); !s.ok()) {
    return ParseError("invalid camera: {}", s.message());
  }
  const int num_tracks = static_cast<int>(map.tracks.size());
  for (const ReferenceImage& image : map.images) {
    if (Status s = CheckImage(image, map.camera, num_tracks); !s.ok()) {
      return s;
    }
  }
  for (size_t t = 0; t < map.tracks.size(); ++t) {
    const Track& track = map.tracks[t];
    if (!track.point_in_world.allFinite() || !(track.mean_reprojection_px >= 0.0) ||
        !std::isfinite(track.mean_reprojection_px)) {
      return ParseError("track {}: point ({}, {}, {}) or reprojection error {} px is not finite", t,
                        track.point_in_world.x(), track.point_in_world.y(),
                        track.point_in_world.z(), track.mean_reprojection_px);
    }
    for (const Observation& o : track.observations) {
      if (o.image < 0 || o.image >= static_cast<int>(map.images.size()) || o.keypoint < 0 ||
          o.keypoint >= map.images[o.image].features.size()) {
        return ParseError("track {}: observation (image {}, keypoint {}) is outside the images", t,
                          o.image, o.keypoint);
      }
    }
  }
  return Status::Ok();
}

Status CheckMapCamera(const CameraModel& map_camera, const std::string& map_source,
                      const CameraModel& camera, const std::string& camera_source) {
  if (camera.width != map_camera.width || camera.height != map_camera.height) {
    return InvalidArgument("{} is {}x{}, the camera of the map {} {}x{}", camera_source,
                           camera.width, camera.height, map_source, map_camera.width,
                           map_camera.height);
  }
  static constexpr const char* kNames[kNumIntrinsics] = {"fx", "fy", "cx", "cy", "skew",
                                                         "k1", "k2", "p1", "p2", "k3"};
  const IntrinsicsVector ours = camera.Intrinsics();
  const IntrinsicsVector theirs = map_camera.Intrinsics();
  for (int i = 0; i < kNumIntrinsics; ++i) {
    const double scale = std::max({1.0, std::abs(ours[i]), std::abs(theirs[i])});
    if (!(std::abs(ours[i] - theirs[i]) <= kMapCameraTolerance * scale)) {
      return InvalidArgument(
          "{} has {} = {}, the map {} was built with {} = {}: the map is of another camera or "
          "calibration (rebuild it, or use the camera it was built with)",
          camera_source, kNames[i], ours[i], map_source, kNames[i], theirs[i]);
    }
  }
  return Status::Ok();
}

Status SaveFeatureMap(const FeatureMap& map, const std::string& path) {
  const std::string payload = Payload(map);
  Writer w;
  w.PutBytes(kMagic, sizeof(kMagic));
  w.Put(kFeatureMapVersion);
  w.Put(static_cast<uint64_t>(payload.size()));
  w.Put(Crc32(payload.data(), payload.size()));
  return WriteFileAtomic(path, w.buffer() + payload);
}

StatusOr<FeatureMap> LoadFeatureMap(const std::string& path) {
  StatusOr<std::string> data = ReadTextFile(path);
  if (!data.ok()) {
    return data.status();
  }
  StatusOr<std::string_view> payload = CheckedPayload(path, *data);
  if (!payload.ok()) {
    return payload.status();
  }
  StatusOr<FeatureMap> map = ParsePayload(path, *payload);
  if (!map.ok()) {
    return map.status();
  }
  if (Status s = ValidateFeatureMap(*map); !s.ok()) {
    return ParseError("map file '{}': {}", path, s.message());
  }
  return map;
}

Status ExportPly(const FeatureMap& map, const std::string& path) {
  std::string body;
  int n = 0;
  for (const Track& track : map.tracks) {
    if (!track.triangulated) {
      continue;
    }
    const Eigen::Vector3d& p = track.point_in_world;
    body += fmt::format("{:.9g} {:.9g} {:.9g} {} {} {}\n", p.x(), p.y(), p.z(), int{track.color[0]},
                        int{track.color[1]}, int{track.color[2]});
    ++n;
  }
  const std::string header = fmt::format(
      "ply\nformat ascii 1.0\ncomment vilc feature map, world frame, metres\nelement vertex {}\n"
      "property float x\nproperty float y\nproperty float z\nproperty uchar red\n"
      "property uchar green\nproperty uchar blue\nend_header\n",
      n);
  return WriteFileAtomic(path, header + body);
}

}  // namespace vilc
