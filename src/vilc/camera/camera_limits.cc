#include "vilc/camera/camera_limits.h"

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "vilc/camera/camera_model.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/yaml_load.h"

namespace vilc {
namespace {

bool Positive(double value) { return std::isfinite(value) && value > 0.0; }

StatusOr<double> ReadNumber(const YAML::Node& root, const char* key, const std::string& source) {
  const YAML::Node node = root[key];
  double value = 0.0;
  if (!node) {
    return ParseError("{}: missing key '{}'", source, key);
  }
  if (!YAML::convert<double>::decode(node, value) || !std::isfinite(value)) {
    return ParseError("{}: '{}' must be a finite number", source, key);
  }
  return value;
}

StatusOr<std::vector<double>> ReadPair(const YAML::Node& root, const char* key,
                                       const std::string& source) {
  const YAML::Node node = root[key];
  if (!node) {
    return ParseError("{}: missing key '{}'", source, key);
  }
  if (!node.IsSequence() || node.size() != 2) {
    return ParseError("{}: '{}' must be a list of two numbers [horizontal, vertical]", source, key);
  }
  std::vector<double> values;
  for (const YAML::Node& item : node) {
    double value = 0.0;
    if (!YAML::convert<double>::decode(item, value) || !std::isfinite(value)) {
      return ParseError("{}: '{}' must be a list of two numbers", source, key);
    }
    values.push_back(value);
  }
  return values;
}

bool IsWholeNumber(double value) { return value == std::floor(value); }

Status CheckSpecRange(const SpecRange& range, double value) {
  if (!(value >= range.low && value <= range.high)) {
    return InvalidArgument("{} = {} {} is outside the accepted range [{}, {}] {}", range.key, value,
                           range.unit, range.low, range.high, range.unit);
  }
  return Status::Ok();
}

// The plausibility ranges, after the sign checks of Validate().
Status CheckSpecRanges(const CameraSpec& spec) {
  if (spec.width_px > kMaxImageSide || spec.height_px > kMaxImageSide) {
    return InvalidArgument("resolution {}x{} is outside the accepted range [1, {}] px a side",
                           spec.width_px, spec.height_px, kMaxImageSide);
  }
  for (const auto& [range, value] : {std::pair{kPixelSizeRange, spec.pixel_size},
                                     {kFocalLengthRange, spec.focal_length},
                                     {kBandwidthRange, spec.bandwidth},
                                     {kBitsPerPixelRange, static_cast<double>(spec.bits_per_pixel)},
                                     {kExposureRange, spec.exposure},
                                     {kWorkingDistanceRange, spec.working_distance}}) {
    if (Status s = CheckSpecRange(range, value); !s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

// A whole number within [low, high], checked before the conversion to int.
StatusOr<int> WholeNumber(double value, double low, double high, const char* key,
                          const std::string& source) {
  if (!IsWholeNumber(value) || !(value >= low && value <= high)) {
    return ParseError("{}: '{}' = {} must be a whole number in [{}, {}]", source, key, value, low,
                      high);
  }
  return static_cast<int>(value);
}

}  // namespace

Status CameraSpec::Validate() const {
  if (width_px <= 0 || height_px <= 0) {
    return InvalidArgument("resolution must be positive, got {}x{}", width_px, height_px);
  }
  if (!Positive(pixel_size)) {
    return InvalidArgument("pixel_size must be positive (m), got {}", pixel_size);
  }
  if (!Positive(sensor_width) || !Positive(sensor_height)) {
    return InvalidArgument("sensor_size must be positive (m), got {} x {}", sensor_width,
                           sensor_height);
  }
  if (!Positive(focal_length)) {
    return InvalidArgument("focal_length must be positive (m), got {}", focal_length);
  }
  if (!Positive(bandwidth)) {
    return InvalidArgument("bandwidth must be positive (bit/s), got {}", bandwidth);
  }
  if (bits_per_pixel <= 0) {
    return InvalidArgument("bits_per_pixel must be positive, got {}", bits_per_pixel);
  }
  if (!std::isfinite(exposure) || exposure < 0.0) {
    return InvalidArgument("exposure must be non-negative (s), got {}", exposure);
  }
  if (!std::isfinite(overlap) || overlap < 0.0 || overlap >= 1.0) {
    return InvalidArgument("overlap must be a fraction in [0, 1), got {}", overlap);
  }
  if (!Positive(working_distance)) {
    return InvalidArgument("working_distance must be positive (m), got {}", working_distance);
  }
  const double width = width_px * pixel_size;
  const double height = height_px * pixel_size;
  if (std::abs(sensor_width - width) > kSensorSizeTolerance * width ||
      std::abs(sensor_height - height) > kSensorSizeTolerance * height) {
    return InvalidArgument(
        "sensor_size {} x {} m disagrees with resolution * pixel_size = {} x {} m (more than {} "
        "%)",
        sensor_width, sensor_height, width, height, 100.0 * kSensorSizeTolerance);
  }
  return CheckSpecRanges(*this);
}

CameraLimits ComputeCameraLimits(const CameraSpec& spec) {
  const Status valid = spec.Validate();
  VILC_CHECK(valid.ok(), "ComputeCameraLimits needs a valid spec: {}", valid.message());
  CameraLimits out;
  // Eq. 3.1 with du = dv = one pixel: on the sensor a pixel is pixel_size
  // long, and similar triangles scale it by p_z / f into the scene.
  out.min_translation_x = spec.working_distance / spec.focal_length * spec.pixel_size;
  out.min_translation_y = out.min_translation_x;  // square pixels
  // Eq. 3.2.
  out.fov_horizontal = 2.0 * std::atan(spec.sensor_width / (2.0 * spec.focal_length));
  out.fov_vertical = 2.0 * std::atan(spec.sensor_height / (2.0 * spec.focal_length));
  // Eq. 3.3: the field of view shared evenly among the pixels of a row (the
  // average pixel angle; on the optical axis a pixel subtends more).
  out.min_angle = out.fov_horizontal / spec.width_px;
  out.min_angle_vertical = out.fov_vertical / spec.height_px;
  // Eq. 3.4: exposure and read-out in sequence, the read-out limited by
  // the interface (no on-camera buffering or overlapping exposure).
  const double bits_per_frame =
      static_cast<double>(spec.width_px) * spec.height_px * spec.bits_per_pixel;
  out.transfer_time = bits_per_frame / spec.bandwidth;
  out.max_frame_rate = 1.0 / (spec.exposure + out.transfer_time);
  // Eq. 3.5: per frame the view may turn by (1 - overlap) of the FoV.
  out.max_rotation_speed_horizontal =
      out.fov_horizontal * out.max_frame_rate * (1.0 - spec.overlap);
  out.max_rotation_speed_vertical = out.fov_vertical * out.max_frame_rate * (1.0 - spec.overlap);
  // Motion blur: a ray at angle theta from the axis hits u = f tan(theta),
  // so one pixel spans d(theta) = pixel_size / f * cos^2(theta); on the axis
  // exactly atan(pixel_size / f) for the pixel centred there.
  out.pixel_angle_center = std::atan(spec.pixel_size / spec.focal_length);
  const double border = out.fov_horizontal / 2.0;
  out.pixel_angle_border =
      spec.pixel_size / spec.focal_length * std::cos(border) * std::cos(border);
  // Validate() keeps the exposure at 1 us or more, so the speeds are finite.
  out.max_blur_free_speed_center = out.pixel_angle_center / spec.exposure;
  out.max_blur_free_speed_border = out.pixel_angle_border / spec.exposure;
  return out;
}

StatusOr<CameraSpec> ParseCameraSpec(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return ParseError("{}: malformed YAML: {}", source, e.what());
  }
  if (Status s = CheckNoDuplicateKeys(root, source); !s.ok()) {
    return s;
  }
  if (!root.IsMap()) {
    return ParseError("{}: a camera spec must be a YAML mapping", source);
  }
  CameraSpec spec;
  StatusOr<std::string> name = ReadYamlString(root, "name", source);
  StatusOr<std::string> interface = ReadYamlString(root, "interface", source);
  if (!name.ok() || !interface.ok()) {
    return !name.ok() ? name.status() : interface.status();
  }
  spec.name = *name;
  spec.interface = *interface;
  StatusOr<std::vector<double>> resolution = ReadPair(root, "resolution", source);
  if (!resolution.ok()) {
    return resolution.status();
  }
  if (!IsWholeNumber((*resolution)[0]) || !IsWholeNumber((*resolution)[1])) {
    return ParseError("{}: 'resolution' must be whole pixels", source);
  }
  StatusOr<int> width = WholeNumber((*resolution)[0], 0, kMaxImageSide, "resolution", source);
  StatusOr<int> height = WholeNumber((*resolution)[1], 0, kMaxImageSide, "resolution", source);
  if (!width.ok() || !height.ok()) {
    return !width.ok() ? width.status() : height.status();
  }
  spec.width_px = *width;
  spec.height_px = *height;
  StatusOr<std::vector<double>> sensor = ReadPair(root, "sensor_size", source);
  if (!sensor.ok()) {
    return sensor.status();
  }
  spec.sensor_width = (*sensor)[0];
  spec.sensor_height = (*sensor)[1];
  struct Field {
    const char* key;
    double* value;
  };
  double bits = 0.0;
  for (const Field& field :
       {Field{"pixel_size", &spec.pixel_size}, Field{"focal_length", &spec.focal_length},
        Field{"bandwidth", &spec.bandwidth}, Field{"bits_per_pixel", &bits},
        Field{"exposure", &spec.exposure}, Field{"overlap", &spec.overlap},
        Field{"working_distance", &spec.working_distance}}) {
    StatusOr<double> value = ReadNumber(root, field.key, source);
    if (!value.ok()) {
      return value.status();
    }
    *field.value = *value;
  }
  if (!IsWholeNumber(bits)) {
    return ParseError("{}: 'bits_per_pixel' must be a whole number", source);
  }
  StatusOr<int> bits_per_pixel =
      WholeNumber(bits, 0, kBitsPerPixelRange.high, "bits_per_pixel", source);
  if (!bits_per_pixel.ok()) {
    return bits_per_pixel.status();
  }
  spec.bits_per_pixel = *bits_per_pixel;
  if (Status s = spec.Validate(); !s.ok()) {
    return ParseError("{}: {}", source, s.message());
  }
  return spec;
}

StatusOr<CameraSpec> ReadCameraSpec(const std::string& path) {
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  return ParseCameraSpec(*text, path);
}

}  // namespace vilc
