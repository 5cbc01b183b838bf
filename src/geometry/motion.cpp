// Prescribed motion of a wall group: piecewise constant linear and angular velocity, or
// oscillations. Each segment is integrated in closed form, so poses do not drift with the time step.
#include "soydem/geometry.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace soydem {

namespace {

bool finite(const Vec3& v) { return v.allFinite(); }

// Pose after moving for `tau` seconds with one segment's velocities, starting from `pose`.
// The pivot (fixed in the group's local frame) moves at `velocity`; the group turns about
// it at `angular_velocity` (world axes): R(tau) = exp(omega tau) R0, P(tau) = P0 + v tau.
Pose advance(const Pose& pose, const MotionSegment& s, double tau) {
  if (tau <= 0) return pose;
  const Vec3 pivot_world = pose.to_world(s.pivot_local);
  Pose out = pose;
  const double w = s.angular_velocity.norm();
  if (w > 0) {
    const Quat turn(Eigen::AngleAxisd(w * tau, s.angular_velocity / w));
    out.rotation = (turn * pose.rotation).normalized();
  }
  const Vec3 pivot_new = pivot_world + s.velocity * tau;
  out.translation = pivot_new - out.rotation * s.pivot_local;
  return out;
}

// Pose at `tau1` seconds into an oscillating segment, from `pose` at `tau0` seconds into it:
// the pivot displaced by the difference of the two displacements, the group turned about the
// axis through it by the difference of the two angles.
Pose advance_oscillation(const Pose& pose, const MotionSegment& s, double tau0, double tau1) {
  if (tau1 <= tau0) return pose;
  const double w = 2 * kPi * s.frequency;
  const Vec3 pivot_world = pose.to_world(s.pivot_local);
  Vec3 moved;
  for (int i = 0; i < 3; ++i) moved[i] = s.amplitude[i] * (std::sin(w * tau1 + s.phase[i]) - std::sin(w * tau0 + s.phase[i]));
  Pose out = pose;
  if (s.angular_amplitude != 0) {
    const double angle = s.angular_amplitude * (std::sin(w * tau1 + s.angular_phase) - std::sin(w * tau0 + s.angular_phase));
    out.rotation = (Quat(Eigen::AngleAxisd(angle, s.axis)) * pose.rotation).normalized();
  }
  out.translation = pivot_world + moved - out.rotation * s.pivot_local;
  return out;
}

}  // namespace

Motion::Motion(std::vector<MotionSegment> segments) : segments_(std::move(segments)) {
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    const auto& s = segments_[i];
    if (!std::isfinite(s.start) || std::isnan(s.end) || !(s.end > s.start))
      throw Error(fmt::format("motion segment {}: needs start < end (got start {}, end {})", i + 1,
                              s.start, s.end));
    if (!finite(s.velocity) || !finite(s.angular_velocity) || !finite(s.pivot_local))
      throw Error(fmt::format("motion segment {}: velocities and pivot must be finite", i + 1));
    if (!(s.frequency >= 0) || !std::isfinite(s.frequency))
      throw Error(fmt::format("motion segment {}: the frequency must be a finite number >= 0 Hz (got {})", i + 1,
                              s.frequency));
    if (!s.oscillates()) continue;
    if (s.velocity != Vec3::Zero() || s.angular_velocity != Vec3::Zero())
      throw Error(fmt::format("motion segment {}: an oscillation has no constant velocity or angular velocity; give "
                              "them in a segment of their own",
                              i + 1));
    if (!finite(s.amplitude) || !finite(s.phase) || !std::isfinite(s.angular_amplitude) ||
        !std::isfinite(s.angular_phase))
      throw Error(fmt::format("motion segment {}: the oscillation's amplitudes and phases must be finite", i + 1));
    if (s.amplitude == Vec3::Zero() && s.angular_amplitude == 0)
      throw Error(fmt::format("motion segment {}: an oscillation needs an amplitude or an angular amplitude", i + 1));
    if (s.angular_amplitude != 0 && (!finite(s.axis) || !(std::abs(s.axis.norm() - 1) < 1e-9)))
      throw Error(fmt::format("motion segment {}: the oscillation's axis must be a unit vector", i + 1));
  }
  std::sort(segments_.begin(), segments_.end(),
            [](const MotionSegment& a, const MotionSegment& b) { return a.start < b.start; });
  for (std::size_t i = 1; i < segments_.size(); ++i)
    if (segments_[i].start < segments_[i - 1].end)
      throw Error(fmt::format(
          "motion segments overlap in time ([{}, {}) and [{}, {})); give one segment with both "
          "velocities instead",
          segments_[i - 1].start, segments_[i - 1].end, segments_[i].start, segments_[i].end));
}

Motion Motion::translate_by(double start, const Vec3& velocity, double distance) {
  const double speed = velocity.norm();
  if (!(speed > 0) || !std::isfinite(speed))
    throw Error("motion 'translate by': the velocity must be non-zero and finite");
  if (!(distance >= 0) || !std::isfinite(distance))
    throw Error(fmt::format("motion 'translate by': the distance must be >= 0 (got {})", distance));
  if (distance == 0) return Motion();
  MotionSegment s;
  s.start = start;
  s.end = start + distance / speed;
  s.velocity = velocity;
  return Motion({s});
}

Motion Motion::constant_velocity(const Vec3& velocity) {
  MotionSegment s;
  s.start = 0;
  s.velocity = velocity;
  return Motion({s});
}

Motion Motion::rotation(const Vec3& pivot_local, const Vec3& angular_velocity, double start,
                        double end) {
  MotionSegment s;
  s.start = start;
  s.end = end;
  s.angular_velocity = angular_velocity;
  s.pivot_local = pivot_local;
  return Motion({s});
}

Motion Motion::vibration(const Vec3& amplitude, double frequency, const Vec3& phase, double start, double end) {
  MotionSegment s;
  s.start = start;
  s.end = end;
  s.frequency = frequency;
  s.amplitude = amplitude;
  s.phase = phase;
  if (!(frequency > 0)) throw Error(fmt::format("motion 'vibration': the frequency must be > 0 Hz (got {})", frequency));
  return Motion({s});
}

Pose Motion::pose_at(double t, const Pose& initial) const {
  // Segments may start before t = 0; only the part after 0 moves the group.
  Pose pose = initial;
  for (const auto& s : segments_) {
    const double a = std::max(s.start, 0.0);
    const double b = std::min(s.end, t);
    if (b <= a) {
      if (s.start >= t) break;
      continue;
    }
    pose = s.oscillates() ? advance_oscillation(pose, s, a - s.start, b - s.start) : advance(pose, s, b - a);
  }
  return pose;
}

Twist Motion::twist_at(double t, const Pose& pose_now) const {
  Twist tw;
  for (const auto& s : segments_) {
    if (t >= s.start && t < s.end && t >= 0) {
      tw.reference = pose_now.to_world(s.pivot_local);
      if (!s.oscillates()) {
        tw.linear = s.velocity;
        tw.angular = s.angular_velocity;
        return tw;
      }
      // The derivatives of advance_oscillation's displacement and angle.
      const double w = 2 * kPi * s.frequency, tau = t - s.start;
      for (int i = 0; i < 3; ++i) tw.linear[i] = s.amplitude[i] * w * std::cos(w * tau + s.phase[i]);
      tw.angular = s.axis * (s.angular_amplitude * w * std::cos(w * tau + s.angular_phase));
      return tw;
    }
  }
  tw.reference = pose_now.translation;
  return tw;
}

}  // namespace soydem
