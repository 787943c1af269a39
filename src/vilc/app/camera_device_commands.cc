#include "vilc/app/camera_device_commands.h"

#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/app/cli.h"
#include "vilc/drivers/camera_grab.h"
#include "vilc/util/json_check.h"

namespace vilc {
namespace {

struct ListArgs {
  bool json = false;
  bool fake = false;
};

struct GrabArgs {
  AravisCameraOptions options;
  std::string trigger = "software";
  int frames = 10;
  std::string out;
  bool json = false;
};

nlohmann::json CameraJson(const CameraDeviceInfo& c) {
  return {{"id", c.id},         {"vendor", c.vendor},   {"model", c.model},
          {"serial", c.serial}, {"address", c.address}, {"interface", c.interface}};
}

int RunList(const ListArgs& args, std::ostream& out, std::ostream& err) {
  const std::vector<CameraDeviceInfo> cameras = ListCameras(args.fake);
  if (args.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const CameraDeviceInfo& c : cameras) {
      list.push_back(CameraJson(c));
    }
    return PrintJson(out, err, DumpFinite(nlohmann::json{{"cameras", list}}, "the camera list", 2));
  }
  if (cameras.empty()) {
    out << "no camera found\n";
  }
  for (const CameraDeviceInfo& c : cameras) {
    out << fmt::format("{}  {} {}  serial {}  {}  {}\n", c.id, c.vendor, c.model, c.serial,
                       c.address, c.interface);
  }
  return kExitOk;
}

nlohmann::json GrabJson(const GrabReport& r) {
  nlohmann::json frames = nlohmann::json::array();
  for (const GrabbedFrame& f : r.frames) {
    nlohmann::json frame = {{"file", f.file},
                            {"frame_id", f.frame_id},
                            {"device_timestamp_ns", f.device_ns},
                            {"host_timestamp_ns", f.host_ns},
                            {"status", f.status}};
    if (r.trigger == "software" && !f.file.empty()) {
      frame["trigger_latency_ms"] = 1e3 * f.trigger_latency_s;
    }
    frames.push_back(frame);
  }
  return {{"camera", CameraJson(r.camera)},
          {"width", r.width},
          {"height", r.height},
          {"pixel_format", r.pixel_format},
          {"trigger", r.trigger},
          {"packet_size", r.packet_size},
          {"frames", frames},
          {"written", r.written},
          {"fps", r.fps},
          {"dropped", r.stats.dropped},
          {"incomplete", r.stats.incomplete},
          {"timeouts", r.stats.timeouts},
          {"retried", r.retried},
          {"resent_packets", r.stats.resent_packets},
          {"missing_packets", r.stats.missing_packets},
          {"cpu_per_frame_ms", r.cpu_per_frame_ms},
          {"trigger_latency_median_ms", r.latency_median_ms},
          {"trigger_latency_p99_ms", r.latency_p99_ms},
          {"error", r.error}};
}

int RunGrab(GrabArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<TriggerMode> trigger = ParseTriggerMode(args.trigger);
  if (!trigger.ok()) {
    return ReportError(err, trigger.status());
  }
  args.options.trigger = *trigger;
  StatusOr<GrabReport> report = GrabFrames(args.options, args.frames, args.out);
  if (!report.ok()) {
    return ReportError(err, report.status());
  }
  if (args.json) {
    if (const int printed = PrintJson(out, err, GrabReportJson(*report)); printed != kExitOk) {
      return printed;
    }
  } else {
    out << fmt::format(
        "{} frames of {}x{} {} from {} in {}: {:.2f} fps, {} dropped, {} incomplete, {} retried, "
        "{:.2f} ms CPU per frame\n",
        report->written, report->width, report->height, report->pixel_format, report->camera.id,
        args.out, report->fps, report->stats.dropped, report->stats.incomplete, report->retried,
        report->cpu_per_frame_ms);
  }
  if (!report->error.empty()) {
    return ReportError(err, IoError("{}", report->error), kExitNotSolved);
  }
  return kExitOk;
}

void AddGrabOptions(CLI::App* grab, GrabArgs* args) {
  AravisCameraOptions& o = args->options;
  grab->add_option("--device", o.device, "camera id, serial or IP address (vilc camera list)")
      ->required();
  grab->add_option("--frames", args->frames, "good frames to grab")->capture_default_str();
  grab->add_option("--out", args->out, "directory for NNNN.png")->required();
  grab->add_option("--trigger", args->trigger, "software | hardware | free")->capture_default_str();
  grab->add_option("--trigger-source", o.trigger_source, "hardware: the trigger input line")
      ->capture_default_str();
  grab->add_option("--exposure-us", o.exposure_us, "exposure time (us)");
  grab->add_option("--gain", o.gain, "gain (the camera's units)");
  grab->add_option("--pixel-format", o.pixel_format, "Mono8 | Mono12 | BayerRG8 | ...");
  grab->add_option("--width", o.width, "region width (0: the camera's)");
  grab->add_option("--height", o.height, "region height (0: the camera's)");
  grab->add_option("--binning", o.binning, "binning, both directions (0: the camera's)");
  grab->add_option("--packet-size", o.packet_size, "GigE packet size (0: negotiate)");
  grab->add_option("--buffers", o.buffers, "stream buffers")->capture_default_str();
  grab->add_option("--frame-rate", o.frame_rate, "free: frames per second (0: the camera's)");
  grab->add_option("--timeout", o.frame_timeout_s, "longest wait for one frame (s)")
      ->capture_default_str();
  grab->add_flag("--fake", o.fake, "also aravis' in-process Fake camera (Fake_1)");
  grab->add_flag("--json", args->json, "print JSON");
}

}  // namespace

StatusOr<std::string> GrabReportJson(const GrabReport& report) {
  return DumpFinite(GrabJson(report), "the grab report", 2);
}

void RegisterCameraDeviceCommands(CLI::App& app, std::ostream& out, std::ostream& err,
                                  int* exit_code) {
  CLI::App* camera = app.get_subcommand("camera");
  camera->description("Camera selection and GenICam / GigE Vision cameras (aravis)");
  auto list = std::make_shared<ListArgs>();
  CLI::App* list_cmd = camera->add_subcommand("list", "The cameras aravis finds");
  list_cmd->add_flag("--json", list->json, "print JSON");
  list_cmd->add_flag("--fake", list->fake, "also aravis' in-process Fake camera");
  list_cmd->callback([list, &out, &err, exit_code] { *exit_code = RunList(*list, out, err); });

  auto grab = std::make_shared<GrabArgs>();
  CLI::App* grab_cmd = camera->add_subcommand("grab", "Grab frames from a camera to PNG files");
  AddGrabOptions(grab_cmd, grab.get());
  grab_cmd->callback([grab, &out, &err, exit_code] { *exit_code = RunGrab(*grab, out, err); });
}

}  // namespace vilc
