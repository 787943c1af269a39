#pragma once

// A GenICam / GigE Vision camera through aravis (libaravis-0.8), the thesis'
// acquisition path (thesis 3.1: a Photonfocus GigE camera, software-triggered
// when the joints reach each waypoint).
//
// AravisCamera is the device: discovery, opening by device id, serial or
// address, the GenICam features (pixel format, exposure, gain, region,
// binning, GigE packet size), the stream and its buffers, and frames as
// 8-bit grey images (Mono8 as is, Mono10/12/16 shifted to 8 bits, Bayer
// demosaiced with OpenCV and converted to grey). Buffers that are
// incomplete, corrupt or timed out are counted and handed back without an
// image: they are never written.
//
// AravisCameraDriver is the camera of an experiment configuration
// (`camera: {driver: aravis, device: ..., trigger: software}`):
//   software  one frame per waypoint, triggered when the robot reports the
//             waypoint reached (OnWaypointReached, while the robot waits);
//             with a robot that reports only afterwards (files), Collect()
//             triggers them paced by the times the robot reported;
//   hardware  a controller output wired to TriggerSource (Line1 by default)
//             triggers the frames while the robot runs; Collect() matches
//             them to the waypoints by frame id and timestamp, and a missing
//             or extra frame is an error naming it;
//   free      the camera runs free; each waypoint takes the frame nearest in
//             time.
// Device timestamps are mapped to host time (ClockMap). A camera that stops
// answering fails the run with a message naming it; nothing is recorded and
// the run can be executed again.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vilc/drivers/driver.h"
#include "vilc/session/experiment_config.h"

namespace vilc {

// One camera aravis can see.
struct CameraDeviceInfo {
  std::string id;  // aravis device id, e.g. Aravis-Fake-GV01
  std::string vendor;
  std::string model;
  std::string serial;
  std::string address;    // IP address (GigE), bus address (USB3 Vision)
  std::string interface;  // GigEVision | USB3Vision | Fake
};

// Cameras on every interface; `fake` also enables aravis' in-process Fake
// interface (device id Fake_1), for tests.
std::vector<CameraDeviceInfo> ListCameras(bool fake = false);

// An 8-bit Bayer mosaic demosaiced to grey; `pattern` is the PFNC / GenICam
// name of the first two pixels of the first row (RG, GR, GB, BG, as in
// BayerRG8: red at (0, 0)).
cv::Mat BayerToGrey(const cv::Mat& mosaic, const std::string& pattern);

// Packed mono formats: pixel codes (PFNC / GigE Vision) and their 8-bit grey.
inline constexpr uint32_t kMono10Packed = 0x010C0004;  // GigE Vision Mono10Packed
inline constexpr uint32_t kMono12Packed = 0x010C0006;  // GigE Vision Mono12Packed
inline constexpr uint32_t kMono10p = 0x010A0046;       // PFNC Mono10p
inline constexpr uint32_t kMono12p = 0x010C0047;       // PFNC Mono12p
bool IsPackedMono(uint32_t pixel_format);
// The 8 most significant bits of each pixel of `width` x `height` samples
// packed without padding in `data` (`size` bytes):
//   Mono10Packed, Mono12Packed  two pixels in three bytes, bytes 0 and 2 the
//                               high bits of pixels 0 and 1, byte 1 their
//                               low bits (pixel 0 in its low nibble);
//   Mono10p, Mono12p            a little-endian bit stream, pixel 0 in the
//                               lowest bits of byte 0.
// An error when `size` is too small or the format is not one of these.
StatusOr<cv::Mat> PackedMonoToGrey(const uint8_t* data, size_t size, int width, int height,
                                   uint32_t pixel_format);

enum class TriggerMode { kSoftware, kHardware, kFree };
const char* TriggerModeName(TriggerMode mode);
StatusOr<TriggerMode> ParseTriggerMode(const std::string& name);

struct AravisCameraOptions {
  std::string device;  // device id, serial number or IP address
  TriggerMode trigger = TriggerMode::kSoftware;
  std::string trigger_source = "Line1";  // the input line of `hardware`
  std::string pixel_format;              // e.g. Mono8, Mono12, BayerRG8; empty: the camera's
  std::optional<double> exposure_us;     // unset: the camera's
  std::optional<double> gain;            // the camera's Gain (or GainRaw) units
  int width = 0;                         // 0: the camera's
  int height = 0;
  int offset_x = -1;  // -1: the camera's
  int offset_y = -1;
  int binning = 0;      // 0: the camera's; else horizontal = vertical
  int packet_size = 0;  // GigE: 0 negotiates the largest the path carries
  int buffers = 16;     // stream buffers
  double frame_rate =
      0.0;  // AcquisitionFrameRate, 0: the camera's (a simulator polls its trigger at it)
  double frame_timeout_s = 3.0;  // longest wait for one frame
  // hardware: the largest disagreement between a frame's time and its
  // waypoint's after the common offset, s.
  double match_tolerance_s = 0.05;
  bool fake = false;  // enable the in-process Fake interface

  // A device; buffers >= 1; a positive frame timeout; sizes, offsets (or -1),
  // binning, packet size, frame rate and match tolerance not negative; a
  // positive exposure and a finite gain when set.
  Status Validate() const;
};

// How a device timestamp (ticks of `tick_hz` since the camera powered up)
// becomes host time (CLOCK_REALTIME, ns): host = device_ns + offset. The
// offset is the smallest (host arrival - device) seen: the transport delay
// only adds to it, so its minimum over the frames is the least biased
// estimate (without PTP the two clocks also drift apart by their rate
// error, some 1e-5: 10 us per second, re-estimated with every frame).
class ClockMap {
 public:
  explicit ClockMap(uint64_t tick_hz = 1'000'000'000) : tick_hz_(tick_hz == 0 ? 1 : tick_hz) {}
  // Ticks in ns, exact in 64 bits for clocks up to 9 GHz.
  int64_t DeviceNs(uint64_t device_ticks) const;
  // A frame stamped `device_ticks` by the camera, received at `host_ns`.
  void Observe(uint64_t device_ticks, int64_t host_ns);
  int64_t HostNs(uint64_t device_ticks) const { return DeviceNs(device_ticks) + offset_ns_; }
  bool valid() const { return valid_; }

 private:
  uint64_t tick_hz_;
  int64_t offset_ns_ = 0;
  bool valid_ = false;
};

// One buffer the stream returned.
struct CameraFrame {
  cv::Mat grey;           // CV_8UC1; empty unless status is "ok"
  uint64_t frame_id = 0;  // the camera's (GigE: 16 bit, wraps, never 0)
  uint64_t device_ticks = 0;
  int64_t device_ns = 0;    // device_ticks in ns
  int64_t host_ns = 0;      // device timestamp mapped to host time
  int64_t received_ns = 0;  // host time the buffer arrived
  // ok | timeout (no buffer came) | missing-packets | frame-timeout (packets
  // still missing when the stream gave the frame up) | size-mismatch | ...
  std::string status;

  bool ok() const { return status == "ok"; }
};

struct CameraStats {
  int64_t completed = 0;   // frames with an image
  int64_t incomplete = 0;  // buffers returned without one (lost packets, corrupt)
  int64_t timeouts = 0;    // waits for a frame that ran out
  int64_t dropped = 0;     // frame ids skipped (frames the camera sent, never seen)
  int64_t resent_packets = 0;
  int64_t missing_packets = 0;
};

class AravisCamera {
 public:
  // Opens and configures the camera; a feature the camera lacks or refuses
  // is an error naming it and the value.
  static StatusOr<std::unique_ptr<AravisCamera>> Open(const AravisCameraOptions& options);
  ~AravisCamera();
  AravisCamera(const AravisCamera&) = delete;
  AravisCamera& operator=(const AravisCamera&) = delete;

  const CameraDeviceInfo& info() const;
  int width() const;
  int height() const;
  std::string pixel_format() const;
  int packet_size() const;

  Status Start();  // acquisition on (triggered or free)
  void Stop();
  // Drops the frames already in the stream's output queue.
  void Flush();
  // One software trigger (TriggerSoftware).
  Status Trigger();
  // The next buffer, or an error when none came within `timeout_s` and the
  // camera no longer answers (disconnected). A timeout on an answering camera
  // is a frame with status "timeout".
  StatusOr<CameraFrame> NextFrame(double timeout_s);
  CameraStats stats() const;
  // Host time now, ns (the clock of CameraFrame::host_ns).
  static int64_t HostNowNs();

 private:
  struct Impl;
  explicit AravisCamera(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Hardware trigger: which frame belongs to which waypoint. `frame_host_s`
// are the frames' host times in order of arrival, `frame_ids` their ids,
// `waypoint_s` the times the robot reported reaching each waypoint (any
// origin: only differences matter). Every waypoint needs exactly one frame
// within `tolerance_s` of the waypoint times shifted by one common offset;
// a waypoint without one ("missing frame at waypoint K") or a frame left
// over ("extra frame id F") is an error.
StatusOr<std::vector<int>> MatchFramesToWaypoints(const std::vector<double>& frame_host_s,
                                                  const std::vector<uint64_t>& frame_ids,
                                                  const std::vector<double>& waypoint_s,
                                                  double tolerance_s);

// The settings of `camera: {driver: aravis, ...}`: device, trigger,
// trigger_source, pixel_format, exposure_us, gain, width, height, offset_x,
// offset_y, binning, packet_size, buffers, frame_rate, timeout_s,
// match_tolerance_s, fake.
StatusOr<AravisCameraOptions> AravisOptionsFromSettings(const DriverConfig& config);

// A software trigger at a waypoint: the robot's report, the trigger command
// and the frame (host ns; CLOCK_REALTIME).
struct TriggerTiming {
  int waypoint = 0;
  int64_t reached_ns = 0;    // the robot reported the waypoint reached
  int64_t triggered_ns = 0;  // TriggerSoftware acknowledged (GVCP write done)
  int64_t device_ns = 0;     // the frame's device timestamp, ns of the camera's clock
  int64_t frame_ns = 0;      // device timestamp mapped to host time (ClockMap)
  int64_t received_ns = 0;   // the frame's first (leader) packet arrived
};

class AravisCameraDriver : public CameraDriver {
 public:
  // `width` x `height`: the camera file's size, which the camera must deliver.
  AravisCameraDriver(AravisCameraOptions options, int width, int height);
  ~AravisCameraDriver() override;

  std::string name() const override { return "aravis"; }
  DriverState State() const override;
  Status Arm(const RunPlan& plan) override;
  Status OnWaypointReached(int waypoint, int64_t reached_ns) override;
  StatusOr<std::optional<std::vector<cv::Mat>>> Collect(const RunPlan& plan,
                                                        const RobotMotion& motion) override;
  // The software triggers of the last run taken at the robot's reports.
  const std::vector<TriggerTiming>& trigger_timings() const { return timings_; }
  // The open camera (after Arm), for a controller stand-in that triggers it.
  AravisCamera* camera() { return camera_.get(); }

 private:
  Status Connect();
  // One software-triggered frame; a failed status for a bad or missing one.
  // `triggered_ns`, if given: when the camera acknowledged the trigger.
  StatusOr<CameraFrame> TriggeredFrame(int waypoint, int64_t* triggered_ns);
  StatusOr<std::vector<cv::Mat>> CollectSoftware(const RobotMotion& motion);
  // Drops the camera after a fault (reopened by the next Arm).
  Status Fail(const Status& status);
  StatusOr<std::vector<cv::Mat>> CollectTimed(const RobotMotion& motion);

  AravisCameraOptions options_;
  int width_;
  int height_;
  std::unique_ptr<AravisCamera> camera_;
  std::string fault_;
  std::vector<cv::Mat> live_images_;  // taken at the robot's reports
  std::vector<TriggerTiming> timings_;
};

}  // namespace vilc
