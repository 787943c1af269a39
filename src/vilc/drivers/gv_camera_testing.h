#pragma once

// Test support: GigE Vision cameras on loopback.
//
// aravis' GigE Vision camera simulator (ArvGvFakeCamera, the device behind
// arv-fake-gv-camera-0.8) answers GVCP on UDP 3956 of the interface that has
// its address, without address reuse: two at once on one host collide, and
// loopback has no other address unless one is added (root). Every test that
// runs one holds GvCameraLock for the simulator's lifetime, so test processes
// that ctest runs in parallel take turns.
//
// SimulatedGvCamera runs the simulator in this process and fills its frames
// with the image it was last shown (the simulated cell's view at the
// waypoint the robot stands at, SimRobotDriver::SetViewSink) instead of the
// simulator's ramp: the whole GigE Vision path (GVCP control, software
// trigger, GVSP stream, aravis' receiver) with images the map and the
// odometry can use.

#include <memory>
#include <mutex>
#include <string>

#include <opencv2/core.hpp>

namespace vilc::testing {

inline constexpr const char* kGvAddress = "127.0.0.1";

// An exclusive flock on /tmp/vilc-arv-fake-gv-camera-3956.lock, held while
// the object lives.
class GvCameraLock {
 public:
  GvCameraLock();
  ~GvCameraLock();
  GvCameraLock(const GvCameraLock&) = delete;
  GvCameraLock& operator=(const GvCameraLock&) = delete;
  bool held() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

// True once a GigE Vision camera answers at `address` (polled for up to
// `timeout_s`).
bool WaitForGvCamera(const std::string& address, double timeout_s);

class SimulatedGvCamera {
 public:
  // The simulator on kGvAddress with serial number `serial`; it polls its
  // software trigger at `trigger_poll_hz` (the simulator's default is 25 Hz:
  // up to 40 ms from a trigger to the frame). Check running().
  explicit SimulatedGvCamera(const std::string& serial, double trigger_poll_hz = 1000.0);
  ~SimulatedGvCamera();
  SimulatedGvCamera(const SimulatedGvCamera&) = delete;
  SimulatedGvCamera& operator=(const SimulatedGvCamera&) = delete;

  bool running() const;
  // The image the next frames carry (8-bit grey, at most the sensor's size;
  // the frame's region is copied from its top left, the rest is black).
  void Show(const cv::Mat& grey);
  // Frames filled so far.
  int frames_filled() const;

  struct State;  // shared with the simulator's streaming thread

 private:
  GvCameraLock lock_;
  std::unique_ptr<State> state_;
};

}  // namespace vilc::testing
