#pragma once

// Offscreen rendering of a Scene through a vilc CameraModel, on the CPU with
// OSMesa (Mesa's llvmpipe), legacy fixed-function OpenGL.
//
// Projection. The GL projection matrix reproduces CameraModel::Project
// exactly for the undistorted camera. The modelview matrix is camera_from_world
// in the OpenCV camera frame (x right, y down, z forward), so a point has
// camera coordinates (X, Y, Z) and we want clip coordinates with w = Z and
//
//   x_ndc = 2 (u + 1/2) / W - 1,  u = fx X/Z + skew Y/Z + cx
//   y_ndc = 2 (v + 1/2) / H - 1,  v = fy Y/Z + cy
//
// because GL's viewport puts the centre of window pixel i at i + 1/2 while
// the camera model puts the centre of pixel u at u (camera_model.h: the
// centre of the top-left pixel is (0, 0)). Hence
//
//       [ 2 fx/W   2 skew/W   2 (cx + 1/2)/W - 1    0 ]
//   P = [   0       2 fy/H    2 (cy + 1/2)/H - 1    0 ]
//       [   0         0         (f + n)/(f - n)   -2 f n/(f - n) ]
//       [   0         0               1             0 ]
//
// with near and far planes n, f: z_ndc = A + B / Z maps [n, f] to [-1, 1].
// GL window row j then holds image row v = j. OpenGL stores row j = 0 first
// in memory, so the framebuffer read in memory order is the image with rows
// top-down; equivalently, compared with the usual GL camera (y up, looking
// along -z), the image is flipped vertically and no row copy is needed.
// Triangles are not culled, so the flip does not matter for winding.
//
// Depth. The depth buffer holds d = (z_ndc + 1) / 2; the renderer inverts it
// to the metric camera depth Z = 2 f n / ((f + n) - (2 d - 1)(f - n))
// (z_camera, the distance along the optical axis, not the ray length).
// Pixels that hit nothing have depth 0.
//
// Lens distortion. With distortion, the scene is first rendered through the
// ideal pinhole camera (same fx, fy, skew) on a canvas enlarged so that it
// covers every ray of the distorted image; then every output pixel (u, v) is
// unprojected with CameraModel::Unproject (Newton undistortion) to the ray
// (x, y, 1), projected with the ideal camera, and the ideal image is sampled
// there with bilinear interpolation. We do not use cv::remap: it quantises
// the sampling position to 1/32 pixel, a visible fraction of the 0.05 px
// accuracy this renderer promises. The depth image interpolates 1/Z, which is
// affine in the pixel coordinates over a plane and therefore exact on planar
// surfaces; across a depth edge (neighbours differing by more than 1 %, or a
// miss) the nearest ideal pixel is used instead.
//
// Texturing: mipmaps built on the CPU (2x2 box filter), trilinear filtering,
// anisotropic filtering when GL_EXT_texture_filter_anisotropic exists.
// Unlit textures modulated by a per-face shade (scene.h), so an image is a
// pure function of the pose, the scene and the sensor options.
//
// Sensor model, applied after distortion: I = gain * I_rendered + N(0, sigma^2),
// rounded and clamped to [0, 255], with the noise from a seeded generator
// (ApplySensor; motion blur averages several noise-free renders first).
//
// Scene changes. Render() can move named objects rigidly (an object moved
// between the reference run and a later run) without re-uploading textures:
// the moved object is tessellated again at its new pose, so its faces are
// shaded for their new orientation, exactly as if the scene file placed it there.
//
// One Renderer owns one OSMesa context and makes it current in Render(); use
// one Renderer per thread.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vilc/camera/camera_model.h"
#include "vilc/geometry/se3.h"
#include "vilc/sim/scene.h"
#include "vilc/util/status.h"

namespace vilc {

struct RendererOptions {
  double near_plane = 0.05;  // m
  double far_plane = 50.0;   // m
  // Anisotropic filtering level, used when the extension exists; 1 disables.
  double max_anisotropy = 16.0;
  // The ideal canvas of a distorted camera is at most this many times the
  // image size along each axis (strong barrel distortion would need more).
  double max_canvas_scale = 2.0;
  // Render() fails when fewer pixels than this hit geometry.
  double min_hit_fraction = 0.01;
  // ... and warns when fewer than this do.
  double warn_hit_fraction = 0.95;

  Status Validate() const;
};

struct SensorOptions {
  double gain = 1.0;         // exposure x gain factor on the rendered intensity
  double noise_sigma = 0.0;  // Gaussian pixel noise, grey levels
  uint64_t noise_seed = 0;
  bool monochrome = true;  // CV_8UC1 (the Photonfocus DR1 is monochrome) or CV_8UC3 RGB

  Status Validate() const;
};

// Moves object `object` rigidly: its vertices p (world) become
// moved_from_original * p. MoveAboutOrigin builds the usual case, a
// translation and a rotation about the object's own origin.
struct ObjectMove {
  std::string object;
  Pose moved_from_original = Pose::Identity();
};
ObjectMove MoveAboutOrigin(const SceneObject& object, const Eigen::Vector3d& translation,
                           const Eigen::Vector3d& rotation_vector);

// Wall-clock time of the stages of one Render() call, seconds.
struct RenderTiming {
  double draw = 0.0;      // GL draw + glFinish + depth read-back
  double readback = 0.0;  // colour conversion and depth linearisation
  double distort = 0.0;   // lens-distortion resampling (0 without distortion)
  double sensor = 0.0;    // grey conversion, gain and noise
};

struct RenderResult {
  // kOk; kFailedPrecondition if the camera is inside an object or sees (almost)
  // nothing; kInvalidArgument for bad options or pose. The images are filled
  // whenever rendering ran, also when the status is not ok.
  Status status;
  cv::Mat image;              // CV_8UC1 or CV_8UC3 (RGB), camera.height x camera.width
  cv::Mat depth;              // CV_32FC1, Z in metres, 0 where no geometry
  double hit_fraction = 0.0;  // pixels with geometry / all pixels
  std::vector<std::string> warnings;
  RenderTiming timing;
};

class Renderer {
 public:
  // Generates or loads every texture and uploads the scene. Fails on invalid
  // options, camera or scene, unreadable textures, or no OSMesa context.
  static StatusOr<std::unique_ptr<Renderer>> Create(const Scene& scene, const CameraModel& camera,
                                                    const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // `moves` name objects of the scene (an unknown name is kInvalidArgument).
  RenderResult Render(const Pose& world_from_camera, const SensorOptions& sensor = {},
                      const std::vector<ObjectMove>& moves = {}) const;

  const CameraModel& camera() const;
  // The undistorted camera of the GL canvas (equal to camera() without distortion).
  const CameraModel& canvas_camera() const;
  bool anisotropic() const;

  struct Impl;

 private:
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The sensor model on a rendered image (CV_8U or CV_32F, 1 or 3 channels,
// grey levels 0-255): gain, noise, rounding to CV_8U. Colour input becomes
// grey when sensor.monochrome is set. Throws ContractViolation on invalid
// options (call Validate first).
cv::Mat ApplySensor(const cv::Mat& rendered, const SensorOptions& sensor);

// The 4x4 GL projection matrix P above for an undistorted camera (Eigen's
// column-major storage is the memory layout glLoadMatrixd expects).
Eigen::Matrix4d GlProjectionMatrix(const CameraModel& camera, double near_plane, double far_plane);
// Z from a depth-buffer value d in [0, 1).
double LinearizeDepth(double d, double near_plane, double far_plane);

}  // namespace vilc
