// Prescribed wall motion: closed-form poses and consistent twists.
#include "soydem/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace soydem;

namespace {
// The twist's velocity of a few points of the group against central differences of the pose.
void expect_twist_matches_pose(const Motion& m, const Pose& p0, std::initializer_list<double> times) {
  const Vec3 body_points[] = {Vec3(0, 0, 0), Vec3(0.1, -0.05, 0.2), Vec3(-0.3, 0.1, 0.05)};
  const double h = 1e-6;
  for (double t : times) {
    const Pose now = m.pose_at(t, p0);
    const Twist tw = m.twist_at(t, now);
    const Pose before = m.pose_at(t - h, p0), after = m.pose_at(t + h, p0);
    for (const Vec3& xl : body_points) {
      const Vec3 fd = (after.to_world(xl) - before.to_world(xl)) / (2 * h);
      EXPECT_NEAR((tw.velocity_at(now.to_world(xl)) - fd).norm(), 0, 1e-7) << "t=" << t;
    }
  }
}
}  // namespace

TEST(Motion, StationaryKeepsInitialPose) {
  Motion m;
  Pose p0;
  p0.translation = Vec3(1, 2, 3);
  p0.rotation = Quat(Eigen::AngleAxisd(0.3, Vec3::UnitY()));
  const Pose p = m.pose_at(5.0, p0);
  EXPECT_TRUE(m.stationary());
  EXPECT_NEAR((p.translation - p0.translation).norm(), 0, 1e-15);
  EXPECT_NEAR(p.rotation.angularDistance(p0.rotation), 0, 1e-15);
  EXPECT_NEAR(m.twist_at(5.0, p).velocity_at(Vec3(4, 5, 6)).norm(), 0, 1e-15);
}

TEST(Motion, TranslateByStopsAtDistance) {
  const Vec3 v(0, 0, 0.1);  // the plugboard lift: 0.1 m/s
  const Motion m = Motion::translate_by(0.5, v, 0.04);
  ASSERT_EQ(m.segments().size(), 1u);
  EXPECT_NEAR(m.segments()[0].end, 0.5 + 0.4, 1e-12);
  Pose p0;
  p0.translation = Vec3(0.2, 0, 0);
  EXPECT_NEAR((m.pose_at(0.3, p0).translation - p0.translation).norm(), 0, 1e-15);
  EXPECT_NEAR(m.pose_at(0.7, p0).translation.z(), 0.1 * 0.2, 1e-14);
  EXPECT_NEAR(m.pose_at(0.9, p0).translation.z(), 0.04, 1e-14);
  EXPECT_NEAR(m.pose_at(100.0, p0).translation.z(), 0.04, 1e-14);
  EXPECT_NEAR(m.pose_at(100.0, p0).translation.x(), 0.2, 1e-14);
  // Moving during the segment, at rest after it.
  EXPECT_NEAR((m.twist_at(0.7, m.pose_at(0.7, p0)).linear - v).norm(), 0, 1e-15);
  EXPECT_NEAR(m.twist_at(0.95, m.pose_at(0.95, p0)).linear.norm(), 0, 1e-15);
  EXPECT_NEAR(m.twist_at(0.2, p0).linear.norm(), 0, 1e-15);
}

TEST(Motion, RotationTurnsByOmegaTAboutPivot) {
  const Vec3 pivot(1, 0, 0);
  const Vec3 omega(0, 0, 2.0);
  const Motion m = Motion::rotation(pivot, omega, 0.0, 10.0);
  Pose p0;  // identity: local = world
  const double t = 0.6;
  const Pose p = m.pose_at(t, p0);
  // The pivot does not move; a point at distance 1 from it turns by omega t.
  EXPECT_NEAR((p.to_world(pivot) - pivot).norm(), 0, 1e-14);
  const Vec3 x = p.to_world(Vec3(2, 0, 0));
  const Vec3 expected = pivot + Vec3(std::cos(2.0 * t), std::sin(2.0 * t), 0);
  EXPECT_NEAR((x - expected).norm(), 0, 1e-14);
  EXPECT_NEAR(Eigen::AngleAxisd(p.rotation).angle(), 2.0 * t, 1e-13);
}

TEST(Motion, TwistMatchesFiniteDifferencesOfPose) {
  MotionSegment a;
  a.start = 0.1;
  a.end = 0.5;
  a.velocity = Vec3(0.3, -0.2, 0.1);
  a.angular_velocity = Vec3(0.5, 1.0, -2.0);
  a.pivot_local = Vec3(0.05, 0.02, -0.01);
  MotionSegment b;
  b.start = 0.6;
  b.end = 1.0;
  b.angular_velocity = Vec3(-3, 0, 1);
  b.pivot_local = Vec3(0, 0.1, 0);
  const Motion m({b, a});  // order does not matter
  Pose p0;
  p0.translation = Vec3(0.1, 0.2, 0.3);
  p0.rotation = Quat(Eigen::AngleAxisd(0.7, Vec3(1, 1, 0).normalized()));
  expect_twist_matches_pose(m, p0, {0.2, 0.33, 0.45, 0.65, 0.8, 0.95});
}

TEST(Motion, RejectsBadSegments) {
  EXPECT_THROW(Motion::translate_by(0, Vec3::Zero(), 0.1), Error);
  EXPECT_THROW(Motion::translate_by(0, Vec3(1, 0, 0), -1), Error);
  MotionSegment a, b;
  a.start = 0;
  a.end = 1;
  b.start = 0.5;
  b.end = 2;
  EXPECT_THROW(Motion({a, b}), Error);
  MotionSegment bad;
  bad.start = 1;
  bad.end = 1;
  EXPECT_THROW(Motion({bad}), Error);
}

// Oscillations (a vibrating sieve): the closed-form displacement, its derivative as the twist,
// and rest after the segment.
TEST(Motion, VibrationFollowsItsSineAndStopsAtTheEnd) {
  const Vec3 amplitude(2e-3, 0, 1e-3), phase(0, 0, kPi / 2);  // circular in x-z when the two are equal
  const double f = 15, start = 0.1, end = 0.1 + 4.25 / f;
  const Motion m = Motion::vibration(amplitude, f, phase, start, end);
  Pose p0;
  p0.translation = Vec3(0.3, 0.1, -0.2);
  p0.rotation = Quat(Eigen::AngleAxisd(0.4, Vec3::UnitY()));
  const double w = 2 * kPi * f;
  for (double t : {0.05, 0.1, 0.123, 0.2, 0.31, end - 1e-6}) {
    const double tau = std::max(0.0, t - start);
    Vec3 expected;
    for (int i = 0; i < 3; ++i) expected[i] = amplitude[i] * (std::sin(w * tau + phase[i]) - std::sin(phase[i]));
    const Pose p = m.pose_at(t, p0);
    EXPECT_NEAR((p.translation - p0.translation - expected).norm(), 0, 1e-15) << "t=" << t;
    EXPECT_NEAR(p.rotation.angularDistance(p0.rotation), 0, 1e-15);
    if (t >= start) {
      Vec3 v;
      for (int i = 0; i < 3; ++i) v[i] = amplitude[i] * w * std::cos(w * tau + phase[i]);
      EXPECT_NEAR((m.twist_at(t, p).linear - v).norm(), 0, 1e-14) << "t=" << t;
    }
  }
  // After 4.25 periods: x at +A (sin(pi/2) - 0), z at A (sin(2 pi 4.25 + pi/2) - 1) = -A; then at rest there.
  const Pose after = m.pose_at(10.0, p0);
  EXPECT_NEAR((after.translation - p0.translation - Vec3(2e-3, 0, -1e-3)).norm(), 0, 1e-14);
  EXPECT_NEAR(m.twist_at(10.0, after).linear.norm(), 0, 1e-15);
  // Whole periods bring it back.
  EXPECT_NEAR((m.pose_at(start + 3 / f, p0).translation - p0.translation).norm(), 0, 1e-14);
}

TEST(Motion, AngularOscillationTurnsAboutItsAxisThroughThePivot) {
  MotionSegment s;
  s.frequency = 4;
  s.angular_amplitude = 0.05;  // rad
  s.axis = Vec3(0, 1, 0);
  s.pivot_local = Vec3(0.2, 0, 0);
  const Motion m({s});
  Pose p0;  // identity: local = world
  for (double t : {0.01, 0.07, 0.2}) {
    const double angle = 0.05 * std::sin(2 * kPi * 4 * t);
    const Pose p = m.pose_at(t, p0);
    EXPECT_NEAR((p.to_world(s.pivot_local) - s.pivot_local).norm(), 0, 1e-15);  // the pivot stays
    // A point 0.1 m from the pivot along x swings about y.
    const Vec3 x = p.to_world(Vec3(0.3, 0, 0));
    EXPECT_NEAR((x - (s.pivot_local + 0.1 * Vec3(std::cos(angle), 0, -std::sin(angle)))).norm(), 0, 1e-15) << t;
    const Twist tw = m.twist_at(t, p);
    EXPECT_NEAR((tw.angular - Vec3(0, 0.05 * 2 * kPi * 4 * std::cos(2 * kPi * 4 * t), 0)).norm(), 0, 1e-14);
  }
}

TEST(Motion, OscillationTwistMatchesFiniteDifferencesOfPose) {
  MotionSegment a;  // translation and rotation together, started before t = 0 (only the part after 0 moves it)
  a.start = -0.013;
  a.end = 0.4;
  a.frequency = 12;
  a.amplitude = Vec3(3e-3, -1e-3, 2e-3);
  a.phase = Vec3(0.3, 1.0, -0.5);
  a.angular_amplitude = 0.08;
  a.axis = Vec3(1, 2, -1).normalized();
  a.angular_phase = 0.7;
  a.pivot_local = Vec3(0.05, -0.02, 0.1);
  MotionSegment b;  // then a constant turn
  b.start = 0.5;
  b.end = 0.9;
  b.angular_velocity = Vec3(0, 0, 1.5);
  const Motion m({b, a});
  Pose p0;
  p0.translation = Vec3(0.1, 0.2, 0.3);
  p0.rotation = Quat(Eigen::AngleAxisd(0.7, Vec3(1, 1, 0).normalized()));
  EXPECT_NEAR((m.pose_at(0.0, p0).translation - p0.translation).norm(), 0, 1e-15);  // starts where it is
  expect_twist_matches_pose(m, p0, {0.01, 0.1, 0.17, 0.33, 0.6, 0.85});
}

TEST(Motion, RejectsBadOscillations) {
  EXPECT_THROW(Motion::vibration(Vec3(0, 0, 1e-3), 0), Error);
  EXPECT_THROW(Motion::vibration(Vec3::Zero(), 10), Error);
  EXPECT_THROW(Motion::vibration(Vec3(0, 0, std::nan("")), 10), Error);
  MotionSegment s;
  s.frequency = 10;
  s.amplitude = Vec3(0, 0, 1e-3);
  s.velocity = Vec3(0, 0, 1);
  EXPECT_THROW(Motion({s}), Error);  // constant velocity and oscillation in one segment
  s.velocity = Vec3::Zero();
  s.frequency = -1;
  EXPECT_THROW(Motion({s}), Error);
  s.frequency = 10;
  s.angular_amplitude = 0.1;
  s.axis = Vec3(0, 0, 2);  // not a unit vector
  EXPECT_THROW(Motion({s}), Error);
  s.axis = Vec3(0, 0, 1);
  EXPECT_NO_THROW(Motion({s}));
}
