#pragma once

// The built-in IRB 120 as an orocos-kdl chain, for tests and benchmarks that
// use KDL as an independent reference. KDL's Frame::DH is
// Rz(theta) Tz(d) Tx(a) Rx(alpha) and a segment's pose is RotZ(q) * f_tip,
// so the DH theta offset goes into f_tip.

#include <kdl/chain.hpp>

#include "vilc/robot/irb120.h"

namespace vilc::testing {

inline KDL::Chain Irb120KdlChain() {
  KDL::Chain chain;
  for (const DhRow& row : Irb120DhTable()) {
    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                  KDL::Frame::DH(row.a, row.alpha, row.d, row.theta_offset)));
  }
  return chain;
}

}  // namespace vilc::testing
