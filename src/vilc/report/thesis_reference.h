#pragma once

// The thesis' results for the ILC experiment on the real robot, typed in as
// reference data for the report (thesis section 4.2.2, Tables 4.5-4.8).
// One row per speed trial (speed override 0.1 .. 0.4). Units as printed in the
// thesis: mm, mrad, s, m/s, m/s^2, N.

#include <array>

namespace vilc::report::thesis {

struct PlusMinus {
  double mean;
  double std;
};

// Thesis Table 4.5: ATE for varying TCP velocities without induced deviations
// (static baseline, rigid reference mount).
struct Table45Row {
  double speed;
  PlusMinus tcp_velocity_mps;
  PlusMinus ate_position_mm;
  PlusMinus ate_rotation_mrad;
};
inline constexpr std::array<Table45Row, 4> kTable45 = {{
    {0.1, {0.0494, 0.0014}, {0.308, 0.042}, {0.578, 0.089}},
    {0.2, {0.097, 0.008}, {0.386, 0.066}, {0.737, 0.111}},
    {0.3, {0.142, 0.018}, {0.455, 0.063}, {0.788, 0.098}},
    {0.4, {0.184, 0.033}, {0.561, 0.061}, {1.084, 0.139}},
}};

// Thesis Table 4.6: ILC convergence, first iteration whose +-5 window mean is
// below 3 mm / 4 mrad, and the window's ATE.
struct Table46Row {
  double speed;
  int position_iteration;
  PlusMinus position_mm;
  int rotation_iteration;
  PlusMinus rotation_mrad;
};
inline constexpr std::array<Table46Row, 4> kTable46 = {{
    {0.1, 30, {2.90, 0.26}, 32, {3.80, 0.56}},
    {0.2, 30, {2.92, 0.34}, 33, {3.75, 0.71}},
    {0.3, 46, {2.84, 0.62}, 52, {3.87, 0.43}},
    {0.4, 70, {2.95, 0.30}, 99, {3.98, 0.55}},
}};

// Thesis Table 4.7: dynamic ATE (high-acceleration waypoints) against TCP
// acceleration and theoretical inertia.
struct Table47Row {
  double speed;
  double tcp_acceleration_mps2;
  double inertia_n;
  PlusMinus position_mm;
  PlusMinus rotation_mrad;
};
inline constexpr std::array<Table47Row, 4> kTable47 = {{
    {0.1, 0.05, 0.02, {0.90, 2.17}, {0.47, 0.46}},
    {0.2, 0.31, 0.15, {0.95, 2.23}, {0.72, 0.82}},
    {0.3, 0.68, 0.33, {1.25, 2.48}, {1.78, 1.76}},
    {0.4, 1.2, 0.59, {1.99, 2.23}, {3.37, 2.53}},
}};

// Thesis Table 4.8: trajectory execution times (s) across the ILC iterations.
struct Table48Row {
  double speed;
  double initial;
  double iteration_1;
  double iteration_50;
  double iteration_100;
};
inline constexpr std::array<Table48Row, 4> kTable48 = {{
    {0.1, 12.20, 11.55, 11.93, 11.94},
    {0.2, 6.64, 6.26, 6.26, 6.22},
    {0.3, 4.32, 4.32, 4.54, 4.54},
    {0.4, 3.19, 3.19, 3.66, 3.82},
}};

// The row of `table` for `speed` (within 1e-6), or nullptr.
template <typename Row, size_t N>
const Row* FindRow(const std::array<Row, N>& table, double speed) {
  for (const Row& row : table) {
    if (row.speed > speed - 1e-6 && row.speed < speed + 1e-6) {
      return &row;
    }
  }
  return nullptr;
}

}  // namespace vilc::report::thesis
