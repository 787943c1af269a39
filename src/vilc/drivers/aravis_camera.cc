#include "vilc/drivers/aravis_camera.h"

#include <arv.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace vilc {
namespace {

// A GObject owned by one pointer (g_object_unref on release).
template <typename T>
struct GObjectUnref {
  void operator()(T* object) const {
    if (object != nullptr) {
      g_object_unref(object);
    }
  }
};
template <typename T>
using GPtr = std::unique_ptr<T, GObjectUnref<T>>;

// A GError filled by one aravis call.
class GErrorSlot {
 public:
  GErrorSlot() = default;
  GErrorSlot(const GErrorSlot&) = delete;
  GErrorSlot& operator=(const GErrorSlot&) = delete;
  ~GErrorSlot() { g_clear_error(&error_); }
  GError** out() {
    g_clear_error(&error_);
    return &error_;
  }
  bool failed() const { return error_ != nullptr; }
  std::string message() const { return error_ != nullptr ? error_->message : ""; }

 private:
  GError* error_ = nullptr;
};

// Frames in flight a Collect waits for beyond the run's own duration.
constexpr double kCollectMarginS = 2.0;
constexpr int64_t kNsPerS = 1'000'000'000;

std::string Str(const char* text) { return text != nullptr ? text : ""; }

const char* BufferStatusName(ArvBufferStatus status) {
  switch (status) {
    case ARV_BUFFER_STATUS_SUCCESS:
      return "ok";
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
      return "missing-packets";
    case ARV_BUFFER_STATUS_TIMEOUT:  // packets still missing when the frame was given up
      return "frame-timeout";
    case ARV_BUFFER_STATUS_SIZE_MISMATCH:
      return "size-mismatch";
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID:
      return "wrong-packet-id";
    case ARV_BUFFER_STATUS_ABORTED:
      return "aborted";
    case ARV_BUFFER_STATUS_FILLING:
      return "filling";
    default:
      return "corrupt";
  }
}

// The frame's pixels as 8-bit grey: Mono8 as is, wider mono formats (also
// packed) reduced to their 8 most significant bits, Bayer demosaiced then
// grey.
StatusOr<cv::Mat> GreyOf(ArvBuffer* buffer) {
  size_t size = 0;
  const void* data = arv_buffer_get_image_data(buffer, &size);
  const int width = arv_buffer_get_image_width(buffer);
  const int height = arv_buffer_get_image_height(buffer);
  const ArvPixelFormat format = arv_buffer_get_image_pixel_format(buffer);
  const size_t bits = ARV_PIXEL_FORMAT_BIT_PER_PIXEL(format);
  if (data == nullptr || width <= 0 || height <= 0 ||
      size < static_cast<size_t>(width) * static_cast<size_t>(height) * bits / 8) {
    return IoError("frame {}: {} bytes for {}x{} at {} bits", arv_buffer_get_frame_id(buffer), size,
                   width, height, bits);
  }
  void* pixels = const_cast<void*>(data);  // NOLINT(cppcoreguidelines-pro-type-const-cast)
  cv::Mat grey;
  switch (format) {
    case ARV_PIXEL_FORMAT_MONO_8:
      return cv::Mat(height, width, CV_8UC1, pixels).clone();
    case ARV_PIXEL_FORMAT_MONO_10:
    case ARV_PIXEL_FORMAT_MONO_12:
    case ARV_PIXEL_FORMAT_MONO_14:
    case ARV_PIXEL_FORMAT_MONO_16: {
      // Unpacked n-bit samples in 16-bit words: keep the top 8 of n bits.
      const int shift = format == ARV_PIXEL_FORMAT_MONO_16   ? 8
                        : format == ARV_PIXEL_FORMAT_MONO_14 ? 6
                        : format == ARV_PIXEL_FORMAT_MONO_12 ? 4
                                                             : 2;
      cv::Mat(height, width, CV_16UC1, pixels).convertTo(grey, CV_8U, 1.0 / (1 << shift));
      return grey;
    }
    case ARV_PIXEL_FORMAT_BAYER_RG_8:
      return BayerToGrey(cv::Mat(height, width, CV_8UC1, pixels), "RG");
    case ARV_PIXEL_FORMAT_BAYER_GR_8:
      return BayerToGrey(cv::Mat(height, width, CV_8UC1, pixels), "GR");
    case ARV_PIXEL_FORMAT_BAYER_GB_8:
      return BayerToGrey(cv::Mat(height, width, CV_8UC1, pixels), "GB");
    case ARV_PIXEL_FORMAT_BAYER_BG_8:
      return BayerToGrey(cv::Mat(height, width, CV_8UC1, pixels), "BG");
    default:
      if (IsPackedMono(format)) {
        return PackedMonoToGrey(static_cast<const uint8_t*>(data), size, width, height, format);
      }
      return InvalidArgument(
          "pixel format 0x{:08x} is not supported (Mono8, Mono10/12/14/16 and their packed "
          "forms, Bayer*8)",
          static_cast<uint32_t>(format));
  }
}

CameraDeviceInfo DeviceInfoAt(unsigned int index) {
  return {Str(arv_get_device_id(index)),      Str(arv_get_device_vendor(index)),
          Str(arv_get_device_model(index)),   Str(arv_get_device_serial_nbr(index)),
          Str(arv_get_device_address(index)), Str(arv_get_device_protocol(index))};
}

// The aravis name to open `device` by: the id of the listed camera whose id,
// serial or address it is; an address nobody listed is tried as it is.
StatusOr<CameraDeviceInfo> FindCamera(const std::string& device, bool fake) {
  if (fake) {
    arv_enable_interface("Fake");
  }
  // An IP address is opened as it is, without the discovery's broadcast wait.
  if (GInetAddress* address = g_inet_address_new_from_string(device.c_str())) {
    g_object_unref(address);
    return CameraDeviceInfo{device, "", "", "", device, "GigEVision"};
  }
  const std::vector<CameraDeviceInfo> cameras = ListCameras(fake);
  for (const CameraDeviceInfo& c : cameras) {
    if (device == c.id || device == c.serial || device == c.address) {
      return c;
    }
  }
  std::string seen;
  for (const CameraDeviceInfo& c : cameras) {
    seen +=
        fmt::format("{}{} (serial {}, {})", seen.empty() ? "" : ", ", c.id, c.serial, c.address);
  }
  return NotFound("camera '{}' not found; cameras found: {}", device, seen.empty() ? "none" : seen);
}

}  // namespace

cv::Mat BayerToGrey(const cv::Mat& mosaic, const std::string& pattern) {
  // OpenCV's COLOR_Bayer codes name the second and third pixels of the
  // second row, so PFNC RG (red at (0, 0)) is OpenCV's BG, and so on.
  const int code = pattern == "RG"   ? cv::COLOR_BayerBG2GRAY
                   : pattern == "GR" ? cv::COLOR_BayerGB2GRAY
                   : pattern == "GB" ? cv::COLOR_BayerGR2GRAY
                                     : cv::COLOR_BayerRG2GRAY;
  cv::Mat grey;
  cv::cvtColor(mosaic, grey, code);
  return grey;
}

bool IsPackedMono(uint32_t pixel_format) {
  return pixel_format == kMono10Packed || pixel_format == kMono12Packed ||
         pixel_format == kMono10p || pixel_format == kMono12p;
}

namespace {

// `count` bits of a little-endian bit stream from bit `first_bit` on.
uint32_t StreamBits(const uint8_t* data, size_t first_bit, int count) {
  uint32_t value = 0;
  for (int b = 0; b < count; ++b) {
    const size_t bit = first_bit + static_cast<size_t>(b);
    value |= static_cast<uint32_t>((data[bit / 8] >> (bit % 8)) & 1U) << b;
  }
  return value;
}

}  // namespace

StatusOr<cv::Mat> PackedMonoToGrey(const uint8_t* data, size_t size, int width, int height,
                                   uint32_t pixel_format) {
  if (!IsPackedMono(pixel_format) || width <= 0 || height <= 0) {
    return InvalidArgument("pixel format 0x{:08x} at {}x{} is not a packed mono format",
                           pixel_format, width, height);
  }
  const int depth = pixel_format == kMono10Packed || pixel_format == kMono10p ? 10 : 12;
  const size_t pixels = static_cast<size_t>(width) * static_cast<size_t>(height);
  const bool gige = pixel_format == kMono10Packed || pixel_format == kMono12Packed;
  // GigE Vision packs pairs into 3 bytes whatever the depth; PFNC packs bits.
  const size_t needed = gige ? (pixels + 1) / 2 * 3 : (pixels * depth + 7) / 8;
  if (data == nullptr || size < needed) {
    return IoError("{} bytes for {}x{} pixels of {} packed bits (need {})", size, width, height,
                   depth, needed);
  }
  cv::Mat grey(height, width, CV_8UC1);
  uint8_t* out = grey.ptr<uint8_t>();
  for (size_t i = 0; i < pixels; ++i) {
    if (gige) {
      // The high 8 bits of each pixel are a byte of their own.
      out[i] = data[i / 2 * 3 + (i % 2 == 0 ? 0 : 2)];
    } else {
      out[i] = static_cast<uint8_t>(StreamBits(data, i * depth, depth) >> (depth - 8));
    }
  }
  return grey;
}

// ---------------------------------------------------------------- listing

std::vector<CameraDeviceInfo> ListCameras(bool fake) {
  if (fake) {
    arv_enable_interface("Fake");
  }
  arv_update_device_list();
  std::vector<CameraDeviceInfo> cameras;
  for (unsigned int i = 0; i < arv_get_n_devices(); ++i) {
    cameras.push_back(DeviceInfoAt(i));
  }
  return cameras;
}

const char* TriggerModeName(TriggerMode mode) {
  switch (mode) {
    case TriggerMode::kSoftware:
      return "software";
    case TriggerMode::kHardware:
      return "hardware";
    case TriggerMode::kFree:
      return "free";
  }
  return "unknown";
}

StatusOr<TriggerMode> ParseTriggerMode(const std::string& name) {
  for (TriggerMode mode : {TriggerMode::kSoftware, TriggerMode::kHardware, TriggerMode::kFree}) {
    if (name == TriggerModeName(mode)) {
      return mode;
    }
  }
  return InvalidArgument("trigger '{}' is unknown (software | hardware | free)", name);
}

// ---------------------------------------------------------------- clock

int64_t ClockMap::DeviceNs(uint64_t device_ticks) const {
  constexpr uint64_t kNs = 1'000'000'000;
  return static_cast<int64_t>(device_ticks / tick_hz_ * kNs +
                              device_ticks % tick_hz_ * kNs / tick_hz_);
}

void ClockMap::Observe(uint64_t device_ticks, int64_t host_ns) {
  const int64_t offset = host_ns - DeviceNs(device_ticks);
  if (!valid_ || offset < offset_ns_) {
    offset_ns_ = offset;
    valid_ = true;
  }
}

// ---------------------------------------------------------------- camera

struct AravisCamera::Impl {
  AravisCameraOptions options;
  CameraDeviceInfo info;
  GPtr<ArvCamera> camera;
  GPtr<ArvStream> stream;
  ClockMap clock;
  CameraStats stats;
  size_t payload = 0;
  int width = 0;
  int height = 0;
  int packet_size = 0;
  std::optional<uint64_t> last_frame_id;
  bool acquiring = false;

  // Runs one aravis call; its GError becomes a Status naming `what`.
  Status Call(const std::string& what, const std::function<void(GError**)>& call) const {
    GErrorSlot error;
    call(error.out());
    if (error.failed()) {
      return InvalidArgument("camera {}: {}: {}", info.id, what, error.message());
    }
    return Status::Ok();
  }
  Status Configure();
  Status CheckPixelFormat();
  Status ConfigureRegion();
  Status ConfigureTrigger();
  Status CreateStream();
  bool Answers() const;
  void CountDropped(uint64_t frame_id);
};

namespace {

// The formats GreyOf converts.
bool Convertible(ArvPixelFormat format) {
  switch (format) {
    case ARV_PIXEL_FORMAT_MONO_8:
    case ARV_PIXEL_FORMAT_MONO_10:
    case ARV_PIXEL_FORMAT_MONO_12:
    case ARV_PIXEL_FORMAT_MONO_14:
    case ARV_PIXEL_FORMAT_MONO_16:
    case ARV_PIXEL_FORMAT_BAYER_RG_8:
    case ARV_PIXEL_FORMAT_BAYER_GR_8:
    case ARV_PIXEL_FORMAT_BAYER_GB_8:
    case ARV_PIXEL_FORMAT_BAYER_BG_8:
      return true;
    default:
      return IsPackedMono(format);
  }
}

}  // namespace

Status AravisCamera::Impl::CheckPixelFormat() {
  GErrorSlot error;
  const ArvPixelFormat format = arv_camera_get_pixel_format(camera.get(), error.out());
  if (error.failed()) {
    return InvalidArgument("camera {}: pixel format: {}", info.id, error.message());
  }
  if (!Convertible(format)) {
    GErrorSlot e;
    return InvalidArgument(
        "camera {}: pixel format {} cannot be read as grey (Mono8, Mono10/12/14/16, "
        "Mono10/12Packed, Mono10/12p, Bayer*8)",
        info.id, Str(arv_camera_get_pixel_format_as_string(camera.get(), e.out())));
  }
  return Status::Ok();
}

Status AravisCamera::Impl::ConfigureRegion() {
  ArvCamera* cam = camera.get();
  const AravisCameraOptions& o = options;
  if (o.binning > 0) {
    if (Status s = Call(fmt::format("binning {}", o.binning),
                        [&](GError** e) { arv_camera_set_binning(cam, o.binning, o.binning, e); });
        !s.ok()) {
      return s;
    }
  }
  gint x = 0;
  gint y = 0;
  gint w = 0;
  gint h = 0;
  if (Status s = Call("region", [&](GError** e) { arv_camera_get_region(cam, &x, &y, &w, &h, e); });
      !s.ok()) {
    return s;
  }
  const int nx = o.offset_x >= 0 ? o.offset_x : x;
  const int ny = o.offset_y >= 0 ? o.offset_y : y;
  const int nw = o.width > 0 ? o.width : w;
  const int nh = o.height > 0 ? o.height : h;
  if (nx != x || ny != y || nw != w || nh != h) {
    if (Status s = Call(fmt::format("region {}x{} at ({}, {})", nw, nh, nx, ny),
                        [&](GError** e) { arv_camera_set_region(cam, nx, ny, nw, nh, e); });
        !s.ok()) {
      return s;
    }
  }
  return Call("region",
              [&](GError** e) { arv_camera_get_region(cam, &x, &y, &width, &height, e); });
}

Status AravisCamera::Impl::ConfigureTrigger() {
  ArvCamera* cam = camera.get();
  const AravisCameraOptions& o = options;
  // aravis' frame rate clears the triggers: it comes first.
  if (o.frame_rate > 0.0) {
    if (Status s = Call(fmt::format("frame rate {}", o.frame_rate),
                        [&](GError** e) { arv_camera_set_frame_rate(cam, o.frame_rate, e); });
        !s.ok()) {
      return s;
    }
  }
  if (o.trigger == TriggerMode::kFree) {
    return Call("trigger off", [&](GError** e) { arv_camera_clear_triggers(cam, e); });
  }
  const std::string source = o.trigger == TriggerMode::kSoftware ? "Software" : o.trigger_source;
  // TriggerSelector FrameStart, TriggerMode On, TriggerSource, rising edge.
  return Call(fmt::format("trigger source {}", source),
              [&](GError** e) { arv_camera_set_trigger(cam, source.c_str(), e); });
}

Status AravisCamera::Impl::Configure() {
  ArvCamera* cam = camera.get();
  const AravisCameraOptions& o = options;
  if (!o.pixel_format.empty()) {
    if (Status s = Call(fmt::format("pixel format {}", o.pixel_format),
                        [&](GError** e) {
                          arv_camera_set_pixel_format_from_string(cam, o.pixel_format.c_str(), e);
                        });
        !s.ok()) {
      return s;
    }
  }
  if (Status s = CheckPixelFormat(); !s.ok()) {
    return s;
  }
  if (Status s = ConfigureRegion(); !s.ok()) {
    return s;
  }
  if (o.exposure_us) {
    if (Status s = Call(fmt::format("exposure {} us", *o.exposure_us),
                        [&](GError** e) { arv_camera_set_exposure_time(cam, *o.exposure_us, e); });
        !s.ok()) {
      return s;
    }
  }
  if (o.gain) {
    if (Status s = Call(fmt::format("gain {}", *o.gain),
                        [&](GError** e) { arv_camera_set_gain(cam, *o.gain, e); });
        !s.ok()) {
      return s;
    }
  }
  if (Status s = ConfigureTrigger(); !s.ok()) {
    return s;
  }
  return Call("acquisition mode", [&](GError** e) {
    arv_camera_set_acquisition_mode(cam, ARV_ACQUISITION_MODE_CONTINUOUS, e);
  });
}

Status AravisCamera::Impl::CreateStream() {
  ArvCamera* cam = camera.get();
  if (arv_camera_is_gv_device(cam)) {
    if (options.packet_size > 0) {
      if (Status s =
              Call(fmt::format("packet size {}", options.packet_size),
                   [&](GError** e) { arv_camera_gv_set_packet_size(cam, options.packet_size, e); });
          !s.ok()) {
        return s;
      }
    } else {
      GErrorSlot ignored;  // a camera without the negotiation keeps its size
      arv_camera_gv_auto_packet_size(cam, ignored.out());
    }
    GErrorSlot e;
    packet_size = arv_camera_gv_get_packet_size(cam, e.out());
  }
  GErrorSlot error;
  stream.reset(arv_camera_create_stream(cam, nullptr, nullptr, error.out()));
  if (error.failed() || stream == nullptr) {
    return FailedPrecondition("camera {}: no stream: {}", info.id, error.message());
  }
  GErrorSlot e;
  payload = arv_camera_get_payload(cam, e.out());
  for (int i = 0; i < options.buffers; ++i) {
    arv_stream_push_buffer(stream.get(), arv_buffer_new_allocate(payload));
  }
  return Status::Ok();
}

// The camera still answers a register read (it has not gone away).
bool AravisCamera::Impl::Answers() const {
  GErrorSlot error;
  arv_camera_get_integer(camera.get(), "Width", error.out());
  return !error.failed();
}

// GigE frame ids run 1..65535 and skip 0: a jump larger than one is a frame
// the camera sent and the host never got. A buffer without an id (its
// leader lost) says nothing.
void AravisCamera::Impl::CountDropped(uint64_t frame_id) {
  if (frame_id == 0) {
    return;
  }
  if (last_frame_id && frame_id != *last_frame_id) {
    constexpr uint64_t kGvIds = 65535;
    const uint64_t gap = frame_id > *last_frame_id ? frame_id - *last_frame_id - 1
                                                   : frame_id + kGvIds - *last_frame_id - 1;
    // Far backwards is a restarted counter (a new acquisition), not a gap.
    if (gap < kGvIds / 2) {
      stats.dropped += static_cast<int64_t>(gap);
    }
  }
  last_frame_id = frame_id;
}

AravisCamera::AravisCamera(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

AravisCamera::~AravisCamera() {
  Stop();
  if (impl_->stream != nullptr) {
    arv_stream_set_emit_signals(impl_->stream.get(), FALSE);
  }
  impl_->stream.reset();
  impl_->camera.reset();
}

Status AravisCameraOptions::Validate() const {
  if (device.empty()) {
    return InvalidArgument(
        "the aravis camera needs a 'device' (id, serial or address; `vilc camera list`)");
  }
  if (buffers < 1) {
    return InvalidArgument("aravis camera {}: buffers must be at least 1, not {}", device, buffers);
  }
  if (!(frame_timeout_s > 0.0) || !std::isfinite(frame_timeout_s)) {
    return InvalidArgument("aravis camera {}: timeout_s must be positive, not {}", device,
                           frame_timeout_s);
  }
  if (width < 0 || height < 0 || binning < 0 || packet_size < 0 || offset_x < -1 || offset_y < -1) {
    return InvalidArgument(
        "aravis camera {}: width {}, height {}, binning {}, packet_size {} must not be "
        "negative, offsets {} {} at least -1",
        device, width, height, binning, packet_size, offset_x, offset_y);
  }
  if (!(frame_rate >= 0.0) || !(match_tolerance_s >= 0.0) || !std::isfinite(frame_rate) ||
      !std::isfinite(match_tolerance_s)) {
    return InvalidArgument("aravis camera {}: frame_rate {} and match_tolerance_s {} must be >= 0",
                           device, frame_rate, match_tolerance_s);
  }
  if ((exposure_us && !(*exposure_us > 0.0 && std::isfinite(*exposure_us))) ||
      (gain && !std::isfinite(*gain))) {
    return InvalidArgument("aravis camera {}: exposure_us must be positive and gain finite",
                           device);
  }
  return Status::Ok();
}

StatusOr<std::unique_ptr<AravisCamera>> AravisCamera::Open(const AravisCameraOptions& options) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  StatusOr<CameraDeviceInfo> found = FindCamera(options.device, options.fake);
  if (!found.ok()) {
    return found.status();
  }
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->info = *found;
  GErrorSlot error;
  impl->camera.reset(arv_camera_new(found->id.c_str(), error.out()));
  if (error.failed() || impl->camera == nullptr) {
    return NotFound("camera '{}' cannot be opened: {}", options.device, error.message());
  }
  ArvCamera* cam = impl->camera.get();
  if (arv_camera_is_gv_device(cam) &&
      !arv_gv_device_is_controller(ARV_GV_DEVICE(arv_camera_get_device(cam)))) {
    return FailedPrecondition(
        "camera {} is busy: another program controls it (close it, or wait for its heartbeat to "
        "time out)",
        impl->info.id);
  }
  GErrorSlot e;
  impl->info.vendor = Str(arv_camera_get_vendor_name(cam, e.out()));
  impl->info.model = Str(arv_camera_get_model_name(cam, e.out()));
  impl->info.serial = Str(arv_camera_get_device_serial_number(cam, e.out()));
  if (arv_camera_is_gv_device(cam)) {
    const guint64 hz = arv_gv_device_get_timestamp_tick_frequency(
        ARV_GV_DEVICE(arv_camera_get_device(cam)), e.out());
    impl->clock = ClockMap(hz);
  }
  if (Status s = impl->Configure(); !s.ok()) {
    return s;
  }
  if (Status s = impl->CreateStream(); !s.ok()) {
    return s;
  }
  return std::unique_ptr<AravisCamera>(new AravisCamera(std::move(impl)));
}

const CameraDeviceInfo& AravisCamera::info() const { return impl_->info; }
int AravisCamera::width() const { return impl_->width; }
int AravisCamera::height() const { return impl_->height; }
int AravisCamera::packet_size() const { return impl_->packet_size; }

std::string AravisCamera::pixel_format() const {
  GErrorSlot error;
  return Str(arv_camera_get_pixel_format_as_string(impl_->camera.get(), error.out()));
}

Status AravisCamera::Start() {
  if (impl_->acquiring) {
    return Status::Ok();
  }
  if (Status s =
          impl_->Call("acquisition start",
                      [&](GError** e) { arv_camera_start_acquisition(impl_->camera.get(), e); });
      !s.ok()) {
    return s;
  }
  impl_->acquiring = true;
  return Status::Ok();
}

void AravisCamera::Stop() {
  if (impl_->acquiring) {
    GErrorSlot ignored;  // a camera that has gone cannot be stopped
    arv_camera_stop_acquisition(impl_->camera.get(), ignored.out());
    impl_->acquiring = false;
  }
}

void AravisCamera::Flush() {
  while (ArvBuffer* buffer = arv_stream_try_pop_buffer(impl_->stream.get())) {
    arv_stream_push_buffer(impl_->stream.get(), buffer);
  }
}

Status AravisCamera::Trigger() {
  return impl_->Call("software trigger",
                     [&](GError** e) { arv_camera_software_trigger(impl_->camera.get(), e); });
}

int64_t AravisCamera::HostNowNs() { return vilc::HostNowNs(); }

StatusOr<CameraFrame> AravisCamera::NextFrame(double timeout_s) {
  const auto timeout_us = static_cast<guint64>(std::max(0.0, timeout_s) * 1e6);
  ArvBuffer* buffer = arv_stream_timeout_pop_buffer(impl_->stream.get(), timeout_us);
  CameraFrame frame;
  if (buffer == nullptr) {
    ++impl_->stats.timeouts;
    if (!impl_->Answers()) {
      return IoError("camera {} stopped answering (disconnected or powered off?)", impl_->info.id);
    }
    frame.status = "timeout";
    return frame;
  }
  frame.status = BufferStatusName(arv_buffer_get_status(buffer));
  frame.frame_id = arv_buffer_get_frame_id(buffer);
  frame.device_ticks = arv_buffer_get_timestamp(buffer);
  frame.received_ns = static_cast<int64_t>(arv_buffer_get_system_timestamp(buffer));
  if (frame.ok()) {
    StatusOr<cv::Mat> grey = GreyOf(buffer);
    if (grey.ok()) {
      frame.grey = std::move(grey).value();
    } else {
      frame.status = "corrupt";
    }
  }
  arv_stream_push_buffer(impl_->stream.get(), buffer);
  impl_->CountDropped(frame.frame_id);
  if (!frame.ok()) {
    ++impl_->stats.incomplete;
    return frame;
  }
  ++impl_->stats.completed;
  impl_->clock.Observe(frame.device_ticks, frame.received_ns);
  frame.device_ns = impl_->clock.DeviceNs(frame.device_ticks);
  frame.host_ns = impl_->clock.HostNs(frame.device_ticks);
  return frame;
}

CameraStats AravisCamera::stats() const {
  CameraStats stats = impl_->stats;
  if (impl_->stream != nullptr && ARV_IS_GV_STREAM(impl_->stream.get())) {
    guint64 resent = 0;
    guint64 missing = 0;
    arv_gv_stream_get_statistics(ARV_GV_STREAM(impl_->stream.get()), &resent, &missing);
    stats.resent_packets = static_cast<int64_t>(resent);
    stats.missing_packets = static_cast<int64_t>(missing);
  }
  return stats;
}

// ---------------------------------------------------------------- matching

namespace {

// Frames matched to waypoints with frame times = waypoint times + `offset`:
// per waypoint the nearest unused frame within the tolerance, -1 if none.
std::vector<int> MatchWithOffset(const std::vector<double>& frame_s,
                                 const std::vector<double>& waypoint_s, double offset,
                                 double tolerance_s) {
  std::vector<int> match(waypoint_s.size(), -1);
  std::vector<bool> used(frame_s.size(), false);
  for (size_t w = 0; w < waypoint_s.size(); ++w) {
    double best = tolerance_s;
    for (size_t f = 0; f < frame_s.size(); ++f) {
      const double d = std::abs(frame_s[f] - waypoint_s[w] - offset);
      if (!used[f] && d <= best) {
        best = d;
        match[w] = static_cast<int>(f);
      }
    }
    if (match[w] >= 0) {
      used[static_cast<size_t>(match[w])] = true;
    }
  }
  return match;
}

// The match of `offset`, then again with the median offset of its pairs (a
// first pairing whose frame came late or early shifts every other one).
std::vector<int> RefinedMatch(const std::vector<double>& frame_s,
                              const std::vector<double>& waypoint_s, double offset,
                              double tolerance_s) {
  std::vector<int> first = MatchWithOffset(frame_s, waypoint_s, offset, tolerance_s);
  std::vector<double> offsets;
  for (size_t w = 0; w < first.size(); ++w) {
    if (first[w] >= 0) {
      offsets.push_back(frame_s[static_cast<size_t>(first[w])] - waypoint_s[w]);
    }
  }
  if (offsets.empty()) {
    return first;
  }
  std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
  return MatchWithOffset(frame_s, waypoint_s, offsets[offsets.size() / 2], tolerance_s);
}

}  // namespace

StatusOr<std::vector<int>> MatchFramesToWaypoints(const std::vector<double>& frame_host_s,
                                                  const std::vector<uint64_t>& frame_ids,
                                                  const std::vector<double>& waypoint_s,
                                                  double tolerance_s) {
  if (waypoint_s.empty()) {
    return std::vector<int>();
  }
  if (frame_host_s.empty()) {
    return NotFound("no frame arrived for the {} waypoints (is the trigger wired?)",
                    waypoint_s.size());
  }
  // The common offset: every pairing of one of the first frames with one of
  // the first waypoints (a missing or extra frame at the start shifts it);
  // the offset that matches the most waypoints wins.
  constexpr size_t kCandidates = 3;
  std::vector<int> best;
  int best_count = -1;
  for (size_t f = 0; f < std::min(kCandidates, frame_host_s.size()); ++f) {
    for (size_t w = 0; w < std::min(kCandidates, waypoint_s.size()); ++w) {
      const std::vector<int> match =
          RefinedMatch(frame_host_s, waypoint_s, frame_host_s[f] - waypoint_s[w], tolerance_s);
      const auto count =
          static_cast<int>(std::count_if(match.begin(), match.end(), [](int m) { return m >= 0; }));
      if (count > best_count) {
        best_count = count;
        best = match;
      }
    }
  }
  for (size_t w = 0; w < best.size(); ++w) {
    if (best[w] < 0) {
      return NotFound("missing frame at waypoint {} ({} frames for {} waypoints)", w,
                      frame_host_s.size(), waypoint_s.size());
    }
  }
  std::vector<bool> used(frame_host_s.size(), false);
  for (int m : best) {
    used[static_cast<size_t>(m)] = true;
  }
  for (size_t f = 0; f < used.size(); ++f) {
    if (!used[f]) {
      return InvalidArgument("extra frame id {} at {:.3f} s ({} frames for {} waypoints)",
                             frame_ids[f], frame_host_s[f] - frame_host_s.front(),
                             frame_host_s.size(), waypoint_s.size());
    }
  }
  return best;
}

// ---------------------------------------------------------------- settings

namespace {

Status ParseNumber(const std::string& key, const std::string& text, double* value) {
  size_t used = 0;
  try {
    *value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || !std::isfinite(*value)) {
    return ParseError("camera: {} '{}' is not a number", key, text);
  }
  return Status::Ok();
}

Status ParseInt(const std::string& key, const std::string& text, int min, int* value) {
  double number = 0.0;
  if (Status s = ParseNumber(key, text, &number); !s.ok()) {
    return s;
  }
  if (number != std::floor(number) || number < min || number > std::numeric_limits<int>::max()) {
    return InvalidArgument("camera: {} {} must be an integer >= {}", key, text, min);
  }
  *value = static_cast<int>(number);
  return Status::Ok();
}

}  // namespace

StatusOr<AravisCameraOptions> AravisOptionsFromSettings(const DriverConfig& config) {
  AravisCameraOptions o;
  for (const auto& [key, value] : config.settings) {
    Status s = Status::Ok();
    double number = 0.0;
    if (key == "device") {
      o.device = value;
    } else if (key == "trigger") {
      StatusOr<TriggerMode> mode = ParseTriggerMode(value);
      s = mode.status();
      o.trigger = mode.ok() ? *mode : o.trigger;
    } else if (key == "trigger_source") {
      o.trigger_source = value;
    } else if (key == "pixel_format") {
      o.pixel_format = value;
    } else if (key == "exposure_us" || key == "gain") {
      s = ParseNumber(key, value, &number);
      (key == "gain" ? o.gain : o.exposure_us) = number;
    } else if (key == "frame_rate" || key == "timeout_s" || key == "match_tolerance_s") {
      s = ParseNumber(key, value, &number);
      (key == "frame_rate"  ? o.frame_rate
       : key == "timeout_s" ? o.frame_timeout_s
                            : o.match_tolerance_s) = number;
    } else if (key == "width" || key == "height" || key == "binning" || key == "packet_size") {
      s = ParseInt(key, value, 0,
                   key == "width"     ? &o.width
                   : key == "height"  ? &o.height
                   : key == "binning" ? &o.binning
                                      : &o.packet_size);
    } else if (key == "offset_x" || key == "offset_y") {
      s = ParseInt(key, value, 0, key == "offset_x" ? &o.offset_x : &o.offset_y);
    } else if (key == "buffers") {
      s = ParseInt(key, value, 1, &o.buffers);
    } else if (key == "fake") {
      o.fake = value == "true";
    } else {
      s = InvalidArgument("the aravis driver has no setting '{}'", key);
    }
    if (!s.ok()) {
      return s;
    }
  }
  if (o.device.empty()) {
    return InvalidArgument("the aravis driver needs a 'device' (id, serial or address)");
  }
  if (Status s = o.Validate(); !s.ok()) {
    return s;
  }
  return o;
}

// ---------------------------------------------------------------- driver

AravisCameraDriver::AravisCameraDriver(AravisCameraOptions options, int width, int height)
    : options_(std::move(options)), width_(width), height_(height) {}

AravisCameraDriver::~AravisCameraDriver() = default;

DriverState AravisCameraDriver::State() const {
  if (!fault_.empty()) {
    return {DriverHealth::kFault, fault_};
  }
  if (camera_ == nullptr) {
    return {DriverHealth::kDisconnected, fmt::format("camera {} not opened yet", options_.device)};
  }
  return DriverState::Ready();
}

Status AravisCameraDriver::Connect() {
  if (camera_ != nullptr) {
    return Status::Ok();
  }
  StatusOr<std::unique_ptr<AravisCamera>> opened = AravisCamera::Open(options_);
  if (!opened.ok()) {
    return opened.status();
  }
  AravisCamera& cam = **opened;
  if (cam.width() != width_ || cam.height() != height_) {
    return InvalidArgument(
        "camera {} delivers {}x{} pixels but the camera file says {}x{} (set width/height, "
        "binning or offsets, or calibrate at the camera's size)",
        cam.info().id, cam.width(), cam.height(), width_, height_);
  }
  camera_ = std::move(opened).value();
  return Status::Ok();
}

Status AravisCameraDriver::Arm(const RunPlan& /*plan*/) {
  fault_.clear();
  if (Status s = Connect(); !s.ok()) {
    fault_ = s.message();
    return s;
  }
  camera_->Flush();
  if (Status s = camera_->Start(); !s.ok()) {
    fault_ = s.message();
    return s;
  }
  camera_->Flush();
  live_images_.clear();
  timings_.clear();
  return Status::Ok();
}

Status AravisCameraDriver::Fail(const Status& status) {
  fault_ = status.message();
  if (camera_ != nullptr) {
    camera_->Stop();
  }
  camera_.reset();  // reopened by the next Arm
  return status;
}

StatusOr<CameraFrame> AravisCameraDriver::TriggeredFrame(int waypoint, int64_t* triggered_ns) {
  camera_->Flush();
  if (Status s = camera_->Trigger(); !s.ok()) {
    return s;
  }
  if (triggered_ns != nullptr) {
    *triggered_ns = HostNowNs();
  }
  StatusOr<CameraFrame> frame = camera_->NextFrame(options_.frame_timeout_s);
  if (!frame.ok()) {
    return frame.status();
  }
  if (!frame->ok()) {
    return IoError("waypoint {}: frame {} {} (the run can be executed again)", waypoint,
                   frame->frame_id, frame->status);
  }
  return frame;
}

Status AravisCameraDriver::OnWaypointReached(int waypoint, int64_t reached_ns) {
  if (options_.trigger != TriggerMode::kSoftware) {
    return Status::Ok();  // a controller output or the free run takes the frames
  }
  if (camera_ == nullptr) {
    return FailedPrecondition("waypoint {}: the camera was not armed", waypoint);
  }
  if (waypoint != static_cast<int>(live_images_.size())) {
    return Fail(InvalidArgument("the robot reported waypoint {} after {} waypoints", waypoint,
                                live_images_.size()));
  }
  TriggerTiming timing{waypoint, reached_ns, 0, 0, 0, 0};
  StatusOr<CameraFrame> frame = TriggeredFrame(waypoint, &timing.triggered_ns);
  if (!frame.ok()) {
    return Fail(frame.status());
  }
  timing.device_ns = frame->device_ns;
  timing.frame_ns = frame->host_ns;
  timing.received_ns = frame->received_ns;
  timings_.push_back(timing);
  live_images_.push_back(std::move(frame->grey));
  return Status::Ok();
}

StatusOr<std::vector<cv::Mat>> AravisCameraDriver::CollectSoftware(const RobotMotion& motion) {
  const std::vector<double>& times = motion.measured.times;
  if (!live_images_.empty()) {
    if (live_images_.size() != times.size()) {
      return NotFound("the robot reported {} of {} waypoints reached", live_images_.size(),
                      times.size());
    }
    return std::move(live_images_);
  }
  // A robot that reports its waypoints afterwards: the triggers at the times
  // it reported reaching them.
  std::vector<cv::Mat> images;
  const auto start = std::chrono::steady_clock::now();
  for (size_t w = 0; w < times.size(); ++w) {
    std::this_thread::sleep_until(start + std::chrono::duration<double>(times[w] - times.front()));
    StatusOr<CameraFrame> frame = TriggeredFrame(static_cast<int>(w), nullptr);
    if (!frame.ok()) {
      return frame.status();
    }
    images.push_back(std::move(frame->grey));
  }
  return images;
}

StatusOr<std::vector<cv::Mat>> AravisCameraDriver::CollectTimed(const RobotMotion& motion) {
  const std::vector<double>& times = motion.measured.times;
  std::vector<CameraFrame> frames;
  const double span = times.back() - times.front();
  const int64_t deadline =
      AravisCamera::HostNowNs() + static_cast<int64_t>((span + kCollectMarginS) * kNsPerS);
  const bool hardware = options_.trigger == TriggerMode::kHardware;
  while (AravisCamera::HostNowNs() < deadline && (!hardware || frames.size() < times.size())) {
    StatusOr<CameraFrame> frame = camera_->NextFrame(options_.frame_timeout_s);
    if (!frame.ok()) {
      return frame.status();
    }
    if (frame->ok()) {
      frames.push_back(std::move(frame).value());
    } else if (frame->status != "timeout") {
      return IoError("frame {} {} (the run can be executed again)", frame->frame_id, frame->status);
    }
  }
  // A straggler beyond the waypoints is an extra frame.
  if (hardware) {
    if (StatusOr<CameraFrame> late = camera_->NextFrame(0.0); late.ok() && late->ok()) {
      frames.push_back(std::move(late).value());
    }
  }
  std::vector<double> frame_s;
  std::vector<uint64_t> ids;
  for (const CameraFrame& f : frames) {
    frame_s.push_back(static_cast<double>(f.host_ns - frames.front().host_ns) / kNsPerS);
    ids.push_back(f.frame_id);
  }
  // Free-running frames are many: each waypoint takes the nearest one.
  const double tolerance =
      hardware ? options_.match_tolerance_s : std::numeric_limits<double>::max();
  StatusOr<std::vector<int>> match =
      hardware
          ? MatchFramesToWaypoints(frame_s, ids, times, tolerance)
          : StatusOr<std::vector<int>>(MatchWithOffset(frame_s, times, -times.front(), tolerance));
  if (!match.ok()) {
    return match.status();
  }
  std::vector<cv::Mat> images;
  for (int m : *match) {
    if (m < 0) {
      return NotFound("no frame for a waypoint ({} frames)", frames.size());
    }
    images.push_back(frames[static_cast<size_t>(m)].grey);
  }
  return images;
}

StatusOr<std::optional<std::vector<cv::Mat>>> AravisCameraDriver::Collect(
    const RunPlan& plan, const RobotMotion& motion) {
  if (camera_ == nullptr) {
    return FailedPrecondition("run {}: the camera was not armed", plan.run);
  }
  if (motion.measured.times.size() != plan.commanded.size()) {
    return InvalidArgument("run {}: the robot reported {} waypoint times for {} waypoints",
                           plan.run, motion.measured.times.size(), plan.commanded.size());
  }
  StatusOr<std::vector<cv::Mat>> images =
      options_.trigger == TriggerMode::kSoftware ? CollectSoftware(motion) : CollectTimed(motion);
  live_images_.clear();
  if (!images.ok()) {
    return Fail(Status(images.status().code(),
                       fmt::format("run {}: {}", plan.run, images.status().message())));
  }
  camera_->Stop();
  return std::optional<std::vector<cv::Mat>>(std::move(images).value());
}

}  // namespace vilc
