// Wall geometry: shapes (in a group's local frame), their prescribed motion, and groups.
// The engine sees walls only through WallShape, so planes, boxes, STL meshes and the
// perforated sieve deck are interchangeable; a moving plugboard is a group with a Motion.
#pragma once

#include "soydem/types.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace soydem {

// One contact between a particle and a wall shape, in the shape's (local) frame.
struct WallContact {
  Vec3 point{Vec3::Zero()};   // contact point on the wall surface
  Vec3 normal{Vec3::Zero()};  // unit, from the wall towards the particle
  double overlap = 0;         // > 0 when touching; may be negative (within margin)
  std::uint32_t feature = 0;  // identifies the face/edge/vertex/rim, stable over time,
                              // so tangential history can follow the contact
};

// A triangle soup for output and pictures (VTK, PNG).
struct SurfaceMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
};

class WallShape {
 public:
  virtual ~WallShape() = default;
  // Appends every contact with the sphere (centre c, radius r, local frame) whose
  // overlap is > -margin. A contact must not be reported twice (e.g. a shared mesh edge).
  virtual void sphere_contacts(const Vec3& c, double r, double margin,
                               std::vector<WallContact>& out) const = 0;
  // Ellipsoid with centre c, rotation R (principal -> local) and semi-axes; shapes that
  // cannot do it throw Error naming themselves.
  virtual void ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes,
                                  double margin, std::vector<WallContact>& out) const;
  // Local-frame bounds; infinite shapes (planes) return a huge box.
  virtual Aabb bounds() const = 0;
  virtual std::string describe() const = 0;
  // Surface for output; infinite shapes give a finite patch of size `extent` around the origin.
  virtual SurfaceMesh surface(double extent) const = 0;
};

// An infinite plane through `point` with unit normal `normal` (towards the particles).
// Spheres behind the plane by more than their diameter are not reported.
class PlaneShape : public WallShape {
 public:
  PlaneShape(const Vec3& point, const Vec3& normal);
  void sphere_contacts(const Vec3& c, double r, double margin,
                       std::vector<WallContact>& out) const override;
  void ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes, double margin,
                          std::vector<WallContact>& out) const override;
  Aabb bounds() const override;
  std::string describe() const override;
  SurfaceMesh surface(double extent) const override;
  const Vec3& point() const { return point_; }
  const Vec3& normal() const { return normal_; }

 private:
  Vec3 point_, normal_;
};

// Pose of a group: x_world = rotation * x_local + translation.
struct Pose {
  Quat rotation{Quat::Identity()};
  Vec3 translation{Vec3::Zero()};
  Vec3 to_world(const Vec3& p) const { return rotation * p + translation; }
  Vec3 to_local(const Vec3& p) const { return rotation.conjugate() * (p - translation); }
};

// Rigid velocity field of a group at one instant: v(p) = linear + angular x (p - reference).
struct Twist {
  Vec3 linear{Vec3::Zero()};
  Vec3 angular{Vec3::Zero()};
  Vec3 reference{Vec3::Zero()};
  Vec3 velocity_at(const Vec3& p) const { return linear + angular.cross(p - reference); }
};

// Prescribed motion: a sequence of segments, each active on [start, end), with a constant
// linear velocity and a constant angular velocity about a pivot fixed in the group's local
// frame, or an oscillation (a vibrating sieve, a shaker). Outside all segments the group is at
// rest. The empty motion is "stationary".
struct MotionSegment {
  double start = 0;
  double end = 1e300;
  Vec3 velocity{Vec3::Zero()};
  Vec3 angular_velocity{Vec3::Zero()};
  Vec3 pivot_local{Vec3::Zero()};
  // Oscillation (frequency > 0; then no constant velocities), tau the time since `start`, w = 2 pi f:
  // the pivot displaced along each world axis i by amplitude_i (sin(w tau + phase_i) - sin phase_i),
  // and the group turned about `axis` (world, through the pivot) by
  // angular_amplitude (sin(w tau + angular_phase) - sin angular_phase). Both start from zero.
  double frequency = 0;                 // Hz
  Vec3 amplitude{Vec3::Zero()};         // m
  Vec3 phase{Vec3::Zero()};             // rad, per axis
  double angular_amplitude = 0;         // rad
  Vec3 axis{Vec3::UnitZ()};             // unit
  double angular_phase = 0;             // rad
  bool oscillates() const { return frequency > 0; }
};

class Motion {
 public:
  Motion() = default;
  explicit Motion(std::vector<MotionSegment> segments);
  // "start at t1, move at v until displaced by d": one segment ending at t1 + d/|v|.
  static Motion translate_by(double start, const Vec3& velocity, double distance);
  static Motion constant_velocity(const Vec3& velocity);
  static Motion rotation(const Vec3& pivot_local, const Vec3& angular_velocity,
                         double start = 0, double end = 1e300);
  // A translational vibration: displacement amplitude_i (sin(2 pi f (t - start) + phase_i) - sin phase_i).
  static Motion vibration(const Vec3& amplitude, double frequency, const Vec3& phase = Vec3::Zero(),
                          double start = 0, double end = 1e300);

  bool stationary() const { return segments_.empty(); }
  // Pose at time t, starting from `initial` at t = 0.
  Pose pose_at(double t, const Pose& initial) const;
  Twist twist_at(double t, const Pose& pose_now) const;
  const std::vector<MotionSegment>& segments() const { return segments_; }

 private:
  std::vector<MotionSegment> segments_;
};

// A set of shapes that share a material and a motion (DEM-Engine's "family").
struct WallGroup {
  std::string name;
  int material = 0;
  std::vector<std::shared_ptr<const WallShape>> shapes;
  Motion motion;
  Pose initial_pose;
  // A conveyor belt's surface speed (m/s, in the group's frame: it turns with the pose): the
  // surface moves while the geometry stays put, as EDEM's conveyor motion and LIGGGHTS'
  // surface_vel. At a contact only its part tangent to the surface acts.
  Vec3 surface_velocity{Vec3::Zero()};
  // Where the prescribed motion puts the group at time t (what the engine sets `pose` to).
  Pose pose_at(double t) const { return motion.stationary() ? initial_pose : motion.pose_at(t, initial_pose); }

  // Filled by the engine every step: pose now, and the total force and torque (about the
  // group's local origin, in world axes) the particles exert on the group.
  Pose pose;
  Vec3 force{Vec3::Zero()};
  Vec3 torque{Vec3::Zero()};
};

}  // namespace soydem
