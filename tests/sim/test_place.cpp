// SPDX-License-Identifier: BSD-3-Clause
#include <catch2/catch.hpp>
#include <cmath>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>

#include "support/lwr_kdl.hpp"
#include "tsm/base/errors.hpp"
#include "tsm/formats/task_io.hpp"
#include "tsm/sim/place.hpp"
#include "tsm/sim/robot.hpp"

namespace {
Eigen::Matrix3d rotation_at(const tsm::Trajectory& tr, Eigen::Index k) {
  return Eigen::Quaterniond(tr.y(k, 3), tr.y(k, 4), tr.y(k, 5), tr.y(k, 6)).toRotationMatrix();
}
double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle();
}
}  // namespace

TEST_CASE("place demonstrations carry the tool from the home pose to the target's pose", "[sim][place]") {
  const auto task = tsm::load_task(TSM_SOURCE_DIR "/data/tasks/place.yaml");
  REQUIRE(task->orientations().size() == 1);
  CHECK(task->orientations()[0].columns == std::array<std::string, 4>{"qw", "qx", "qy", "qz"});
  const auto demos = task->demonstrations(1);
  REQUIRE(demos.size() == 27);
  const tsm::PlaceTask place;
  const tsm::lwr::Pose home = tsm::lwr::forward(tsm::lwr::home());
  for (const auto& d : demos) {
    const tsm::Trajectory& tr = d.trajectory;
    const Eigen::VectorXd& q = d.entry.query;
    REQUIRE(tr.samples() == 301);
    CHECK((tr.y.row(0).head<3>().transpose() - home.position).norm() < 1e-12);
    CHECK(angle_between(rotation_at(tr, 0), home.rotation) < 1e-7);
    CHECK((tr.y.row(300).head<3>().transpose() - Eigen::Vector3d(q(0), q(1), 0.12)).norm() < 1e-12);
    CHECK(angle_between(rotation_at(tr, 300), place.target_rotation(q(2))) < 1e-7);
    // Half way through the transfer (u = 1/2, m = 1/2): the tilt's peak, about x, on
    // top of half the turn.
    const Eigen::Matrix3d half_turn =
        Eigen::AngleAxisd(0.5 * q(2), Eigen::Vector3d::UnitZ()).toRotationMatrix() * home.rotation;
    CHECK(angle_between(rotation_at(tr, 105), half_turn) == Approx(0.35).epsilon(1e-9));
    for (Eigen::Index k = 0; k < tr.samples(); ++k) {
      CHECK(std::fabs(tr.y.row(k).tail<4>().norm() - 1) < 1e-12);
      if (k > 0) CHECK(tr.y.row(k).tail<4>().dot(tr.y.row(k - 1).tail<4>()) > 0);
    }
  }
}

TEST_CASE("executing the place truth reaches the target's pose; an off yaw is scored by its angle", "[sim][place]") {
  const tsm::PlaceTask task;
  const Eigen::Vector3d target(0.6, -0.1, 0.8);
  tsm::Trajectory joints;
  const tsm::TaskReport ok = task.run(task.truth(target), target, "truth.csv", &joints);
  CHECK(ok.success);
  CHECK(ok.number("final_error") < 1e-5);
  CHECK(ok.number("final_orientation_error") < 1e-5);
  CHECK(ok.number("ik_failures") == 0);
  CHECK(ok.number("velocity_violations") == 0);
  CHECK(ok.number("max_quaternion_norm_error") < 1e-12);
  CHECK(ok.number("path_position_rmse") < 1e-5);
  CHECK(ok.number("path_orientation_rmse") < 1e-5);
  // The final joints by orocos-kdl's own forward kinematics: the target's pose.
  const KDL::Chain chain = tsm::test::lwr_kdl_chain();  // the solver keeps a reference to it
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::JntArray last(7);
  for (int i = 0; i < 7; ++i) last(i) = joints.y(300, i);
  KDL::Frame frame;
  REQUIRE(fk.JntToCart(last, frame) >= 0);
  CHECK((Eigen::Vector3d(frame.p.x(), frame.p.y(), frame.p.z()) - Eigen::Vector3d(0.6, -0.1, 0.12)).norm() < 1e-5);
  Eigen::Matrix3d kdl_rotation;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) kdl_rotation(r, c) = frame.M(r, c);
  CHECK(angle_between(kdl_rotation, task.target_rotation(0.8)) < 1e-5);
  // The truth of another yaw: the position is right, the orientation 0.1 rad off.
  const tsm::TaskReport off = task.run(task.truth(Eigen::Vector3d(0.6, -0.1, 0.9)), target, "off.csv");
  CHECK(off.number("final_error") < 1e-5);
  CHECK(off.number("final_orientation_error") == Approx(0.1).epsilon(1e-4));
  CHECK(!off.success);
  // Along the way the yaw is off by m(u) 0.1 during the transfer and 0.1 in the
  // descent: the path's orientation RMSE is that angle's RMS over the samples.
  double squares = 0;
  for (int k = 0; k <= 300; ++k) {
    const double u = std::min(k / 210.0, 1.0);
    squares += std::pow(0.1 * tsm::minimum_jerk(0, 1, u), 2);
  }
  const double rms = std::sqrt(squares / 301);
  CHECK(off.number("path_orientation_rmse") == Approx(rms).epsilon(1e-3));
  CHECK(off.cost == Approx(1 + 0.05 * (0.1 + rms) + off.number("path_position_rmse") + off.number("final_error")).epsilon(1e-9));
}

TEST_CASE("place normalizes a trajectory's quaternions, reports how far off they were, and refuses |q| < 0.5",
          "[sim][place]") {
  const tsm::PlaceTask task;
  const Eigen::Vector3d target(0.5, 0.1, -0.5);
  tsm::Trajectory scaled = task.truth(target);
  scaled.y.rightCols<4>() *= 1.3;
  const tsm::TaskReport r = task.run(scaled, target, "scaled.csv");
  CHECK(r.success);
  CHECK(r.number("max_quaternion_norm_error") == Approx(0.3));
  scaled.y.rightCols<4>() *= 0.1;
  scaled.lines.assign(static_cast<std::size_t>(scaled.samples()), 0);
  for (std::size_t k = 0; k < scaled.lines.size(); ++k) scaled.lines[k] = static_cast<int>(k) + 2;
  CHECK_THROWS_WITH(task.run(scaled, target, "small.csv"),
                    Catch::Contains("small.csv:2: the flange quaternion at t = 0 has |q| = 0.13"));
  tsm::Trajectory positions = task.truth(target);
  positions.dof_names[3] = "w";
  CHECK_THROWS_AS(task.run(positions, target, "w.csv"), tsm::InputError);
  CHECK_THROWS_AS(task.run(task.truth(target), Eigen::Vector2d(1, 2), "w.csv"), tsm::UsageError);
}

// Tagged [kdl-eigen]: not under AddressSanitizer, where Eigen allocates with its own
// aligned malloc (Eigen/src/Core/util/Memory.h turns EIGEN_MALLOC_ALREADY_ALIGNED off
// under __SANITIZE_ADDRESS__) while Debian's liborocos-kdl, built without it, allocates
// the solver's vectors with plain malloc: the LMA solver's resizes then free them
// through the instrumented binary's Eigen and ASan reports an overflow that is this
// mismatch, not a defect of either.
TEST_CASE("the LWR's 6-D inverse kinematics reaches the place poses as orocos-kdl's LMA solver does",
          "[sim][place][kdl][kdl-eigen]") {
  // Every 30th sample of three place movements: both solvers from the same seed (the
  // previous sample's solution) must reach the pose, checked by KDL's forward kinematics.
  const tsm::PlaceTask task;
  const KDL::Chain chain = tsm::test::lwr_kdl_chain();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainIkSolverPos_LMA lma(chain, 1e-8, 1000);
  auto pose_error = [&](const tsm::lwr::Joints& q, const Eigen::Vector3d& p, const Eigen::Matrix3d& r) {
    KDL::JntArray j(7);
    for (int i = 0; i < 7; ++i) j(i) = q(i);
    KDL::Frame f;
    fk.JntToCart(j, f);
    Eigen::Matrix3d m;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) m(a, b) = f.M(a, b);
    return std::max((Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z()) - p).norm(), angle_between(m, r));
  };
  int poses = 0;
  double worst_tsm = 0, worst_kdl = 0;
  for (const Eigen::Vector3d& query : {Eigen::Vector3d(0.45, -0.15, -1), Eigen::Vector3d(0.55, 0, 0.3),
                                      Eigen::Vector3d(0.65, 0.15, 1)}) {
    const tsm::Trajectory tr = task.truth(query);
    tsm::lwr::Joints seed = tsm::lwr::home();
    for (Eigen::Index k = 0; k < tr.samples(); k += 30) {
      const Eigen::Vector3d p = tr.y.row(k).head<3>().transpose();
      const Eigen::Matrix3d r = rotation_at(tr, k);
      const tsm::lwr::IkResult mine = tsm::lwr::inverse(p, seed, {}, &r);
      KDL::JntArray in(7), out(7);
      for (int i = 0; i < 7; ++i) in(i) = seed(i);
      KDL::Frame target(KDL::Rotation(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2)),
                        KDL::Vector(p.x(), p.y(), p.z()));
      REQUIRE(lma.CartToJnt(in, target, out) >= 0);
      tsm::lwr::Joints theirs;
      for (int i = 0; i < 7; ++i) theirs(i) = out(i);
      CHECK(mine.success);
      worst_tsm = std::max(worst_tsm, pose_error(mine.q, p, r));
      worst_kdl = std::max(worst_kdl, pose_error(theirs, p, r));
      seed = mine.q;
      ++poses;
    }
  }
  CHECK(poses == 33);
  CHECK(worst_tsm < 1e-6);
  CHECK(worst_kdl < 1e-6);
}
