#include "vilc/drivers/camera_grab.h"

#include <sys/resource.h>

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "vilc/util/file_io.h"

namespace vilc {
namespace {

// A bad buffer under the software trigger is triggered again this often.
constexpr int kMaxRetries = 3;
constexpr double kNsPerSecond = 1e9;

double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6;
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// The q-quantile (0..1) of `values`, nearest rank.
double Quantile(std::vector<double> values, double q) {
  if (values.empty()) {
    return 0.0;
  }
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::min(values.size() - 1, rank == 0 ? 0 : rank - 1)];
}

Status WritePng(const std::string& path, const cv::Mat& grey) {
  std::vector<uchar> png;
  if (!cv::imencode(".png", grey, png)) {
    return IoError("{}: PNG encoding failed", path);
  }
  return WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

// One frame: triggered (software, retried on a bad buffer) or awaited.
StatusOr<CameraFrame> NextGrabFrame(AravisCamera& camera, const AravisCameraOptions& options,
                                    GrabReport* report, int64_t* trigger_ns) {
  for (int attempt = 0;; ++attempt) {
    if (options.trigger == TriggerMode::kSoftware) {
      *trigger_ns = AravisCamera::HostNowNs();
      if (Status s = camera.Trigger(); !s.ok()) {
        return s;
      }
    }
    StatusOr<CameraFrame> frame = camera.NextFrame(options.frame_timeout_s);
    if (!frame.ok() || frame->ok() || options.trigger != TriggerMode::kSoftware ||
        attempt == kMaxRetries) {
      return frame;
    }
    report->frames.push_back(
        {"", frame->frame_id, frame->device_ns, frame->host_ns, frame->status, 0.0});
    ++report->retried;
  }
}

void Summarize(const CameraStats& stats, double cpu_s, GrabReport* report) {
  report->stats = stats;
  std::vector<double> latencies;
  int64_t first = 0;
  int64_t last = 0;
  for (const GrabbedFrame& f : report->frames) {
    if (f.file.empty()) {
      continue;
    }
    first = first == 0 ? f.host_ns : first;
    last = f.host_ns;
    if (report->trigger == "software") {
      latencies.push_back(f.trigger_latency_s);
    }
  }
  report->seconds = static_cast<double>(last - first) / kNsPerSecond;
  report->fps =
      report->written > 1 && report->seconds > 0.0 ? (report->written - 1) / report->seconds : 0.0;
  report->cpu_per_frame_ms = report->written > 0 ? 1e3 * cpu_s / report->written : 0.0;
  report->latency_median_ms = 1e3 * Quantile(latencies, 0.5);
  report->latency_p99_ms = 1e3 * Quantile(latencies, 0.99);
}

}  // namespace

StatusOr<GrabReport> GrabFrames(const AravisCameraOptions& options, int frames,
                                const std::string& out_dir) {
  if (frames < 1) {
    return InvalidArgument("--frames {} must be at least 1", frames);
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    return IoError("{}: {}", out_dir, ec.message());
  }
  StatusOr<std::unique_ptr<AravisCamera>> opened = AravisCamera::Open(options);
  if (!opened.ok()) {
    return opened.status();
  }
  AravisCamera& camera = **opened;
  GrabReport report;
  report.camera = camera.info();
  report.width = camera.width();
  report.height = camera.height();
  report.pixel_format = camera.pixel_format();
  report.trigger = TriggerModeName(options.trigger);
  report.packet_size = camera.packet_size();
  const double cpu0 = CpuSeconds();
  if (Status s = camera.Start(); !s.ok()) {
    return s;
  }
  int timeouts_in_a_row = 0;
  int lost = 0;
  while (report.written < frames && report.error.empty()) {
    int64_t trigger_ns = 0;
    StatusOr<CameraFrame> frame = NextGrabFrame(camera, options, &report, &trigger_ns);
    if (!frame.ok()) {
      report.error = frame.status().message();
      break;
    }
    GrabbedFrame out{"",
                     frame->frame_id,
                     frame->device_ns,
                     frame->host_ns,
                     frame->status,
                     static_cast<double>(frame->host_ns - trigger_ns) / kNsPerSecond};
    timeouts_in_a_row = frame->status == "timeout" ? timeouts_in_a_row + 1 : 0;
    if (frame->ok()) {
      out.file = fmt::format("{}/{:04d}.png", out_dir, report.written);
      if (Status s = WritePng(out.file, frame->grey); !s.ok()) {
        return s;
      }
      ++report.written;
    } else if (timeouts_in_a_row > kMaxRetries) {
      report.error = fmt::format("no frame from camera {} in {} s, {} times in a row",
                                 camera.info().id, options.frame_timeout_s, timeouts_in_a_row);
    } else if (++lost > frames) {
      report.error = fmt::format("{} frames lost for {} good ones (last: {}); check the link", lost,
                                 report.written, frame->status);
    }
    report.frames.push_back(std::move(out));
  }
  camera.Stop();
  Summarize(camera.stats(), CpuSeconds() - cpu0, &report);
  return report;
}

}  // namespace vilc
