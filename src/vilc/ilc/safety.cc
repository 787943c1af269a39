#include "vilc/ilc/safety.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

namespace vilc {
namespace {

// Halvings of a waypoint's change before it is set to zero.
constexpr int kMaxHalvings = 10;
// Relative slack on the velocity and acceleration bounds for rounding.
constexpr double kBoundSlack = 1e-12;

double Velocity(const Eigen::MatrixXd& u, const Eigen::VectorXd& dt, Eigen::Index i,
                Eigen::Index k) {
  return (u(i, k) - u(i - 1, k)) / dt[i];
}

double Acceleration(const Eigen::MatrixXd& u, const Eigen::VectorXd& dt, Eigen::Index i,
                    Eigen::Index k) {
  return 2.0 * (Velocity(u, dt, i + 1, k) - Velocity(u, dt, i, k)) / (dt[i] + dt[i + 1]);
}

}  // namespace

std::vector<std::string> SafetyFlagNames(uint32_t flags) {
  static const std::pair<uint32_t, const char*> flag_names[] = {
      {kFlagClampedStep, "clamped_step"},
      {kFlagClampedLimit, "clamped_limit"},
      {kFlagScaledVelocity, "scaled_velocity"},
      {kFlagScaledAcceleration, "scaled_acceleration"},
      {kFlagNonFiniteUpdate, "non_finite_update"},
      {kFlagKeptCommand, "kept_command"},
      {kFlagFallbackEstimate, "fallback_estimate"},
      {kFlagPreviousWaypointError, "previous_waypoint_error"},
      {kFlagRolledBack, "rolled_back"},
      {kFlagRefused, "refused"},
  };
  std::vector<std::string> names;
  for (const auto& [bit, name] : flag_names) {
    if ((flags & bit) != 0U) {
      names.emplace_back(name);
    }
  }
  return names;
}

Status SafetyOptions::Validate() const {
  if (Status s = CheckRange("limit_margin", limit_margin, kLimitMarginRange); !s.ok()) {
    return s;
  }
  if (Status s = CheckRange("max_step", max_step, kMaxStepRange); !s.ok()) {
    return s;
  }
  for (const auto& [limits, field] :
       {std::pair{&max_velocity, "max_velocity"}, {&max_acceleration, "max_acceleration"}}) {
    for (Eigen::Index k = 0; k < limits->size(); ++k) {
      if (Status s = CheckRange(fmt::format("{}[{}]", field, k), (*limits)[k], kJointRateRange);
          !s.ok()) {
        return s;
      }
    }
  }
  return Status::Ok();
}

StatusOr<SafetyProjector> SafetyProjector::Create(const JointVector& lower,
                                                  const JointVector& upper,
                                                  const Eigen::VectorXd& dt,
                                                  SafetyOptions options) {
  if (Status status = options.Validate(); !status.ok()) {
    return status;
  }
  const Eigen::Index n = lower.size();
  if (n == 0 || upper.size() != n || !lower.allFinite() || !upper.allFinite() ||
      !(lower.array() <= upper.array()).all()) {
    return InvalidArgument("safety needs finite joint limits with lower <= upper");
  }
  // The margin must leave room inside every joint's limits, or no command
  // could ever change.
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!(upper[k] - lower[k] > 2.0 * options.limit_margin)) {
      return InvalidArgument(
          "limit_margin {} leaves no room inside the limits [{}, {}] of joint {}: it must be less "
          "than half of their span",
          options.limit_margin, lower[k], upper[k], k + 1);
    }
  }
  if ((options.max_velocity.size() > 0 && options.max_velocity.size() != n) ||
      (options.max_acceleration.size() > 0 && options.max_acceleration.size() != n)) {
    return InvalidArgument("velocity/acceleration limits need one value per joint ({})", n);
  }
  if (dt.size() == 0 || !dt.allFinite() ||
      (dt.size() > 1 && !(dt.tail(dt.size() - 1).array() > 0.0).all())) {
    return InvalidArgument("waypoint time steps must be finite and positive");
  }
  return SafetyProjector(lower, upper, dt, std::move(options));
}

SafetyProjector::Bounds SafetyProjector::BoundsOf(const Eigen::MatrixXd& current,
                                                  Eigen::Index k) const {
  Bounds bounds;
  const Eigen::Index count = current.rows();
  if (options_.max_velocity.size() > 0) {
    bounds.velocity.assign(static_cast<size_t>(count), 0.0);
    for (Eigen::Index i = 1; i < count; ++i) {
      bounds.velocity[i] =
          std::max(options_.max_velocity[k], std::abs(Velocity(current, dt_, i, k))) *
          (1.0 + kBoundSlack);
    }
  }
  if (options_.max_acceleration.size() > 0) {
    bounds.acceleration.assign(static_cast<size_t>(count), 0.0);
    for (Eigen::Index i = 1; i + 1 < count; ++i) {
      bounds.acceleration[i] =
          std::max(options_.max_acceleration[k], std::abs(Acceleration(current, dt_, i, k))) *
          (1.0 + kBoundSlack);
    }
  }
  return bounds;
}

void SafetyProjector::Violations(const Eigen::MatrixXd& next, Eigen::Index k, const Bounds& bounds,
                                 std::vector<Violation>* out) const {
  out->clear();
  const Eigen::Index count = next.rows();
  if (!bounds.velocity.empty()) {
    for (Eigen::Index i = 1; i < count; ++i) {
      if (std::abs(Velocity(next, dt_, i, k)) > bounds.velocity[i]) {
        out->push_back({0, i});
      }
    }
  }
  if (!bounds.acceleration.empty()) {
    for (Eigen::Index i = 1; i + 1 < count; ++i) {
      if (std::abs(Acceleration(next, dt_, i, k)) > bounds.acceleration[i]) {
        out->push_back({1, i});
      }
    }
  }
}

Status SafetyProjector::CheckProjectInput(const Eigen::MatrixXd& current,
                                          const Eigen::MatrixXd& candidate) const {
  const Eigen::Index count = current.rows();
  const Eigen::Index n = current.cols();
  if (count != dt_.size() || n != lower_.size() || candidate.rows() != count ||
      candidate.cols() != n) {
    return InvalidArgument("safety projection: expected {} waypoints of {} joints", dt_.size(),
                           lower_.size());
  }
  for (Eigen::Index i = 0; i < count; ++i) {
    for (Eigen::Index k = 0; k < n; ++k) {
      if (!std::isfinite(current(i, k)) || current(i, k) < lower_[k] || current(i, k) > upper_[k]) {
        return InvalidArgument("current command at waypoint {} joint {} is outside the limits", i,
                               k + 1);
      }
    }
  }
  return Status::Ok();
}

// Steps 1-2 of M51, element by element: x = clamp(u', u - max_step,
// u + max_step), then x = clamp(x, min(lower + m, u), max(upper - m, u)).
// Returns the change x - u (0 where u' is not finite).
Eigen::MatrixXd SafetyProjector::ClipToBox(const Eigen::MatrixXd& current,
                                           const Eigen::MatrixXd& candidate,
                                           std::vector<uint32_t>* flags) const {
  const Eigen::Index count = current.rows();
  const Eigen::Index n = current.cols();
  Eigen::MatrixXd change = Eigen::MatrixXd::Zero(count, n);
  for (Eigen::Index i = 0; i < count; ++i) {
    for (Eigen::Index k = 0; k < n; ++k) {
      const double u = current(i, k);
      double x = candidate(i, k);
      if (!std::isfinite(x)) {
        (*flags)[i] |= kFlagNonFiniteUpdate;
        continue;
      }
      const double step = options_.max_step;
      if (x > u + step || x < u - step) {
        (*flags)[i] |= kFlagClampedStep;
        x = std::clamp(x, u - step, u + step);
      }
      const double low = std::min(lower_[k] + options_.limit_margin, u);
      const double high = std::max(upper_[k] - options_.limit_margin, u);
      if (x > high || x < low) {
        (*flags)[i] |= kFlagClampedLimit;
        x = std::clamp(x, low, high);
      }
      change(i, k) = x - u;
    }
  }
  return change;
}

// Step 3 of M51 for joint k: while a velocity v_i = (u[i] - u[i-1]) / dt_i
// or acceleration a_i = 2 (v_{i+1} - v_i) / (dt_i + dt_{i+1}) exceeds its
// bound, halve the change of the waypoints it involves (after kMaxHalvings
// halvings the change is 0, and u_j satisfies every bound). Then the
// rounding guard; a joint that still violates a bound keeps u_j.
void SafetyProjector::ShrinkJoint(const Eigen::MatrixXd& current, Eigen::Index k,
                                  Eigen::MatrixXd* change, Eigen::MatrixXd* next,
                                  std::vector<uint32_t>* flags) const {
  const Eigen::Index count = current.rows();
  std::vector<Violation> violations;
  std::vector<int> halvings(static_cast<size_t>(count), 0);
  std::vector<char> shrink(static_cast<size_t>(count));
  const Bounds bounds = BoundsOf(current, k);
  for (int pass = 0; pass <= kMaxHalvings + 1; ++pass) {
    Violations(*next, k, bounds, &violations);
    if (violations.empty()) {
      break;
    }
    std::fill(shrink.begin(), shrink.end(), 0);
    for (const Violation& v : violations) {
      const Eigen::Index first = v.index - 1;
      const Eigen::Index last = v.kind == 0 ? v.index : v.index + 1;
      for (Eigen::Index m = first; m <= last; ++m) {
        shrink[m] = 1;
        (*flags)[m] |= v.kind == 0 ? kFlagScaledVelocity : kFlagScaledAcceleration;
      }
    }
    for (Eigen::Index m = 0; m < count; ++m) {
      if (shrink[m] == 0) {
        continue;
      }
      (*change)(m, k) = ++halvings[m] > kMaxHalvings ? 0.0 : 0.5 * (*change)(m, k);
      (*next)(m, k) = current(m, k) + (*change)(m, k);
    }
  }
  GuardRounding(current, k, next);
  Violations(*next, k, bounds, &violations);
  if (!violations.empty()) {
    // Cannot happen (the last command satisfies every bound), but never
    // return an unsafe command: keep the joint as it was.
    next->col(k) = current.col(k);
  }
}

// Rounding guard: u + change may land one ulp beyond the step or box.
void SafetyProjector::GuardRounding(const Eigen::MatrixXd& current, Eigen::Index k,
                                    Eigen::MatrixXd* next) const {
  for (Eigen::Index i = 0; i < current.rows(); ++i) {
    const double u = current(i, k);
    double& x = (*next)(i, k);
    x = std::clamp(x, std::min(lower_[k] + options_.limit_margin, u),
                   std::max(upper_[k] - options_.limit_margin, u));
    while (std::abs(x - u) > options_.max_step) {
      x = std::nextafter(x, u);
    }
  }
}

StatusOr<Eigen::MatrixXd> SafetyProjector::Project(const Eigen::MatrixXd& current,
                                                   const Eigen::MatrixXd& candidate,
                                                   std::vector<uint32_t>* flags) const {
  if (Status status = CheckProjectInput(current, candidate); !status.ok()) {
    return status;
  }
  flags->assign(current.rows(), kFlagNone);
  // 1-2: clip into the box of step and limits.
  Eigen::MatrixXd change = ClipToBox(current, candidate, flags);
  // 3: shrink changes until the velocity and acceleration constraints hold.
  Eigen::MatrixXd next = current + change;
  for (Eigen::Index k = 0; k < current.cols(); ++k) {
    ShrinkJoint(current, k, &change, &next, flags);
  }
  return next;
}

Status SafetyProjector::Check(const Eigen::MatrixXd& current, const Eigen::MatrixXd& next) const {
  const Eigen::Index count = current.rows();
  const Eigen::Index n = current.cols();
  if (next.rows() != count || next.cols() != n || count != dt_.size() || n != lower_.size()) {
    return InvalidArgument("wrong sizes");
  }
  constexpr double kTolerance = 1e-9;
  for (Eigen::Index i = 0; i < count; ++i) {
    for (Eigen::Index k = 0; k < n; ++k) {
      const double u = current(i, k);
      const double x = next(i, k);
      if (!std::isfinite(x)) {
        return InvalidArgument("waypoint {} joint {} is not finite", i, k + 1);
      }
      if (std::abs(x - u) > options_.max_step * (1.0 + kTolerance)) {
        return InvalidArgument("waypoint {} joint {} moves by {} > max_step", i, k + 1, x - u);
      }
      if (x < std::min(lower_[k] + options_.limit_margin, u) - kTolerance ||
          x > std::max(upper_[k] - options_.limit_margin, u) + kTolerance) {
        return InvalidArgument("waypoint {} joint {} = {} outside the limits", i, k + 1, x);
      }
    }
  }
  std::vector<Violation> violations;
  for (Eigen::Index k = 0; k < n; ++k) {
    Violations(next, k, BoundsOf(current, k), &violations);
    if (!violations.empty()) {
      return InvalidArgument("joint {} exceeds its {} limit at waypoint {}", k + 1,
                             violations[0].kind == 0 ? "velocity" : "acceleration",
                             violations[0].index);
    }
  }
  return Status::Ok();
}

}  // namespace vilc
