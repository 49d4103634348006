// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The KUKA LWR 4+ of sim/lwr.hpp built independently in orocos-kdl, the reference its
// kinematics are checked against.
#include <kdl/chain.hpp>

#include "tsm/sim/lwr.hpp"

namespace tsm::test {

// A fixed segment up to joint 1, then each joint with the offset to the next one as
// its tip.
inline KDL::Chain lwr_kdl_chain() {
  KDL::Chain chain;
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), KDL::Frame(KDL::Vector(0, 0, lwr::kOffsets[0]))));
  for (int i = 0; i < 7; ++i) {
    const Eigen::Vector3d& a = lwr::kAxes[static_cast<std::size_t>(i)];
    const double next = i + 1 < 7 ? lwr::kOffsets[static_cast<std::size_t>(i) + 1] : 0.0;
    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Vector(0, 0, 0), KDL::Vector(a.x(), a.y(), a.z()), KDL::Joint::RotAxis),
                                  KDL::Frame(KDL::Vector(0, 0, next))));
  }
  return chain;
}

}  // namespace tsm::test
