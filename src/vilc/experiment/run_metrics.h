#pragma once

// What the experiment and its summary compute from a run's records: the
// true camera poses of a simulated run, the high-acceleration waypoints of
// the dynamic ATE (thesis Table 4.7) and small statistics.

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "vilc/geometry/se3.h"
#include "vilc/session/session.h"
#include "vilc/util/status.h"

namespace vilc {

// Waypoints of highest TCP acceleration that the dynamic ATE isolates: the
// thesis takes the four peaks of its Fig. 4.4 (waypoints 7, 8, 14, 15).
inline constexpr int kHighAccelerationWaypoints = 4;

// {"position_m": position, "rotation_rad": rotation}.
nlohmann::ordered_json AteJson(double position, double rotation);

// The simulator's true camera poses at the waypoints of `run`
// (truth/camera_poses.tum); empty when the run has none, as on a real cell.
// A file with other than `waypoints` poses is an error.
StatusOr<std::vector<Pose>> ReadTruePoses(const Session& session, int run, size_t waypoints);

// |a_i| of the poses' positions; zeros where the times do not allow it.
std::vector<double> Accelerations(const std::vector<Pose>& poses, const std::vector<double>& times);

// The threshold that keeps the kHighAccelerationWaypoints largest of `a`.
double HighAccelerationThreshold(std::vector<double> a);

// Mean and sample standard deviation (0 for fewer than 2 values).
std::pair<double, double> MeanAndStd(const std::vector<double>& values);

// JSON files, written atomically (`indent` spaces, a newline at the end)
// and read with the file named in errors. A number that is not finite is
// an error naming the file and the field, and nothing is written.
Status WriteJson(const std::string& path, const nlohmann::ordered_json& json, int indent = 2);
StatusOr<nlohmann::ordered_json> ReadJson(const std::string& path);

}  // namespace vilc
