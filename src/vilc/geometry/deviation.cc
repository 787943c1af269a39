#include "vilc/geometry/deviation.h"

#include <array>

namespace vilc {
namespace {

constexpr std::array<OdometryStatus, 6> kOdometryStatuses = {OdometryStatus::kOk,
                                                             OdometryStatus::kInvalidInput,
                                                             OdometryStatus::kTooFewMatches,
                                                             OdometryStatus::kScaleUnobservable,
                                                             OdometryStatus::kDegenerate,
                                                             OdometryStatus::kNoConvergence};

}  // namespace

const char* OdometryStatusName(OdometryStatus status) {
  switch (status) {
    case OdometryStatus::kOk:
      return "ok";
    case OdometryStatus::kInvalidInput:
      return "invalid_input";
    case OdometryStatus::kTooFewMatches:
      return "too_few_matches";
    case OdometryStatus::kScaleUnobservable:
      return "scale_unobservable";
    case OdometryStatus::kDegenerate:
      return "degenerate";
    case OdometryStatus::kNoConvergence:
      return "no_convergence";
  }
  return "unknown";
}

StatusOr<OdometryStatus> ParseOdometryStatus(const std::string& name) {
  std::string names;
  for (OdometryStatus status : kOdometryStatuses) {
    if (name == OdometryStatusName(status)) {
      return status;
    }
    names += std::string(names.empty() ? "" : ", ") + OdometryStatusName(status);
  }
  return ParseError("unknown odometry status '{}' ({})", name, names);
}

const char* DeviationStatusName(DeviationStatus status) {
  switch (status) {
    case DeviationStatus::kOk:
      return "ok";
    case DeviationStatus::kFallback:
      return "fallback";
    case DeviationStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

bool CameraDeviation::has_covariance() const {
  return covariance.allFinite() && covariance.trace() > 0.0;
}

CameraDeviation PerfectDeviation(const Pose& world_from_reference_camera,
                                 const Pose& world_from_current_camera) {
  CameraDeviation deviation;
  deviation.status = DeviationStatus::kOk;
  deviation.odometry_status = OdometryStatus::kOk;
  // T_Cj_Cgt = T_W_Cj^-1 T_W_Cgt (the inverse of M37).
  deviation.current_from_reference =
      world_from_current_camera.inverse() * world_from_reference_camera;
  return deviation;
}

}  // namespace vilc
