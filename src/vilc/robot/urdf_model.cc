#include "vilc/robot/urdf_model.h"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "vilc/robot/joint_table.h"
#include "vilc/util/input_limits.h"

namespace vilc {
namespace {

// A joint axis shorter than this is zero (it is normalised otherwise).
constexpr double kMinAxisNorm = 1e-12;
constexpr double kInf = std::numeric_limits<double>::infinity();

// urdfdom reports parse problems through console_bridge; collect them so the
// returned Status says what is wrong instead of printing to stderr.
class CollectingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      messages_ += messages_.empty() ? text : "; " + text;
    }
  }
  const std::string& messages() const { return messages_; }

 private:
  std::string messages_;
};

std::mutex& ConsoleMutex() {
  static std::mutex mutex;
  return mutex;
}

StatusOr<urdf::ModelInterfaceSharedPtr> ParseXml(const std::string& xml) {
  const std::lock_guard<std::mutex> lock(ConsoleMutex());
  CollectingOutputHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    return ParseError("malformed URDF: {}",
                      handler.messages().empty() ? "parser failed" : handler.messages());
  }
  return model;
}

Pose ToPose(const urdf::Pose& p) {
  const Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  return MakePose(q.normalized().toRotationMatrix(),
                  Eigen::Vector3d(p.position.x, p.position.y, p.position.z));
}

std::string LinkNames(const urdf::ModelInterface& model) {
  std::vector<std::string> names;
  for (const auto& [name, link] : model.links_) {
    names.push_back(name);
  }
  return fmt::format("{}", fmt::join(names, ", "));
}

StatusOr<std::string> DefaultTip(const urdf::ModelInterface& model) {
  std::vector<std::string> leaves;
  for (const auto& [name, link] : model.links_) {
    if (link->child_links.empty()) {
      leaves.push_back(name);
    }
  }
  if (leaves.size() == 1) {
    return leaves.front();
  }
  // ROS-Industrial names the flange frame tool0; prefer it when there are
  // several leaves (e.g. tool0 and the controller's base frame).
  if (std::find(leaves.begin(), leaves.end(), "tool0") != leaves.end()) {
    return std::string("tool0");
  }
  return InvalidArgument("the URDF has {} leaf links ({}); name the tip link", leaves.size(),
                         fmt::join(leaves, ", "));
}

// Joints from base to tip, in that order.
StatusOr<std::vector<urdf::JointConstSharedPtr>> ChainJoints(const urdf::ModelInterface& model,
                                                             const std::string& base,
                                                             const std::string& tip) {
  for (const std::string& name : {base, tip}) {
    if (!model.getLink(name)) {
      return NotFound("the URDF has no link '{}' (links: {})", name, LinkNames(model));
    }
  }
  std::vector<urdf::JointConstSharedPtr> joints;
  urdf::LinkConstSharedPtr link = model.getLink(tip);
  while (link->name != base) {
    // urdfdom accepts a joint whose parent is its child, or a loop of such
    // joints off the root's tree; the walk up from the tip would go round
    // for ever. A chain has fewer joints than the model has links.
    if (!link->parent_joint || joints.size() >= model.links_.size()) {
      return InvalidArgument("link '{}' is not below link '{}' in the URDF tree", tip, base);
    }
    joints.push_back(link->parent_joint);
    link = model.getLink(link->parent_joint->parent_link_name);
  }
  std::reverse(joints.begin(), joints.end());
  return joints;
}

// The position limits of a revolute or prismatic joint: finite, lower below
// upper, both within kMaxJointMagnitude (what a joint table accepts).
Status CheckPositionLimits(const urdf::Joint& u) {
  const double lower = u.limits->lower;
  const double upper = u.limits->upper;
  for (const auto& [value, key] : {std::pair{lower, "lower"}, std::pair{upper, "upper"}}) {
    if (!(std::abs(value) <= kMaxJointMagnitude)) {
      return InvalidArgument("joint '{}': <limit {}> = {} is outside [{}, {}] ({})", u.name, key,
                             value, -kMaxJointMagnitude, kMaxJointMagnitude,
                             u.type == urdf::Joint::PRISMATIC ? "m" : "rad, about 16 turns");
    }
  }
  if (!(lower < upper)) {
    return InvalidArgument(
        "joint '{}': <limit lower> = {} must be below upper = {} (a joint that cannot move; "
        "urdfdom reads a missing lower or upper as 0)",
        u.name, lower, upper);
  }
  return Status::Ok();
}

// URDF writes velocity = 0 when the limit is unknown (then +inf); a negative
// or implausibly fast limit is an error.
StatusOr<double> VelocityLimit(const urdf::Joint& u) {
  const bool prismatic = u.type == urdf::Joint::PRISMATIC;
  const double max = prismatic ? kMaxUrdfPrismaticVelocity : kMaxUrdfRevoluteVelocity;
  const double velocity = u.limits->velocity;
  if (velocity == 0.0) {
    return kInf;
  }
  if (!(velocity > 0.0 && velocity <= max)) {
    return InvalidArgument(
        "joint '{}': <limit velocity> = {} is outside (0, {}] ({}; 0 means unknown)", u.name,
        velocity, max, prismatic ? "m/s" : "rad/s");
  }
  return velocity;
}

StatusOr<Joint> ToMovableJoint(const urdf::Joint& u, const Pose& parent_from_joint) {
  if (u.mimic) {
    return InvalidArgument("joint '{}' mimics another joint; mimic joints are not supported",
                           u.name);
  }
  Joint joint;
  joint.name = u.name;
  joint.parent_from_joint = parent_from_joint;
  joint.type = u.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
  const Eigen::Vector3d axis(u.axis.x, u.axis.y, u.axis.z);
  if (!(axis.norm() > kMinAxisNorm)) {
    return InvalidArgument("joint '{}' has a zero axis", u.name);
  }
  joint.axis = axis.normalized();
  joint.lower = -kInf;
  joint.upper = kInf;
  joint.max_velocity = kInf;
  if (!u.limits) {
    if (u.type != urdf::Joint::CONTINUOUS) {
      return InvalidArgument("joint '{}' has no <limit>", u.name);
    }
    return joint;
  }
  if (u.type != urdf::Joint::CONTINUOUS) {
    if (Status s = CheckPositionLimits(u); !s.ok()) {
      return s;
    }
    joint.lower = u.limits->lower;
    joint.upper = u.limits->upper;
  }
  StatusOr<double> velocity = VelocityLimit(u);
  if (!velocity.ok()) {
    return velocity.status();
  }
  joint.max_velocity = *velocity;
  return joint;
}

// A joint origin farther than kMaxUrdfLinkOffset from its parent link, or
// not finite, is a corrupt file.
Status CheckOrigin(const urdf::Joint& u) {
  const urdf::Vector3& p = u.parent_to_joint_origin_transform.position;
  const double distance = Eigen::Vector3d(p.x, p.y, p.z).stableNorm();
  if (!(distance <= kMaxUrdfLinkOffset)) {
    return InvalidArgument(
        "joint '{}': <origin xyz> = ({} {} {}) is {} m from its parent link, "
        "outside [0, {}] m",
        u.name, p.x, p.y, p.z, distance, kMaxUrdfLinkOffset);
  }
  return Status::Ok();
}

StatusOr<KinematicModel> BuildModel(const urdf::ModelInterface& model,
                                    const std::vector<urdf::JointConstSharedPtr>& chain) {
  std::vector<Joint> joints;
  Pose fixed = Pose::Identity();  // fixed joints accumulated since the last movable one
  for (const urdf::JointConstSharedPtr& u : chain) {
    if (Status s = CheckOrigin(*u); !s.ok()) {
      return s;
    }
    const Pose origin = ToPose(u->parent_to_joint_origin_transform);
    switch (u->type) {
      case urdf::Joint::FIXED:
        fixed = fixed * origin;
        break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC: {
        StatusOr<Joint> joint = ToMovableJoint(*u, fixed * origin);
        if (!joint.ok()) {
          return joint.status();
        }
        joints.push_back(*joint);
        fixed = Pose::Identity();
        break;
      }
      default:
        return InvalidArgument(
            "joint '{}' is floating or planar; only revolute, continuous, "
            "prismatic and fixed joints are supported",
            u->name);
    }
  }
  if (joints.empty()) {
    return InvalidArgument("the chain has no movable joints");
  }
  return KinematicModel::Create(model.getName(), std::move(joints), fixed);
}

}  // namespace

StatusOr<KinematicModel> ParseUrdfModel(const std::string& xml, const std::string& base_link,
                                        const std::string& tip_link) {
  if (Status s = CheckStructuredText(xml, NestedSyntax::kXml, ""); !s.ok()) {
    return s;
  }
  StatusOr<urdf::ModelInterfaceSharedPtr> parsed = ParseXml(xml);
  if (!parsed.ok()) {
    return parsed.status();
  }
  // urdfdom holds a link's children by shared pointers: a joint loop (see
  // ChainJoints) is a cycle of them, never freed unless broken here.
  struct ChildLinksCleared {
    urdf::ModelInterface& model;
    ~ChildLinksCleared() {
      for (const auto& [name, link] : model.links_) {
        link->child_links.clear();
      }
    }
  } cleared{**parsed};
  const urdf::ModelInterface& model = **parsed;
  const std::string base = base_link.empty() ? model.getRoot()->name : base_link;
  std::string tip = tip_link;
  if (tip.empty()) {
    StatusOr<std::string> leaf = DefaultTip(model);
    if (!leaf.ok()) {
      return leaf.status();
    }
    tip = *leaf;
  }
  StatusOr<std::vector<urdf::JointConstSharedPtr>> chain = ChainJoints(model, base, tip);
  if (!chain.ok()) {
    return chain.status();
  }
  return BuildModel(model, *chain);
}

StatusOr<KinematicModel> LoadUrdfModel(const std::string& path, const std::string& base_link,
                                       const std::string& tip_link) {
  StatusOr<std::string> xml = ReadBoundedTextFile(path);
  if (!xml.ok()) {
    return xml.status();
  }
  StatusOr<KinematicModel> model = ParseUrdfModel(*xml, base_link, tip_link);
  if (!model.ok()) {
    return Status(model.status().code(), path + ": " + model.status().message());
  }
  return model;
}

}  // namespace vilc
