#include "vilc/drivers/gv_camera_testing.h"

#include <arv.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <thread>

namespace vilc::testing {

namespace {
constexpr const char* kGvLock = "/tmp/vilc-arv-fake-gv-camera-3956.lock";
}  // namespace

GvCameraLock::GvCameraLock() {
  fd_ = open(kGvLock, O_CREAT | O_RDWR | O_CLOEXEC, 0666);
  if (fd_ >= 0 && flock(fd_, LOCK_EX) != 0) {
    close(fd_);
    fd_ = -1;
  }
}

GvCameraLock::~GvCameraLock() {
  if (fd_ >= 0) {
    close(fd_);  // releases the lock
  }
}

bool WaitForGvCamera(const std::string& address, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (ArvCamera* probe = arv_camera_new(address.c_str(), nullptr)) {
      g_object_unref(probe);
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

struct SimulatedGvCamera::State {
  ArvGvFakeCamera* gv = nullptr;
  mutable std::mutex mutex;
  cv::Mat view;
  int filled = 0;
};

namespace {

// ArvFakeCameraFillPattern: the frame's Mono8 region from the top left of
// the shown view. aravis has set the buffer's size and allocated its payload
// (arv_fake_camera_fill_buffer) before it calls this.
void FillWithView(ArvBuffer* buffer, void* data, guint32 /*exposure_us*/, guint32 /*gain*/,
                  ArvPixelFormat pixel_format) {
  auto* state = static_cast<SimulatedGvCamera::State*>(data);
  size_t size = 0;
  auto* pixels = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const int width = arv_buffer_get_image_width(buffer);
  const int height = arv_buffer_get_image_height(buffer);
  if (pixels == nullptr || pixel_format != ARV_PIXEL_FORMAT_MONO_8) {
    return;
  }
  cv::Mat frame(height, width, CV_8UC1, pixels);
  frame.setTo(0);
  std::lock_guard<std::mutex> hold(state->mutex);
  if (!state->view.empty()) {
    const cv::Rect region(0, 0, std::min(width, state->view.cols),
                          std::min(height, state->view.rows));
    state->view(region).copyTo(frame(region));
  }
  ++state->filled;
}

}  // namespace

SimulatedGvCamera::SimulatedGvCamera(const std::string& serial, double trigger_poll_hz)
    : state_(std::make_unique<State>()) {
  if (!lock_.held()) {
    return;
  }
  state_->gv = arv_gv_fake_camera_new(kGvAddress, serial.c_str());
  if (state_->gv == nullptr || !arv_gv_fake_camera_is_running(state_->gv)) {
    return;
  }
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(state_->gv);
  arv_fake_camera_set_trigger_frequency(fake, trigger_poll_hz);
  arv_fake_camera_set_fill_pattern(fake, FillWithView, state_.get());
  WaitForGvCamera(kGvAddress, 5.0);
}

SimulatedGvCamera::~SimulatedGvCamera() {
  if (state_->gv != nullptr) {
    g_object_unref(state_->gv);  // stops the simulator's threads
  }
}

bool SimulatedGvCamera::running() const {
  return state_->gv != nullptr && arv_gv_fake_camera_is_running(state_->gv);
}

void SimulatedGvCamera::Show(const cv::Mat& grey) {
  std::lock_guard<std::mutex> hold(state_->mutex);
  state_->view = grey.clone();
}

int SimulatedGvCamera::frames_filled() const {
  std::lock_guard<std::mutex> hold(state_->mutex);
  return state_->filled;
}

}  // namespace vilc::testing
