// Binary map file and PLY export (feature_map.h).

#include <bit>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "vilc/mapping/feature_map.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the map format is little-endian and written in native byte order");

constexpr char kMagic[8] = {'V', 'I', 'L', 'C', 'M', 'A', 'P', '\0'};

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
  explicit Reader(const std::string& data) : data_(data) {}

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
  const std::string& data_;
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

}  // namespace

Status SaveFeatureMap(const FeatureMap& map, const std::string& path) {
  Writer w;
  w.PutBytes(kMagic, sizeof(kMagic));
  w.Put(kFeatureMapVersion);
  w.Put(static_cast<int32_t>(map.camera.width));
  w.Put(static_cast<int32_t>(map.camera.height));
  const IntrinsicsVector intrinsics = map.camera.Intrinsics();
  for (int i = 0; i < kNumIntrinsics; ++i) {
    w.Put(intrinsics[i]);
  }
  w.Put(static_cast<uint8_t>(map.method));
  w.Put(static_cast<uint32_t>(map.images.size()));
  for (const ReferenceImage& image : map.images) {
    w.PutString(image.name);
    PutPose(&w, image.world_from_camera);
    w.Put(static_cast<uint8_t>(image.usable ? 1 : 0));
    const int n = image.features.size();
    VILC_CHECK(
        static_cast<int>(image.track.size()) == n && static_cast<int>(image.depth.size()) == n,
        "image '{}': one track and depth per keypoint", image.name);
    w.Put(static_cast<uint32_t>(n));
    for (int k = 0; k < n; ++k) {
      const Keypoint& kp = image.features.keypoints[k];
      for (double v : {kp.pixel.x(), kp.pixel.y(), kp.size, kp.orientation, kp.response}) {
        w.Put(v);
      }
      w.Put(static_cast<int32_t>(kp.octave));
      w.Put(static_cast<int32_t>(image.track[k]));
      w.Put(image.depth[k]);
    }
    if (n > 0) {
      const cv::Mat d = image.features.descriptors.isContinuous()
                            ? image.features.descriptors
                            : image.features.descriptors.clone();
      w.PutBytes(d.data, static_cast<size_t>(n) * kSiftDescriptorSize * sizeof(float));
    }
  }
  w.Put(static_cast<uint32_t>(map.tracks.size()));
  for (const Track& track : map.tracks) {
    w.Put(static_cast<uint8_t>(track.triangulated ? 1 : 0));
    for (int i = 0; i < 3; ++i) {
      w.Put(track.point_in_world[i]);
    }
    w.Put(track.mean_reprojection_px);
    w.PutBytes(track.color.data(), 3);
    w.Put(static_cast<uint32_t>(track.observations.size()));
    for (size_t k = 0; k < track.observations.size(); ++k) {
      w.Put(static_cast<int32_t>(track.observations[k].image));
      w.Put(static_cast<int32_t>(track.observations[k].keypoint));
      const bool inlier = k < track.inlier.size() && track.inlier[k];
      w.Put(static_cast<uint8_t>(inlier ? 1 : 0));
    }
  }
  return WriteFileAtomic(path, w.buffer());
}

StatusOr<FeatureMap> LoadFeatureMap(const std::string& path) {
  StatusOr<std::string> data = ReadTextFile(path);
  if (!data.ok()) {
    return data.status();
  }
  Reader r(*data);
  char magic[8];
  if (!r.GetBytes(magic, sizeof(magic)) || std::memcmp(magic, kMagic, sizeof(magic)) != 0) {
    return ParseError("'{}' is not a vilc map file (bad magic)", path);
  }
  uint32_t version = 0;
  if (!r.Get(&version)) {
    return Truncated(path, r, "the version");
  }
  if (version != kFeatureMapVersion) {
    return ParseError("map file '{}' has format version {}, this build reads version {}", path,
                      version, kFeatureMapVersion);
  }
  FeatureMap map;
  int32_t width = 0;
  int32_t height = 0;
  IntrinsicsVector intrinsics;
  bool ok = r.Get(&width) && r.Get(&height);
  for (int i = 0; i < kNumIntrinsics && ok; ++i) {
    ok = r.Get(&intrinsics[i]);
  }
  uint8_t method = 0;
  ok = ok && r.Get(&method);
  if (!ok) {
    return Truncated(path, r, "the camera");
  }
  map.camera.width = width;
  map.camera.height = height;
  map.camera.SetIntrinsics(intrinsics);
  if (Status s = map.camera.Validate(); !s.ok()) {
    return ParseError("map file '{}': invalid camera: {}", path, s.message());
  }
  if (method > static_cast<uint8_t>(TriangulationMethod::kStrong)) {
    return ParseError("map file '{}': unknown triangulation method {}", path, method);
  }
  map.method = static_cast<TriangulationMethod>(method);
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
  const uint32_t num_tracks = map.tracks.size();
  if (!r.AtEnd()) {
    return ParseError("map file '{}': {} unexpected bytes after the tracks", path,
                      data->size() - r.offset());
  }
  for (const ReferenceImage& image : map.images) {
    for (int t : image.track) {
      if (t < -1 || t >= static_cast<int>(num_tracks)) {
        return ParseError("map file '{}': image '{}' refers to track {} of {}", path, image.name, t,
                          num_tracks);
      }
    }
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
