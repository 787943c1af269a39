#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/app/cli_testing.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using testing::Vilc;

// One TUM line's values, as the test writes them.
struct Row {
  double t;
  Eigen::Vector3d p;
  Eigen::Vector4d q;  // x y z w, unit
};

std::string Tum(const std::vector<Row>& rows) {
  std::string text = "# t tx ty tz qx qy qz qw\n";
  for (const Row& r : rows) {
    text += fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", r.t,
                        r.p.x(), r.p.y(), r.p.z(), r.q[0], r.q[1], r.q[2], r.q[3]);
  }
  return text;
}

// Rotation matrix of a unit quaternion (x, y, z, w), written out.
Eigen::Matrix3d Rotation(const Eigen::Vector4d& q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  Eigen::Matrix3d R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),  //
      2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),   //
      2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y);
  return R;
}

double Angle(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d axis(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * axis.norm(), 0.5 * (R.trace() - 1.0));
}

std::vector<Eigen::Vector3d> Velocities(const std::vector<Eigen::Vector3d>& p,
                                        const std::vector<double>& t) {
  const size_t n = p.size();
  std::vector<Eigen::Vector3d> v(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t a = i == 0 ? 0 : i - 1;
    const size_t b = i + 1 == n ? n - 1 : i + 1;
    v[i] = (p[b] - p[a]) / (t[b] - t[a]);
  }
  return v;
}

struct Expected {
  double position = 0, rotation = 0, velocity = 0;
};

// Thesis eqs. 2.36-2.41 with M56 velocities, on already associated rows;
// the estimate first goes through (A_R, A_t).
Expected Independent(const std::vector<Row>& ref, const std::vector<Row>& est,
                     const Eigen::Matrix3d& A_R = Eigen::Matrix3d::Identity(),
                     const Eigen::Vector3d& A_t = Eigen::Vector3d::Zero()) {
  std::vector<Eigen::Vector3d> p, ph;
  std::vector<double> t, th;
  std::vector<Eigen::Matrix3d> R, Rh;
  for (size_t i = 0; i < ref.size(); ++i) {
    p.push_back(ref[i].p);
    t.push_back(ref[i].t);
    R.push_back(Rotation(ref[i].q.normalized()));
    ph.push_back(A_R * est[i].p + A_t);
    th.push_back(est[i].t);
    Rh.push_back(A_R * Rotation(est[i].q.normalized()));
  }
  const auto v = Velocities(p, t);
  const auto vh = Velocities(ph, th);
  Expected e;
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Matrix3d dR = R[i] * Rh[i].transpose();
    e.position += (p[i] - dR * ph[i]).squaredNorm();
    e.rotation += std::pow(Angle(dR), 2);
    e.velocity += (v[i] - dR * vh[i]).squaredNorm();
  }
  const double n = static_cast<double>(p.size());
  return {std::sqrt(e.position / n), std::sqrt(e.rotation / n), std::sqrt(e.velocity / n)};
}

Eigen::Vector4d RandomQuaternion(std::mt19937_64& rng, double spread) {
  std::normal_distribution<double> normal(0.0, spread);
  Eigen::Vector4d q(normal(rng), normal(rng), normal(rng), 1.0);
  return q.normalized();
}

class MetricsAteTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 0.002);
    for (int i = 0; i < 30; ++i) {
      const double t = 0.5 * i;
      const Eigen::Vector3d p(0.3 + 0.1 * std::cos(0.3 * i), 0.1 * std::sin(0.3 * i),
                              0.5 + 0.01 * i);
      reference_.push_back({t, p, RandomQuaternion(rng, 0.3)});
      // The estimate: noisy pose, stamped up to 3 ms off.
      estimate_.push_back({t + 0.003 * std::sin(i),
                           p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)),
                           (reference_.back().q + 0.01 * RandomQuaternion(rng, 1.0)).normalized()});
    }
  }

  nlohmann::json Run(const std::string& align) {
    const std::string a = dir_.Write("a.tum", Tum(reference_));
    // An extra estimate far from any reference stamp is not associated.
    std::vector<Row> est = estimate_;
    est.push_back({100.0, Eigen::Vector3d::Zero(), Eigen::Vector4d(0, 0, 0, 1)});
    const std::string b = dir_.Write("b.tum", Tum(est));
    const auto run =
        Vilc({"metrics", "ate", "--reference", a, "--estimate", b, "--align", align, "--json"});
    EXPECT_EQ(run.code, 0) << run.err;
    return nlohmann::json::parse(run.out);
  }

  testing::TempDir dir_;
  std::vector<Row> reference_;
  std::vector<Row> estimate_;
};

// Acceptance 4: `vilc metrics ate` agrees with the independent computation
// above within 1e-12.
TEST_F(MetricsAteTest, AlignNoneMatchesIndependentComputation) {
  const nlohmann::json j = Run("none");
  const Expected e = Independent(reference_, estimate_);
  EXPECT_EQ(j["pairs"].get<int>(), 30);
  EXPECT_NEAR(j["ate_position_m"].get<double>(), e.position, 1e-12);
  EXPECT_NEAR(j["ate_rotation_rad"].get<double>(), e.rotation, 1e-12);
  EXPECT_NEAR(j["ate_velocity_mps"].get<double>(), e.velocity, 1e-12);
  EXPECT_GT(e.position, 1e-3);
  std::cout << "metrics ate --align none: |differences| "
            << std::abs(j["ate_position_m"].get<double>() - e.position) << " m, "
            << std::abs(j["ate_rotation_rad"].get<double>() - e.rotation) << " rad, "
            << std::abs(j["ate_velocity_mps"].get<double>() - e.velocity) << " m/s\n";
}

// The rigid alignment by the SVD of the cross-covariance (Umeyama, no scale).
TEST_F(MetricsAteTest, AlignSe3MatchesIndependentUmeyama) {
  // Move the estimate far away so that the alignment matters.
  const Eigen::Matrix3d turn = Rotation(Eigen::Vector4d(0.1, -0.2, 0.3, 0.9).normalized());
  const Eigen::Vector3d shift(0.4, -0.1, 0.25);
  for (Row& r : estimate_) {
    r.p = turn * r.p + shift;
    Eigen::Quaterniond q(r.q[3], r.q[0], r.q[1], r.q[2]);
    q = Eigen::Quaterniond(turn) * q;
    r.q = Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
  }
  const nlohmann::json j = Run("se3");
  Eigen::Vector3d mean_ref = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_est = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < reference_.size(); ++i) {
    mean_ref += reference_[i].p / 30.0;
    mean_est += estimate_[i].p / 30.0;
  }
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < reference_.size(); ++i) {
    H += (reference_[i].p - mean_ref) * (estimate_[i].p - mean_est).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  S(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d A_R = svd.matrixU() * S * svd.matrixV().transpose();
  const Eigen::Vector3d A_t = mean_ref - A_R * mean_est;
  const Expected e = Independent(reference_, estimate_, A_R, A_t);
  EXPECT_NEAR(j["ate_position_m"].get<double>(), e.position, 1e-12);
  EXPECT_NEAR(j["ate_rotation_rad"].get<double>(), e.rotation, 1e-12);
  EXPECT_NEAR(j["ate_velocity_mps"].get<double>(), e.velocity, 1e-12);
  EXPECT_LT(e.position, 0.02);
  std::cout << "metrics ate --align se3: |differences| "
            << std::abs(j["ate_position_m"].get<double>() - e.position) << " m, "
            << std::abs(j["ate_rotation_rad"].get<double>() - e.rotation) << " rad, "
            << std::abs(j["ate_velocity_mps"].get<double>() - e.velocity) << " m/s\n";
  // Without the alignment the error is the ~0.4 m displacement.
  EXPECT_GT(Run("none")["ate_position_m"].get<double>(), 0.2);
}

TEST_F(MetricsAteTest, BadInput) {
  const std::string a = dir_.Write("a.tum", Tum(reference_));
  auto run = Vilc({"metrics", "ate", "--reference", a, "--estimate", a, "--align", "sim3"});
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("--align must be none or se3"), std::string::npos) << run.err;
  run = Vilc({"metrics", "ate", "--reference", a, "--estimate", dir_ / "missing.tum"});
  EXPECT_EQ(run.code, 2);
  std::vector<Row> late = reference_;
  for (Row& r : late) {
    r.t += 1000.0;
  }
  const std::string b = dir_.Write("b.tum", Tum(late));
  run = Vilc({"metrics", "ate", "--reference", a, "--estimate", b});
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("only 0 poses associated"), std::string::npos) << run.err;
}

}  // namespace
}  // namespace vilc
