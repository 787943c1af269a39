#include "vilc/sim/renderer.h"

#include <GL/osmesa.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/sim/random.h"

#ifndef GL_TEXTURE_MAX_ANISOTROPY_EXT
#define GL_TEXTURE_MAX_ANISOTROPY_EXT 0x84FE
#endif
#ifndef GL_MAX_TEXTURE_MAX_ANISOTROPY_EXT
#define GL_MAX_TEXTURE_MAX_ANISOTROPY_EXT 0x84FF
#endif

namespace vilc {
namespace {

// GL's viewport and texture size limit on llvmpipe is 16384.
constexpr int kMaxCanvasSize = 16384;
// Neighbouring ideal depths differing by more than this ratio are a depth
// edge: the distorted depth takes the nearest one instead of interpolating.
constexpr double kDepthEdgeRatio = 1.01;
// Largest deviation of a camera pose or object move from a rigid transform.
constexpr double kCameraPoseTolerance = 1e-6;

struct GpuObject {
  GLuint texture = 0;
  std::vector<float> positions;  // x y z per vertex
  std::vector<float> texcoords;  // s t
  std::vector<float> colours;    // r g b (the shade, grey)
};

// Mip level k is level k - 1 reduced by a 2x2 box filter (INTER_AREA), down
// to 1x1. Built on the CPU so the result does not depend on the GL driver.
void UploadMipmaps(const cv::Mat& rgb) {
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  cv::Mat level = rgb.isContinuous() ? rgb : rgb.clone();
  for (int k = 0;; ++k) {
    glTexImage2D(GL_TEXTURE_2D, k, GL_RGB8, level.cols, level.rows, 0, GL_RGB, GL_UNSIGNED_BYTE,
                 level.data);
    if (level.cols == 1 && level.rows == 1) {
      break;
    }
    cv::Mat next;
    cv::resize(level, next, cv::Size(std::max(1, level.cols / 2), std::max(1, level.rows / 2)), 0,
               0, cv::INTER_AREA);
    level = next;
  }
}

void FillVertexArrays(const Mesh& mesh, GpuObject* gpu) {
  gpu->positions.clear();
  gpu->texcoords.clear();
  gpu->colours.clear();
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    gpu->positions.insert(gpu->positions.end(), mesh.positions[i].data(),
                          mesh.positions[i].data() + 3);
    gpu->texcoords.insert(gpu->texcoords.end(), mesh.texcoords[i].data(),
                          mesh.texcoords[i].data() + 2);
    gpu->colours.insert(gpu->colours.end(), 3, std::min(mesh.shades[i], 1.0F));
  }
}

// SplitMix64 of (seed, row): independent, well-mixed seeds for neighbouring rows.
uint64_t RowSeed(uint64_t seed, int row) {
  uint64_t x = seed + 0x9E3779B97F4A7C15ULL * (static_cast<uint64_t>(row) + 1);
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

struct Renderer::Impl {
  Scene scene;
  CameraModel camera;
  CameraModel canvas;  // ideal pinhole camera of the GL framebuffer
  RendererOptions options;
  bool distorted = false;
  bool anisotropic = false;
  // For every output pixel, where to sample the canvas (-1: outside).
  cv::Mat map_x;  // CV_32FC1
  cv::Mat map_y;
  OSMesaContext context = nullptr;
  mutable std::vector<uint8_t> framebuffer;  // RGBA, canvas.height x canvas.width
  mutable std::vector<float> depth_buffer;
  std::vector<GpuObject> objects;

  ~Impl() {
    if (context != nullptr) {
      OSMesaDestroyContext(context);
    }
  }

  bool MakeCurrent() const {
    return OSMesaMakeCurrent(context, framebuffer.data(), GL_UNSIGNED_BYTE, canvas.width,
                             canvas.height) == GL_TRUE;
  }
  Status ComputeCanvas();
  Status Upload();
  void Draw(const Pose& world_from_camera, const std::vector<const Pose*>& moves) const;
  void Resample(const cv::Mat& ideal_rgb, const cv::Mat& ideal_depth, cv::Mat* rgb,
                cv::Mat* depth) const;
  // The steps of Render().
  Status ResolveMoves(const std::vector<ObjectMove>& moves,
                      std::vector<const Pose*>* object_moves) const;
  void ReadBack(cv::Mat* ideal_rgb, cv::Mat* ideal_depth) const;
  void CheckView(const Pose& world_from_camera, RenderResult* result) const;
};

Status RendererOptions::Validate() const {
  if (!(near_plane > 0.0 && far_plane > near_plane && std::isfinite(far_plane))) {
    return InvalidArgument(
        "near_plane and far_plane must satisfy 0 < near < far < inf, got {} and {}", near_plane,
        far_plane);
  }
  for (const auto& [value, field] :
       {std::pair{max_anisotropy, "max_anisotropy"}, {max_canvas_scale, "max_canvas_scale"}}) {
    if (!(value >= 1.0)) {
      return InvalidArgument("{} must be >= 1, got {}", field, value);
    }
  }
  if (!(min_hit_fraction >= 0.0 && min_hit_fraction <= warn_hit_fraction &&
        warn_hit_fraction <= 1.0)) {
    return InvalidArgument(
        "min_hit_fraction and warn_hit_fraction must satisfy 0 <= min <= warn <= 1, got {} and {}",
        min_hit_fraction, warn_hit_fraction);
  }
  return Status::Ok();
}

Status SensorOptions::Validate() const {
  if (!(gain > 0.0 && std::isfinite(gain))) {
    return InvalidArgument("sensor gain must be positive and finite, got {}", gain);
  }
  if (!(noise_sigma >= 0.0 && std::isfinite(noise_sigma))) {
    return InvalidArgument("sensor noise_sigma must be finite and >= 0, got {}", noise_sigma);
  }
  return Status::Ok();
}

Eigen::Matrix4d GlProjectionMatrix(const CameraModel& camera, double near_plane, double far_plane) {
  const double W = camera.width;
  const double H = camera.height;
  const double n = near_plane;
  const double f = far_plane;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * camera.fx / W;
  P(0, 1) = 2.0 * camera.skew / W;
  P(0, 2) = 2.0 * (camera.cx + 0.5) / W - 1.0;
  P(1, 1) = 2.0 * camera.fy / H;
  P(1, 2) = 2.0 * (camera.cy + 0.5) / H - 1.0;
  P(2, 2) = (f + n) / (f - n);
  P(2, 3) = -2.0 * f * n / (f - n);
  P(3, 2) = 1.0;
  return P;
}

double LinearizeDepth(double d, double near_plane, double far_plane) {
  const double n = near_plane;
  const double f = far_plane;
  return 2.0 * f * n / ((f + n) - (2.0 * d - 1.0) * (f - n));
}

// The canvas must contain the ideal pixel of every distorted pixel. Its
// bounding box is found from the image border, where the extreme rays are
// for barrel and pincushion distortion alike, plus a coarse interior grid.
Status Renderer::Impl::ComputeCanvas() {
  canvas = camera.Undistorted();
  distorted = !camera.distortion.IsZero();
  if (!distorted) {
    return Status::Ok();
  }
  const CameraModel ideal = camera.Undistorted();
  map_x.create(camera.height, camera.width, CV_32FC1);
  map_y.create(camera.height, camera.width, CV_32FC1);
  double min_u = 0.0;
  double min_v = 0.0;
  double max_u = camera.width - 1.0;
  double max_v = camera.height - 1.0;
  int failed = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const StatusOr<Eigen::Vector3d> ray = camera.Unproject(Eigen::Vector2d(u, v));
      if (!ray.ok()) {
        map_x.at<float>(v, u) = std::numeric_limits<float>::quiet_NaN();
        ++failed;
        continue;
      }
      const Eigen::Vector2d p = *ideal.Project(*ray);
      map_x.at<float>(v, u) = static_cast<float>(p.x());
      map_y.at<float>(v, u) = static_cast<float>(p.y());
      min_u = std::min(min_u, p.x());
      max_u = std::max(max_u, p.x());
      min_v = std::min(min_v, p.y());
      max_v = std::max(max_v, p.y());
    }
  }
  if (failed > 0) {
    return InvalidArgument("lens distortion cannot be inverted at {} of {} pixels", failed,
                           camera.width * camera.height);
  }
  // Two pixels of margin for the bilinear footprint; limited by max_canvas_scale.
  const double max_pad_u = 0.5 * (options.max_canvas_scale - 1.0) * camera.width;
  const double max_pad_v = 0.5 * (options.max_canvas_scale - 1.0) * camera.height;
  const int left = static_cast<int>(std::ceil(std::min(-min_u + 2.0, max_pad_u)));
  const int right =
      static_cast<int>(std::ceil(std::min(max_u - (camera.width - 1) + 2.0, max_pad_u)));
  const int top = static_cast<int>(std::ceil(std::min(-min_v + 2.0, max_pad_v)));
  const int bottom =
      static_cast<int>(std::ceil(std::min(max_v - (camera.height - 1) + 2.0, max_pad_v)));
  canvas.width = camera.width + left + right;
  canvas.height = camera.height + top + bottom;
  canvas.cx = camera.cx + left;
  canvas.cy = camera.cy + top;
  map_x += static_cast<double>(left);
  map_y += static_cast<double>(top);
  return Status::Ok();
}

Status Renderer::Impl::Upload() {
  const char* extensions = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));
  anisotropic = options.max_anisotropy > 1.0 && extensions != nullptr &&
                std::strstr(extensions, "GL_EXT_texture_filter_anisotropic") != nullptr;
  GLfloat max_supported = 1.0F;
  if (anisotropic) {
    glGetFloatv(GL_MAX_TEXTURE_MAX_ANISOTROPY_EXT, &max_supported);
  }
  // Texture images are generated (or read) in parallel: each depends only on
  // its own spec and seed. The GL upload stays on this thread.
  const size_t n = scene.objects.size();
  std::vector<cv::Mat> images(n);
  std::vector<Status> statuses(n, Status::Ok());
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) {
      StatusOr<cv::Mat> image = LoadTextureImage(scene.objects[k].texture);
      if (image.ok()) {
        images[k] = *image;
      } else {
        statuses[k] = image.status();
      }
    }
  });
  for (size_t k = 0; k < n; ++k) {
    const SceneObject& object = scene.objects[k];
    if (!statuses[k].ok()) {
      return Status(statuses[k].code(),
                    fmt::format("object '{}': {}", object.name, statuses[k].message()));
    }
    const cv::Mat* image = &images[k];
    GpuObject gpu;
    glGenTextures(1, &gpu.texture);
    glBindTexture(GL_TEXTURE_2D, gpu.texture);
    UploadMipmaps(*image);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    if (anisotropic) {
      glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY_EXT,
                      std::min(static_cast<GLfloat>(options.max_anisotropy), max_supported));
    }
    FillVertexArrays(TessellateObject(object), &gpu);
    objects.push_back(std::move(gpu));
  }
  if (const GLenum error = glGetError(); error != GL_NO_ERROR) {
    return {StatusCode::kFailedPrecondition,
            fmt::format("OpenGL error 0x{:x} while uploading the scene", error)};
  }
  return Status::Ok();
}

// `moves[k]` is null or the world-frame transform of object k.
void Renderer::Impl::Draw(const Pose& world_from_camera,
                          const std::vector<const Pose*>& moves) const {
  glViewport(0, 0, canvas.width, canvas.height);
  glClearColor(0.0F, 0.0F, 0.0F, 1.0F);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  glDisable(GL_LIGHTING);
  glDisable(GL_DITHER);
  glEnable(GL_TEXTURE_2D);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
  glHint(GL_PERSPECTIVE_CORRECTION_HINT, GL_NICEST);

  const Eigen::Matrix4d P = GlProjectionMatrix(canvas, options.near_plane, options.far_plane);
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixd(P.data());
  const Eigen::Matrix4d camera_from_world = world_from_camera.inverse().matrix();
  glMatrixMode(GL_MODELVIEW);
  glLoadMatrixd(camera_from_world.data());

  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_TEXTURE_COORD_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  GpuObject moved;  // vertex arrays of a moved object, re-tessellated
  for (size_t k = 0; k < objects.size(); ++k) {
    const GpuObject* object_arrays = &objects[k];
    if (moves[k] != nullptr) {
      SceneObject at_new_pose = scene.objects[k];
      at_new_pose.world_from_object = *moves[k] * at_new_pose.world_from_object;
      FillVertexArrays(TessellateObject(at_new_pose), &moved);
      moved.texture = objects[k].texture;
      object_arrays = &moved;
    }
    const GpuObject& object = *object_arrays;
    glBindTexture(GL_TEXTURE_2D, object.texture);
    glVertexPointer(3, GL_FLOAT, 0, object.positions.data());
    glTexCoordPointer(2, GL_FLOAT, 0, object.texcoords.data());
    glColorPointer(3, GL_FLOAT, 0, object.colours.data());
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(object.positions.size() / 3));
  }
  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_TEXTURE_COORD_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
  glFinish();
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, canvas.width, canvas.height, GL_DEPTH_COMPONENT, GL_FLOAT,
               depth_buffer.data());
}

// Bilinear sampling of the ideal image at the undistortion map (see the
// header for why not cv::remap, and why 1/Z for the depth).
void Renderer::Impl::Resample(const cv::Mat& ideal_rgb, const cv::Mat& ideal_depth, cv::Mat* rgb,
                              cv::Mat* depth) const {
  *rgb = cv::Mat::zeros(camera.height, camera.width, CV_8UC3);
  *depth = cv::Mat::zeros(camera.height, camera.width, CV_32FC1);
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const double x = map_x.at<float>(v, u);
      const double y = map_y.at<float>(v, u);
      const int x0 = static_cast<int>(std::floor(x));
      const int y0 = static_cast<int>(std::floor(y));
      if (x0 < 0 || y0 < 0 || x0 + 1 >= canvas.width || y0 + 1 >= canvas.height) {
        continue;
      }
      const double ax = x - x0;
      const double ay = y - y0;
      const double w[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
      const int xs[4] = {x0, x0 + 1, x0, x0 + 1};
      const int ys[4] = {y0, y0, y0 + 1, y0 + 1};
      cv::Vec3d colour(0, 0, 0);
      double inverse_depth = 0.0;
      double z_min = std::numeric_limits<double>::infinity();
      double z_max = 0.0;
      for (int k = 0; k < 4; ++k) {
        colour += w[k] * cv::Vec3d(ideal_rgb.at<cv::Vec3b>(ys[k], xs[k]));
        const double z = ideal_depth.at<float>(ys[k], xs[k]);
        z_min = std::min(z_min, z);
        z_max = std::max(z_max, z);
        inverse_depth += z > 0.0 ? w[k] / z : 0.0;
      }
      (*rgb).at<cv::Vec3b>(v, u) =
          cv::Vec3b(cv::saturate_cast<uint8_t>(colour[0]), cv::saturate_cast<uint8_t>(colour[1]),
                    cv::saturate_cast<uint8_t>(colour[2]));
      if (z_min > 0.0 && z_max <= kDepthEdgeRatio * z_min) {
        depth->at<float>(v, u) = static_cast<float>(1.0 / inverse_depth);
      } else {
        const int xn = static_cast<int>(std::lround(x));
        const int yn = static_cast<int>(std::lround(y));
        depth->at<float>(v, u) = ideal_depth.at<float>(yn, xn);
      }
    }
  }
}

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::~Renderer() = default;

StatusOr<std::unique_ptr<Renderer>> Renderer::Create(const Scene& scene, const CameraModel& camera,
                                                     const RendererOptions& options) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = camera.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = scene.Validate(); !s.ok()) {
    return s;
  }
  auto impl = std::make_unique<Impl>();
  impl->scene = scene;
  impl->camera = camera;
  impl->options = options;
  if (Status s = impl->ComputeCanvas(); !s.ok()) {
    return s;
  }
  if (impl->canvas.width > kMaxCanvasSize || impl->canvas.height > kMaxCanvasSize) {
    return InvalidArgument("render canvas {}x{} exceeds {} pixels", impl->canvas.width,
                           impl->canvas.height, kMaxCanvasSize);
  }
  // 24-bit depth: at Z = 2 m with near = 0.05 m the quantisation step of
  // Z is Z^2 / near * 2^-24 = 5e-6 m, i.e. 2.4e-6 relative.
  const int attributes[] = {OSMESA_FORMAT,
                            OSMESA_RGBA,
                            OSMESA_DEPTH_BITS,
                            24,
                            OSMESA_STENCIL_BITS,
                            0,
                            OSMESA_PROFILE,
                            OSMESA_COMPAT_PROFILE,
                            0};
  impl->context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (impl->context == nullptr) {
    return Status(StatusCode::kFailedPrecondition, "cannot create an OSMesa context");
  }
  const size_t pixels = static_cast<size_t>(impl->canvas.width) * impl->canvas.height;
  impl->framebuffer.assign(4 * pixels, 0);
  impl->depth_buffer.assign(pixels, 1.0F);
  if (!impl->MakeCurrent()) {
    return Status(StatusCode::kFailedPrecondition, "cannot make the OSMesa context current");
  }
  if (Status s = impl->Upload(); !s.ok()) {
    return s;
  }
  return std::unique_ptr<Renderer>(new Renderer(std::move(impl)));
}

const CameraModel& Renderer::camera() const { return impl_->camera; }
const CameraModel& Renderer::canvas_camera() const { return impl_->canvas; }
bool Renderer::anisotropic() const { return impl_->anisotropic; }

ObjectMove MoveAboutOrigin(const SceneObject& object, const Eigen::Vector3d& translation,
                           const Eigen::Vector3d& rotation_vector) {
  // p' = R (p - c) + c + t for the object's origin c.
  const Eigen::Vector3d c = object.world_from_object.translation();
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(rotation_vector.norm(), rotation_vector.norm() > 0.0
                                                    ? rotation_vector.normalized()
                                                    : Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  return {object.name, MakePose(R, c + translation - R * c)};
}

cv::Mat ApplySensor(const cv::Mat& rendered, const SensorOptions& sensor) {
  const Status valid = sensor.Validate();
  VILC_CHECK(valid.ok(), "invalid sensor options: {}", valid.message());
  VILC_CHECK(rendered.depth() == CV_8U || rendered.depth() == CV_32F, "unsupported image depth {}",
             rendered.depth());
  VILC_CHECK(rendered.channels() == 1 || rendered.channels() == 3, "{} channels",
             rendered.channels());
  cv::Mat values;
  rendered.convertTo(values, CV_32F);
  if (sensor.monochrome && values.channels() == 3) {
    cv::cvtColor(values, values, cv::COLOR_RGB2GRAY);
  }
  cv::Mat image(values.size(), CV_8UC(values.channels()));
  // Rows in parallel, each with its own generator seeded from (seed, row):
  // the image does not depend on the thread count.
  const int width = values.cols * values.channels();
  cv::parallel_for_(cv::Range(0, values.rows), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      DeterministicRandom random(RowSeed(sensor.noise_seed, v));
      const float* in = values.ptr<float>(v);
      uint8_t* row = image.ptr<uint8_t>(v);
      for (int k = 0; k < width; ++k) {
        double value = sensor.gain * in[k];
        if (sensor.noise_sigma > 0.0) {
          value += sensor.noise_sigma * random.Normal();
        }
        row[k] = cv::saturate_cast<uint8_t>(value);
      }
    }
  });
  return image;
}

// The move of each scene object (nullptr = not moved), by object index.
Status Renderer::Impl::ResolveMoves(const std::vector<ObjectMove>& moves,
                                    std::vector<const Pose*>* object_moves) const {
  object_moves->assign(objects.size(), nullptr);
  for (const ObjectMove& move : moves) {
    const auto& scene_objects = scene.objects;
    const auto found = std::find_if(scene_objects.begin(), scene_objects.end(),
                                    [&](const SceneObject& o) { return o.name == move.object; });
    if (found == scene_objects.end()) {
      return InvalidArgument("cannot move object '{}': scene '{}' has no such object", move.object,
                             scene.name);
    }
    if (!IsValidPose(move.moved_from_original, kCameraPoseTolerance)) {
      return InvalidArgument("the move of object '{}' is not a rigid transform", move.object);
    }
    (*object_moves)[found - scene_objects.begin()] = &move.moved_from_original;
  }
  return Status::Ok();
}

// The ideal (canvas) image and depth from the framebuffer: RGBA -> RGB, and
// the window depth d in [0, 1) to metric Z by LinearizeDepth (0 where d = 1,
// no geometry). Memory row j is GL window row j, which the projection made
// image row j.
void Renderer::Impl::ReadBack(cv::Mat* ideal_rgb, cv::Mat* ideal_depth) const {
  const double n = options.near_plane;
  const double f = options.far_plane;
  const cv::Mat rgba(canvas.height, canvas.width, CV_8UC4, framebuffer.data());
  cv::cvtColor(rgba, *ideal_rgb, cv::COLOR_RGBA2RGB);
  *ideal_depth = cv::Mat(canvas.height, canvas.width, CV_32FC1);
  for (int j = 0; j < canvas.height; ++j) {
    const float* d = depth_buffer.data() + static_cast<size_t>(j) * canvas.width;
    float* z = ideal_depth->ptr<float>(j);
    for (int i = 0; i < canvas.width; ++i) {
      z[i] = d[i] < 1.0F ? static_cast<float>(LinearizeDepth(d[i], n, f)) : 0.0F;
    }
  }
}

// Bad views: inside a solid, or (almost) nothing in view.
void Renderer::Impl::CheckView(const Pose& world_from_camera, RenderResult* result) const {
  const Eigen::Vector3d centre = world_from_camera.translation();
  if (const SceneObject* inside = scene.FindContaining(centre)) {
    result->status =
        Status(StatusCode::kFailedPrecondition,
               fmt::format("camera at ({:.3f}, {:.3f}, {:.3f}) is inside object '{}' of scene '{}'",
                           centre.x(), centre.y(), centre.z(), inside->name, scene.name));
  } else if (result->hit_fraction < options.min_hit_fraction) {
    result->status =
        Status(StatusCode::kFailedPrecondition,
               fmt::format("the camera sees almost nothing: {:.2f} % of the pixels hit "
                           "geometry (minimum {:.2f} %)",
                           100.0 * result->hit_fraction, 100.0 * options.min_hit_fraction));
  } else if (result->hit_fraction < options.warn_hit_fraction) {
    result->warnings.push_back(
        fmt::format("only {:.1f} % of the pixels hit geometry", 100.0 * result->hit_fraction));
  }
}

RenderResult Renderer::Render(const Pose& world_from_camera, const SensorOptions& sensor,
                              const std::vector<ObjectMove>& moves) const {
  RenderResult result;
  if (Status s = sensor.Validate(); !s.ok()) {
    result.status = s;
    return result;
  }
  std::vector<const Pose*> object_moves;
  if (Status s = impl_->ResolveMoves(moves, &object_moves); !s.ok()) {
    result.status = s;
    return result;
  }
  if (!IsValidPose(world_from_camera, kCameraPoseTolerance)) {
    result.status = InvalidArgument("world_from_camera is not a rigid transform");
    return result;
  }
  if (!impl_->MakeCurrent()) {
    result.status =
        Status(StatusCode::kFailedPrecondition, "cannot make the OSMesa context current");
    return result;
  }
  auto start = std::chrono::steady_clock::now();
  impl_->Draw(world_from_camera, object_moves);
  result.timing.draw = SecondsSince(start);
  start = std::chrono::steady_clock::now();
  cv::Mat ideal_rgb;
  cv::Mat ideal_depth;
  impl_->ReadBack(&ideal_rgb, &ideal_depth);
  result.timing.readback = SecondsSince(start);
  start = std::chrono::steady_clock::now();
  cv::Mat rgb;
  if (impl_->distorted) {
    impl_->Resample(ideal_rgb, ideal_depth, &rgb, &result.depth);
    result.timing.distort = SecondsSince(start);
  } else {
    rgb = ideal_rgb;
    result.depth = ideal_depth;
  }
  result.hit_fraction = static_cast<double>(cv::countNonZero(result.depth)) /
                        static_cast<double>(result.depth.total());
  // Sensor: grey conversion, then I = gain * I + N(0, sigma^2), rounded.
  start = std::chrono::steady_clock::now();
  result.image = ApplySensor(rgb, sensor);
  result.timing.sensor = SecondsSince(start);
  impl_->CheckView(world_from_camera, &result);
  return result;
}

}  // namespace vilc
