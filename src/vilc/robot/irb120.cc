#include "vilc/robot/irb120.h"

#include <numbers>

namespace vilc {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kHalfPi = kPi / 2.0;
constexpr double Deg(double degrees) { return degrees * kPi / 180.0; }

}  // namespace

std::vector<DhRow> Irb120DhTable() {
  // theta_2 offset -90 deg puts the upper arm vertical at q2 = 0; theta_6
  // offset 180 deg aligns DH frame 6 with the vendor's (and tool0's) flange frame.
  return {
      {0.0, -kHalfPi, 0.290, 0.0}, {0.270, 0.0, 0.0, -kHalfPi}, {0.070, -kHalfPi, 0.0, 0.0},
      {0.0, kHalfPi, 0.302, 0.0},  {0.0, -kHalfPi, 0.0, 0.0},   {0.0, 0.0, 0.072, kPi},
  };
}

std::vector<JointLimit> Irb120JointLimits() {
  return {
      {Deg(-165.0), Deg(165.0), Deg(250.0)}, {Deg(-110.0), Deg(110.0), Deg(250.0)},
      {Deg(-110.0), Deg(70.0), Deg(250.0)},  {Deg(-160.0), Deg(160.0), Deg(320.0)},
      {Deg(-120.0), Deg(120.0), Deg(320.0)}, {Deg(-400.0), Deg(400.0), Deg(420.0)},
  };
}

KinematicModel Irb120Model() {
  StatusOr<KinematicModel> model = KinematicModel::FromDh(
      "abb_irb120", Irb120DhTable(), DhConvention::kStandard, Irb120JointLimits());
  VILC_CHECK(model.ok(), "built-in IRB 120 model: {}", model.status().ToString());
  return std::move(model).value();
}

}  // namespace vilc
