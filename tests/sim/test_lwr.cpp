// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <random>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>

#include "support/alloc_counter.hpp"
#include "support/lwr_kdl.hpp"
#include "tsm/sim/lwr.hpp"

namespace {
using tsm::lwr::Joints;

Joints random_joints(std::mt19937_64& rng, double fraction = 1.0) {
  const Joints limits = tsm::lwr::position_limits();
  Joints q;
  for (int i = 0; i < 7; ++i) q(i) = std::uniform_real_distribution<double>(-fraction, fraction)(rng) * limits(i);
  return q;
}

}  // namespace

TEST_CASE("at q = 0 the flange is at (0, 0, 1.1785) pointing up", "[sim][lwr]") {
  const tsm::lwr::Pose pose = tsm::lwr::forward(Joints::Zero());
  CHECK((pose.position - Eigen::Vector3d(0, 0, 1.1785)).norm() < 1e-15);
  CHECK(pose.rotation.isIdentity(1e-15));
  // Singular there: the Jacobian loses rank (joints 1, 3, 5, 7 all turn about the same line).
  const Eigen::JacobiSVD<tsm::lwr::Jacobian> svd(tsm::lwr::jacobian(Joints::Zero()));
  CHECK(svd.singularValues()(5) < 1e-12);
}

TEST_CASE("forward kinematics agrees with orocos-kdl on 1000 random configurations", "[sim][lwr][kdl]") {
  const KDL::Chain chain = tsm::test::lwr_kdl_chain();
  KDL::ChainFkSolverPos_recursive solver(chain);
  std::mt19937_64 rng(42);
  double worst_position = 0, worst_rotation = 0;
  for (int k = 0; k < 1000; ++k) {
    const Joints q = random_joints(rng);
    KDL::JntArray joints(7);
    for (int i = 0; i < 7; ++i) joints(static_cast<unsigned>(i)) = q(i);
    KDL::Frame frame;
    REQUIRE(solver.JntToCart(joints, frame) >= 0);
    const tsm::lwr::Pose pose = tsm::lwr::forward(q);
    for (int r = 0; r < 3; ++r) {
      worst_position = std::max(worst_position, std::fabs(pose.position(r) - frame.p(r)));
      for (int c = 0; c < 3; ++c) worst_rotation = std::max(worst_rotation, std::fabs(pose.rotation(r, c) - frame.M(r, c)));
    }
  }
  std::cout << "LWR forward kinematics vs orocos-kdl, 1000 configurations: max position difference " << worst_position
            << " m, max rotation entry difference " << worst_rotation << "\n";
  CHECK(worst_position < 1e-12);
  CHECK(worst_rotation < 1e-12);
}

TEST_CASE("the geometric Jacobian agrees with central finite differences", "[sim][lwr]") {
  std::mt19937_64 rng(3);
  for (int k = 0; k < 50; ++k) {
    const Joints q = random_joints(rng);
    const tsm::lwr::Jacobian j = tsm::lwr::jacobian(q);
    const tsm::lwr::Pose pose = tsm::lwr::forward(q);
    for (int i = 0; i < 7; ++i) {
      const double h = 1e-6;
      Joints plus = q, minus = q;
      plus(i) += h;
      minus(i) -= h;
      const tsm::lwr::Pose a = tsm::lwr::forward(plus), b = tsm::lwr::forward(minus);
      const Eigen::Vector3d linear = (a.position - b.position) / (2 * h);
      // Angular: the rotation vector of R(q + h) R(q - h)^T over 2h.
      const Eigen::AngleAxisd turn(a.rotation * b.rotation.transpose());
      const Eigen::Vector3d angular = turn.axis() * turn.angle() / (2 * h);
      REQUIRE((j.block<3, 1>(0, i) - linear).norm() < 1e-8);
      REQUIRE((j.block<3, 1>(3, i) - angular).norm() < 1e-8);
    }
    (void)pose;
  }
}

TEST_CASE("IK round trips succeed in at least 99 % of random configurations", "[sim][lwr][ik]") {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> near(0, 0.1);
  int position_ok = 0, pose_ok = 0;
  const int trials = 1000;
  const Joints limits = tsm::lwr::position_limits();
  for (int k = 0; k < trials; ++k) {
    const Joints q = random_joints(rng, 0.9);
    const tsm::lwr::Pose target = tsm::lwr::forward(q);
    Joints seed = q;
    for (int i = 0; i < 7; ++i) seed(i) += near(rng);
    const tsm::lwr::IkResult p = tsm::lwr::inverse(target.position, seed);
    const tsm::lwr::IkResult f = tsm::lwr::inverse(target.position, seed, {}, &target.rotation);
    const bool p_good = p.success && (tsm::lwr::forward(p.q).position - target.position).norm() < 1e-5 &&
                        (p.q.cwiseAbs().array() <= limits.array() + 1e-12).all();
    const bool f_good = f.success && (tsm::lwr::forward(f.q).position - target.position).norm() < 1e-5 &&
                        (f.q.cwiseAbs().array() <= limits.array() + 1e-12).all();
    position_ok += p_good;
    pose_ok += f_good;
  }
  std::cout << "LWR IK round trips (seed within 0.1 rad): position " << position_ok << " / " << trials << ", full pose "
            << pose_ok << " / " << trials << "\n";
  CHECK(position_ok >= 0.99 * trials);
  CHECK(pose_ok >= 0.99 * trials);
}

TEST_CASE("an unreachable position is an IK failure with its residual", "[sim][lwr][ik]") {
  const tsm::lwr::IkResult r = tsm::lwr::inverse(Eigen::Vector3d(2.0, 0, 0.5), Joints::Constant(0.1));
  CHECK(!r.success);
  CHECK(r.residual > 0.8);
  CHECK(r.q.allFinite());
}

TEST_CASE("kinematics allocate nothing", "[sim][lwr][alloc]") {
  TSM_REQUIRE_ALLOCATION_COUNTING();
  const Joints q = Joints::Constant(0.3);
  const Eigen::Vector3d target = tsm::lwr::forward(Joints::Constant(0.35)).position;
  const std::size_t allocations = tsm::test::allocations_during([&] {
    for (int k = 0; k < 20; ++k) {
      const auto r = tsm::lwr::inverse(target, q);
      REQUIRE(r.q.allFinite());
    }
  });
  CHECK(allocations == 0);
}
