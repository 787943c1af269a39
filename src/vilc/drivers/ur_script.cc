#include "vilc/drivers/ur_script.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace vilc {
namespace {

// Register range common to CB3 and e-Series (e-Series adds 24..47).
constexpr int kMaxDoneRegister = 23;
constexpr int kMaxStandardOutput = 7;

std::string UrJointList(const JointVector& q) {
  std::string out = "[";
  for (Eigen::Index k = 0; k < q.size(); ++k) {
    if (k > 0) {
      out += ", ";
    }
    out += UrNumber(q[k]);
  }
  return out + "]";
}

void WriteUrPulse(const UrScriptOptions& o, const std::string& indent, std::string* out) {
  *out += fmt::format("{}set_standard_digital_out({}, True)\n", indent, o.trigger_output);
  *out += fmt::format("{}sleep({})\n", indent, UrNumber(o.pulse_s));
  *out += fmt::format("{}set_standard_digital_out({}, False)\n", indent, o.trigger_output);
}

void WriteUrHeader(size_t waypoints, int run, const UrScriptOptions& o, std::string* out) {
  const bool blend = o.blend_radius > 0.0;
  *out += fmt::format("def {}():\n", UrProgramName(run));
  *out += fmt::format("  # vilc run {}: {} waypoints as joint positions (rad).\n", run, waypoints);
  *out +=
      "  # movej: v = joint speed of the leading axis (rad/s), a = its acceleration\n"
      "  # (rad/s^2), r = blend radius (m; 0 = stop at the waypoint).\n";
  *out += fmt::format(
      "  # Camera trigger: a {} s pulse on standard digital output {} at each waypoint,\n",
      UrNumber(o.pulse_s), o.trigger_output);
  if (blend) {
    *out +=
        "  # started as the blend begins (a blended movej returns then); the pulse runs\n"
        "  # in a thread so that its sleep does not stop the blend.\n";
  } else {
    *out += "  # while the robot stands at the waypoint.\n";
  }
  *out += fmt::format(
      "  # End marker: output integer register {} = vilc_run + 1 once every move is done.\n",
      o.done_register);
  if (blend) {
    *out += "  thread vilc_pulse():\n";
    WriteUrPulse(o, "    ", out);
    *out += "  end\n";
  }
  *out += fmt::format("  vilc_run = {}\n", run);
  *out += fmt::format("  write_output_integer_register({}, 0)\n", o.done_register);
}

}  // namespace

Status UrScriptOptions::Validate() const {
  if (!std::isfinite(acceleration) || acceleration <= 0.0) {
    return InvalidArgument("acceleration {} rad/s^2 must be > 0", acceleration);
  }
  if (!std::isfinite(blend_radius) || blend_radius < 0.0) {
    return InvalidArgument("blend_radius {} m must be >= 0", blend_radius);
  }
  if (trigger_output < 0 || trigger_output > kMaxStandardOutput) {
    return InvalidArgument("trigger_output {} is not a standard digital output (0..{})",
                           trigger_output, kMaxStandardOutput);
  }
  if (!std::isfinite(pulse_s) || pulse_s <= 0.0) {
    return InvalidArgument("pulse length {} s must be > 0", pulse_s);
  }
  if (done_register < 0 || done_register > kMaxDoneRegister) {
    return InvalidArgument("done_register {} is not an output integer register (0..{})",
                           done_register, kMaxDoneRegister);
  }
  return Status::Ok();
}

std::vector<UrMoveSpeed> UrMoveSpeeds(const std::vector<JointVector>& commanded,
                                      double speed_override, const JointVector& max_velocity) {
  std::vector<UrMoveSpeed> speeds;
  const Eigen::Index n = max_velocity.size();
  for (size_t i = 0; i < commanded.size(); ++i) {
    UrMoveSpeed s;
    s.joint_speed = JointVector::Zero(n);
    if (i == 0 || commanded[i].size() != n || commanded[i - 1].size() != n) {
      // Unknown start: every joint may lead, so v is bounded by the slowest joint.
      s.leading_joint = -1;
      s.v = speed_override * max_velocity.minCoeff();
      s.joint_speed.setConstant(s.v);
      speeds.push_back(s);
      continue;
    }
    const JointVector delta = (commanded[i] - commanded[i - 1]).cwiseAbs();
    Eigen::Index lead = 0;
    const double largest = delta.maxCoeff(&lead);
    s.leading_joint = static_cast<int>(lead);
    // Joint k moves at v * delta_k / delta_lead: the largest v that keeps every
    // joint within its limit is min_k vmax_k * delta_lead / delta_k.
    double v_max = std::numeric_limits<double>::infinity();
    for (Eigen::Index k = 0; k < n; ++k) {
      if (delta[k] > 0.0) {
        v_max = std::min(v_max, max_velocity[k] * largest / delta[k]);
      }
    }
    if (!(largest > 0.0)) {
      v_max = max_velocity.minCoeff();  // no motion: any v within every limit
    }
    s.v = speed_override * v_max;
    for (Eigen::Index k = 0; k < n; ++k) {
      s.joint_speed[k] = largest > 0.0 ? s.v * delta[k] / largest : 0.0;
    }
    speeds.push_back(s);
  }
  return speeds;
}

std::string UrProgramName(int run) { return fmt::format("vilc_run_{}", run); }

std::string UrNumber(double value) {
  std::string text = fmt::format("{}", value);
  if (text.find_first_of("eE") != std::string::npos) {
    // Fixed notation with enough decimals for the shortest digits to survive.
    text = fmt::format("{:.40f}", value);
    while (text.back() == '0') {
      text.pop_back();
    }
  }
  if (text.find_first_of(".ni") == std::string::npos) {
    text += ".0";
  } else if (text.back() == '.') {
    text += "0";
  }
  return text;
}

std::string WriteUrScript(const std::vector<JointVector>& commanded, int run,
                          const std::vector<UrMoveSpeed>& speeds, const UrScriptOptions& options) {
  std::string out;
  WriteUrHeader(commanded.size(), run, options, &out);
  const bool blend = options.blend_radius > 0.0;
  for (size_t i = 0; i < commanded.size(); ++i) {
    const bool last = i + 1 == commanded.size();
    const double r = blend && !last ? options.blend_radius : 0.0;
    out += fmt::format("  # waypoint {}\n", i);
    out += fmt::format("  movej({}, a={}, v={}, r={})\n", UrJointList(commanded[i]),
                       UrNumber(options.acceleration), UrNumber(speeds[i].v), UrNumber(r));
    if (blend) {
      if (i > 0) {
        out += "  join vilc_pulse_thread\n";
      }
      out += "  vilc_pulse_thread = run vilc_pulse()\n";
    } else {
      WriteUrPulse(options, "  ", &out);
    }
  }
  if (blend) {
    out += "  join vilc_pulse_thread\n";
  }
  out += fmt::format("  write_output_integer_register({}, vilc_run + 1)\n", options.done_register);
  out += fmt::format("  textmsg(\"{} done\")\n", UrProgramName(run));
  out += "end\n";
  return out;
}

}  // namespace vilc
