// Software-trigger latency of the aravis camera driver (thesis 4.2.2: the
// robot stands at each waypoint until its picture is taken, so this time
// bounds how fast a run can go).
//
// The simulated robot executes the thesis task and reports each waypoint
// reached; the aravis driver triggers the camera (TriggerSoftware over GVCP)
// and waits for the frame (GVSP). The camera is aravis' GigE Vision camera
// simulator on loopback in this process (drivers/gv_camera_testing.h),
// serving the simulated views, at two trigger poll rates: 1 kHz, and 25 Hz,
// the default of arv-fake-gv-camera-0.8. A real camera starts its exposure
// some microseconds after the trigger packet; the simulator only looks for a
// trigger once per poll period, which dominates its figures.
//
// Per waypoint (ms, median and p99 over all waypoints of all runs):
//   command  report -> TriggerSoftware acknowledged (a GVCP write)
//   frame    report -> the frame's device timestamp mapped to host time
//            (ClockMap: the smallest leader arrival delay is taken as the
//            clock offset, so this includes the transport delay's minimum)
//   device   report -> the raw device timestamp (the simulator stamps with
//            the host's clock, so this is the exact figure on this machine)
//   arrival  report -> the frame's leader packet received
// "all" covers every waypoint; "steady" leaves out the first of each run:
// after acquisition starts the simulator waits up to 100 ms before it looks
// at the trigger at all (arvgvfakecamera.c), an artefact of the simulator.
//
// Prints JSON. Usage: trigger_latency_benchmark [RUNS] (default 8 runs of
// 23 waypoints per poll rate).

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vilc/drivers/aravis_camera.h"
#include "vilc/drivers/gv_camera_testing.h"
#include "vilc/drivers/sim_driver.h"
#include "vilc/sim/scenario.h"

namespace {

using vilc::TriggerTiming;

constexpr double kMsPerNs = 1e-6;

nlohmann::ordered_json Quantiles(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  const auto at = [&](double q) {
    return ms[std::min(ms.size() - 1, static_cast<size_t>(q * static_cast<double>(ms.size())))];
  };
  return {{"median_ms", at(0.5)}, {"p99_ms", at(0.99)}, {"max_ms", ms.back()}};
}

nlohmann::ordered_json Latencies(const std::vector<TriggerTiming>& timings, bool steady) {
  std::vector<double> command, frame, device, arrival;
  for (const TriggerTiming& t : timings) {
    if (steady && t.waypoint == 0) {
      continue;
    }
    command.push_back(static_cast<double>(t.triggered_ns - t.reached_ns) * kMsPerNs);
    frame.push_back(static_cast<double>(t.frame_ns - t.reached_ns) * kMsPerNs);
    device.push_back(static_cast<double>(t.device_ns - t.reached_ns) * kMsPerNs);
    arrival.push_back(static_cast<double>(t.received_ns - t.reached_ns) * kMsPerNs);
  }
  return {{"waypoints", command.size()},
          {"command", Quantiles(command)},
          {"frame", Quantiles(frame)},
          {"device", Quantiles(device)},
          {"arrival", Quantiles(arrival)}};
}

nlohmann::ordered_json Summary(const std::vector<TriggerTiming>& timings, double poll_hz) {
  return {{"trigger_poll_hz", poll_hz},
          {"all", Latencies(timings, false)},
          {"steady", Latencies(timings, true)}};
}

// `runs` runs of the task with the simulator polling at `poll_hz`.
vilc::StatusOr<std::vector<TriggerTiming>> Measure(const vilc::Scenario& scenario, int runs,
                                                   double poll_hz) {
  vilc::testing::SimulatedGvCamera gv("VILCLAT", poll_hz);
  if (!gv.running()) {
    return vilc::FailedPrecondition("the GigE Vision camera simulator did not start on {}",
                                    vilc::testing::kGvAddress);
  }
  vilc::StatusOr<std::shared_ptr<vilc::SimulatedStage>> stage =
      vilc::SimulatedStage::Create(scenario);
  if (!stage.ok()) {
    return stage.status();
  }
  vilc::SimRobotDriver robot(*stage);
  const vilc::CameraModel& model = (*stage)->cell().camera();
  vilc::AravisCameraOptions options;
  options.device = vilc::testing::kGvAddress;
  options.width = model.width;
  options.height = model.height;
  vilc::AravisCameraDriver camera(options, model.width, model.height);
  robot.SetViewSink([&](int /*waypoint*/, const cv::Mat& view) { gv.Show(view); });
  robot.SetWaypointListener([&](int waypoint, int64_t reached_ns) {
    return camera.OnWaypointReached(waypoint, reached_ns);
  });
  std::vector<TriggerTiming> all;
  for (int run = 1; run <= runs; ++run) {
    const vilc::RunPlan plan{run, (*stage)->cell().nominal_waypoints(), ""};
    if (vilc::Status s = camera.Arm(plan); !s.ok()) {
      return s;
    }
    auto motion = robot.Execute(plan);
    if (!motion.ok()) {
      return motion.status();
    }
    if (auto images = camera.Collect(plan, **motion); !images.ok()) {
      return images.status();
    }
    all.insert(all.end(), camera.trigger_timings().begin(), camera.trigger_timings().end());
  }
  return all;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 8;
  vilc::StatusOr<vilc::Scenario> scenario = vilc::LoadScenarioByName("thesis");
  if (!scenario.ok() || runs < 1) {
    std::fprintf(stderr, "trigger_latency_benchmark: %s\n",
                 runs < 1 ? "RUNS must be >= 1" : scenario.status().message().c_str());
    return 2;
  }
  scenario->camera_file =
      std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus_binned4.yaml";
  nlohmann::ordered_json out = {{"benchmark", "software trigger latency"},
                                {"camera", "aravis GigE Vision camera simulator, loopback"},
                                {"image", "512x272 Mono8"},
                                {"results", nlohmann::ordered_json::array()}};
  for (const double poll_hz : {1000.0, 25.0}) {
    vilc::StatusOr<std::vector<TriggerTiming>> timings = Measure(*scenario, runs, poll_hz);
    if (!timings.ok()) {
      std::fprintf(stderr, "trigger_latency_benchmark: %s\n", timings.status().message().c_str());
      return 1;
    }
    out["results"].push_back(Summary(*timings, poll_hz));
  }
  std::cout << out.dump(2) << "\n";
  return 0;
}
