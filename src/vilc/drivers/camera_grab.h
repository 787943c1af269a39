#pragma once

// `vilc camera grab`: N frames from an aravis camera written as PNG files,
// with per-frame ids, timestamps and statuses and the stream's figures
// (frame rate, dropped and incomplete frames, CPU time per frame, and for
// the software trigger the latency from the trigger command to the frame's
// device timestamp).

#include <cstdint>
#include <string>
#include <vector>

#include "vilc/drivers/aravis_camera.h"

namespace vilc {

struct GrabbedFrame {
  std::string file;  // empty when the frame had no image (never written)
  uint64_t frame_id = 0;
  int64_t device_ns = 0;
  int64_t host_ns = 0;
  std::string status;
  double trigger_latency_s = 0.0;  // software trigger: trigger to device timestamp
};

struct GrabReport {
  CameraDeviceInfo camera;
  int width = 0;
  int height = 0;
  std::string pixel_format;
  std::string trigger;
  int packet_size = 0;
  std::vector<GrabbedFrame> frames;
  int written = 0;
  int retried = 0;  // software trigger: frames triggered again after a bad buffer
  CameraStats stats;
  double seconds = 0.0;  // first to last frame
  double fps = 0.0;
  double cpu_per_frame_ms = 0.0;
  double latency_median_ms = 0.0;  // software trigger
  double latency_p99_ms = 0.0;
  std::string error;  // why the grab stopped early; empty when it did not
};

// Grabs `frames` good frames into `out_dir` (created; NNNN.png written
// atomically). A camera that cannot be opened is an error; a fault during
// the grab ends it with `error` set and the frames so far kept.
StatusOr<GrabReport> GrabFrames(const AravisCameraOptions& options, int frames,
                                const std::string& out_dir);

}  // namespace vilc
