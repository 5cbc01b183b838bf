// Initial particle placement for factories (pure functions, reproducible by seed),
// counting of points in named boxes (zones of a receiving box, config regions) and sinks.
#pragma once

#include "soydem/geometry.hpp"
#include "soydem/types.hpp"

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace soydem {

// A uniformly distributed random rotation (Shoemake, "Uniform random rotations", Graphics
// Gems III, 1992).
Quat random_orientation(std::mt19937_64& rng);

enum class PlacementMethod {
  Random,   // random sequential addition: uniform positions, rejected when overlapping
  Lattice,  // sites of a cubic lattice of spacing 2 r_max (1 + gap), in random order, jittered
};

struct PlacementRequest {
  std::vector<double> radii;   // bounding radius of each particle to place, in order
  Aabb region;                 // each whole bounding sphere must lie inside this box
  const std::vector<WallGroup>* walls = nullptr;  // at their initial poses; may be null
  // Bodies already there (listed particles, earlier factories' particles): their bounding
  // spheres, which the placed ones keep clear of as of each other.
  std::vector<Vec3> occupied_centres;
  std::vector<double> occupied_radii;
  std::uint64_t seed = 1;
  PlacementMethod method = PlacementMethod::Random;
  double gap = 0.0;            // extra clearance between spheres, as a fraction of r
  int attempts_per_particle = 2000;  // Random method: bounded, then Error
  std::string what = "particles";   // names the request in error messages
};

struct Placement {
  Vec3 position{Vec3::Zero()};
  Quat orientation{Quat::Identity()};
};

// Places every particle without overlaps (bounding spheres apart by at least gap*r, from each
// other and from the occupied ones, and not touching any wall; walls only forbid touching, the
// region decides which side of a wall particles are on), with uniformly random orientations.
// Same request, same result.
// Throws Error naming `what` when the region cannot hold them (never loops unbounded).
std::vector<Placement> place_particles(const PlacementRequest& request);

// One particle of bounding radius r placed at random in `region`, clear of the spheres
// (centres, radii) and of the walls at their current poses (WallGroup::pose), for factories
// that insert at a rate during a run; nullopt when `attempts` tries found no room.
std::optional<Placement> place_one(const Aabb& region, double r, const std::vector<Vec3>& centres,
                                   const std::vector<double>& radii, const std::vector<WallGroup>* walls,
                                   double gap, std::mt19937_64& rng, int attempts = 200);

// The walls that pass through the interior of `region` (a world box) at their initial poses:
// a plane with corners of the region on both sides of it or all behind it (the side away from
// its normal), any other shape one of whose surface triangles meets the region's interior
// (touching its boundary does not count). One description per wall shape, e.g. "the x+ face of
// wall 'box' (x = 0.03 m)". Placement keeps particles clear of walls but does not know which
// side is inside: particles of such a region may be placed outside the container.
std::vector<std::string> walls_cutting_region(const Aabb& region, const std::vector<WallGroup>& walls);

// A named box, axis-aligned in the frame `frame` (points are taken to that frame first).
struct NamedBox {
  std::string name;
  Aabb box;
  Pose frame;
  // Closed bounds, in the box's frame.
  bool contains(const Vec3& world_point) const;
};

struct BoxCounts {
  std::vector<std::size_t> counts;  // per box, in the given order
  std::size_t outside = 0;          // points in no box
};

// Each point is counted in the first box (closed bounds) that contains it.
BoxCounts count_in_boxes(const std::vector<Vec3>& points, const std::vector<NamedBox>& boxes);
// Each box counts the points it contains on its own (overlapping boxes may share points).
std::vector<std::size_t> count_in_each_box(const std::vector<Vec3>& points, const std::vector<NamedBox>& boxes);

// Where particles leave a run: behind a plane (the side its normal points away from), or
// inside a box. A particle counts by its centre of mass.
struct Sink {
  enum class Kind { Plane, Box };
  std::string name;
  Kind kind = Kind::Plane;
  Vec3 point{Vec3::Zero()};       // plane: a point on it
  Vec3 normal{Vec3::UnitZ()};     // plane: unit, towards the side where particles stay
  NamedBox box;                   // box
  bool contains(const Vec3& world_point) const;
};

}  // namespace soydem
