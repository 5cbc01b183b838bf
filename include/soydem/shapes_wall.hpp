// Concrete wall shapes behind the WallShape interface (geometry.hpp): CAD meshes read from
// STL, built-in primitives (box, cylinder, rectangle) and the perforated sieve deck.
// Every shape works in its own local frame; the engine moves sphere centres into that
// frame with the group's Pose. Feature ids are documented in docs/geometry.md.
#pragma once

#include "soydem/geometry.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace soydem {

// ---------------------------------------------------------------------------------------
// Closest point on a triangle (Ericson, Real-Time Collision Detection, §5.1.5).

enum class TriangleRegion : unsigned char {
  Face = 0,
  EdgeAB = 1,  // local edge 0: a-b
  EdgeBC = 2,  // local edge 1: b-c
  EdgeCA = 3,  // local edge 2: c-a
  VertexA = 4,
  VertexB = 5,
  VertexC = 6,
};

struct TrianglePoint {
  Vec3 point{Vec3::Zero()};
  TriangleRegion region = TriangleRegion::Face;
};

TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b,
                                        const Vec3& c);

// ---------------------------------------------------------------------------------------
// Units and placement of CAD meshes.

// A file's unit: length_unit_factor (soydem/types.hpp).

// x_placed = rotation * (scale * x) + translation (translation in metres, after the unit).
struct MeshTransform {
  double scale = 1;
  Quat rotation{Quat::Identity()};
  Vec3 translation{Vec3::Zero()};

  Vec3 apply(const Vec3& p) const { return rotation * (scale * p) + translation; }
  // Rotation by `degrees` about `axis` (need not be unit; must be non-zero).
  static Quat rotation_axis_angle_deg(const Vec3& axis, double degrees);
  // Extrinsic rotations about the fixed x, then y, then z axes: R = Rz(z) * Ry(y) * Rx(x).
  static Quat rotation_euler_xyz_deg(const Vec3& degrees);
};

enum class StlFormat { Ascii, Binary };

struct StlReadOptions {
  double unit = 1;          // metres per file unit (length_unit_factor("mm") = 1e-3)
  MeshTransform transform;  // applied after the unit conversion
  // Vertices closer than weld_tolerance * (bounding-box diagonal) are merged, so that
  // triangles sharing an edge in the file share it in the mesh.
  double weld_tolerance = 1e-9;
};

struct StlMesh {
  SurfaceMesh mesh;                  // welded vertices, metres, transformed
  StlFormat format = StlFormat::Ascii;
  std::size_t triangles_in_file = 0;
  std::size_t skipped_degenerate = 0;  // zero-area triangles dropped
  std::string path;
};

// Reads an ASCII or binary STL file (detected from the content: a binary file whose header
// starts with "solid" is still read as binary when its size matches its triangle count).
// Throws Error naming the file for: a missing/unreadable file, a truncated file, non-finite
// coordinates, no triangles, or only degenerate (zero-area) triangles. Degenerate
// triangles among good ones are skipped and counted.
StlMesh read_stl(const std::string& path, const StlReadOptions& options = {});
// The two halves of read_stl, for a reader that also needs the bytes (the loader hashes them
// for checkpoints): the file's bytes (refused before reading: a directory, a device, a pipe,
// more than 1 GiB; Error "STL file '<path>': ..."), and the mesh parsed from them.
std::string read_stl_bytes(const std::string& path);
StlMesh parse_stl(const std::string& bytes, const std::string& path, const StlReadOptions& options = {});

// Writes a mesh as STL (facet normals from the vertex order). Throws Error when the file
// cannot be written.
void write_stl(const std::string& path, const SurfaceMesh& mesh, StlFormat format,
               const std::string& solid_name = "soydem");

// ---------------------------------------------------------------------------------------
// A triangle mesh wall (two-sided: a sphere touches a triangle from either side).
// A contact with an edge or vertex is reported only if it is the closest point of every
// triangle sharing that edge or vertex, and then once (by the lowest-index such triangle),
// so shared edges never give a double force. Feature id: triangle * 8 + k, with k = 0 face,
// 1..3 edges ab, bc, ca and 4..6 vertices a, b, c of the owning triangle.
class MeshShape : public WallShape {
 public:
  // Throws Error (naming `name`) for an empty mesh, bad indices, non-finite vertices or a
  // degenerate triangle.
  MeshShape(SurfaceMesh mesh, std::string name);
  static MeshShape from_stl(const std::string& path, const StlReadOptions& options = {});

  void sphere_contacts(const Vec3& c, double r, double margin,
                       std::vector<WallContact>& out) const override;
  // Same sharing rule with the exact ellipsoid-triangle contact (soydem/ellipsoid.hpp).
  void ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes, double margin,
                          std::vector<WallContact>& out) const override;
  Aabb bounds() const override { return bounds_; }
  std::string describe() const override;
  SurfaceMesh surface(double extent) const override;

  const SurfaceMesh& mesh() const { return mesh_; }
  std::size_t triangle_count() const { return mesh_.triangles.size(); }
  // Triangles whose bounding boxes touch the box (for tests of the acceleration grid).
  std::vector<int> candidate_triangles(const Aabb& box) const;

 private:
  void build_topology();
  void build_grid();
  void gather_candidates(const Aabb& box, std::vector<int>& out) const;
  TrianglePoint closest(int tri, const Vec3& p) const;

  SurfaceMesh mesh_;
  std::string name_;
  Aabb bounds_;
  std::vector<Vec3> face_normals_;
  // The ellipsoid query's face of each triangle (zero for a sliver it treats as edges only).
  std::vector<Vec3> ellipsoid_faces_;
  // Per triangle and local edge: the global edge id; per edge and vertex: incident triangles.
  std::vector<std::array<int, 3>> tri_edges_;
  std::vector<std::vector<int>> edge_triangles_;
  std::vector<std::vector<int>> vertex_triangles_;
  // Uniform grid over bounds_: CSR lists of triangles per cell.
  Vec3 grid_origin_{Vec3::Zero()};
  double cell_ = 1;
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<int> cell_start_;
  std::vector<int> cell_items_;
};

// ---------------------------------------------------------------------------------------
namespace detail {
// A rectangle as the sphere queries use it, built once by the shape that owns it: centre, unit
// axes u, v and normal n = u x v, half-sizes, and which edges exist (bits 0 u-, 1 u+, 2 v-,
// 3 v+; a missing edge is an inner corner of a box).
struct RectGeometry {
  Vec3 center{Vec3::Zero()}, u{Vec3::UnitX()}, v{Vec3::UnitY()}, n{Vec3::UnitZ()};
  double hu = 0, hv = 0;
  bool two_sided = true;
  unsigned edges = 15u;
};
}  // namespace detail

// A finite rectangle centred at `center`, spanned by the unit axes u and v (v is made
// orthogonal to u), half-sizes half_u and half_v; its normal is u x v. A two-sided rectangle
// is a thin sheet touched from both sides. A one-sided one touches only spheres whose centre
// is in front (normal side); like PlaneShape, its face still pushes a centre that is up to r
// behind it back out. The four edges and corners are rounded (cylinder/sphere) contacts.
// Feature ids: 0 front face, 1 back face, 2..5 edges (u-, u+, v-, v+), 6..9 corners
// (6 + [u side] + 2 [v side]).
class RectangleShape : public WallShape {
 public:
  RectangleShape(const Vec3& center, const Vec3& u, const Vec3& v, double half_u, double half_v,
                 bool two_sided);
  void sphere_contacts(const Vec3& c, double r, double margin,
                       std::vector<WallContact>& out) const override;
  // Ellipsoids: as the two-triangle mesh of the rectangle (always two-sided).
  void ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes, double margin,
                          std::vector<WallContact>& out) const override;
  Aabb bounds() const override;
  std::string describe() const override;
  SurfaceMesh surface(double extent) const override;
  const Vec3& normal() const { return n_; }

 private:
  Vec3 center_, u_, v_, n_;
  double half_u_, half_v_;
  bool two_sided_;
  detail::RectGeometry geom_;
  std::shared_ptr<const MeshShape> mesh_;
};

// The walls of the axis-aligned box [lo, hi], thin two-sided sheets (a particle inside
// is pushed inwards, one outside outwards). `faces` selects which walls exist
// (BoxShape::XMin | ...). Where two existing walls meet the edge is an inner corner and has
// no edge contact; a wall edge next to a missing wall is a rounded rim.
// Feature ids: wall w (0 x-, 1 x+, 2 y-, 3 y+, 4 z-, 5 z+) * 16 + the rectangle feature
// (front = inside). Ellipsoids: wall w's face 16 w; an edge or corner, kMeshFeatures + the id
// in the box's triangle mesh (surface()).
class BoxShape : public WallShape {
 public:
  enum Face : unsigned {
    XMin = 1,
    XMax = 2,
    YMin = 4,
    YMax = 8,
    ZMin = 16,
    ZMax = 32,
    All = 63,
  };
  BoxShape(const Vec3& lo, const Vec3& hi, unsigned faces = All);
  void sphere_contacts(const Vec3& c, double r, double margin,
                       std::vector<WallContact>& out) const override;
  // Ellipsoids: the faces directly for a seed inside the box whose deepest point towards each
  // wall it reaches lies on that wall; otherwise as the triangle mesh of the existing walls.
  void ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes, double margin,
                          std::vector<WallContact>& out) const override;
  Aabb bounds() const override;
  std::string describe() const override;
  SurfaceMesh surface(double extent) const override;
  unsigned faces() const { return faces_; }
  static constexpr std::uint32_t kMeshFeatures = 128;  // above every wall's ids

 private:
  Vec3 lo_, hi_;
  unsigned faces_;
  // The walls, built once in the constructor, so a query only reads them.
  std::array<detail::RectGeometry, 6> walls_;
  std::array<double, 6> plane_{};  // wall w's plane coordinate along axis w / 2
  std::array<int, 6> wall_ids_{};  // the existing walls in order, wall_count_ of them
  int wall_count_ = 0;
  std::shared_ptr<const MeshShape> mesh_;
};

// The wall of a cylinder of `radius` around the local z axis, z0 <= z <= z1, a thin
// two-sided sheet, with an optional bottom (z = z0) and top (z = z1) disc. An open end is a
// rounded rim; a closed end's outer edge is one too (for bodies outside the radius beyond it).
// Feature ids: 0 wall, 1 bottom, 2 top, 3 bottom rim/edge, 4 top rim/edge.
class CylinderShape : public WallShape {
 public:
  CylinderShape(double radius, double z0, double z1, bool bottom, bool top);
  void sphere_contacts(const Vec3& c, double r, double margin,
                       std::vector<WallContact>& out) const override;
  // Exact ellipsoid contacts (soydem/ellipsoid.hpp) with the side wall (from inside or
  // outside, as the centre is), the end discs and the rims, each kept in its Voronoi cone.
  void ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes, double margin,
                          std::vector<WallContact>& out) const override;
  Aabb bounds() const override;
  std::string describe() const override;
  SurfaceMesh surface(double extent) const override;

 private:
  double radius_, z0_, z1_;
  bool bottom_, top_;
};

// ---------------------------------------------------------------------------------------
// The perforated sieve deck. Local frame: top face z = 0, bottom z = -thickness,
// x in [0, length], y in [-width/2, width/2]. Circular apertures of diameter D lie on rows
// parallel to x at y = j*h (h = pitch for the square lattice, pitch*sqrt(3)/2 for the
// staggered 60° one); in row j the centres are x = x_origin + (k + s_j)*pitch with s_j = 0,
// or 1/2 on odd rows of the staggered lattice. A hole exists only if it lies wholly inside
// x in [x0, x1] and |y| <= width/2 - edge_clearance.
enum class HoleLattice { Square, Staggered };

struct PerforatedPlateParams {
  double length = 0.5;
  double width = 0.1;
  double thickness = 0.001;
  double hole_diameter = 0.0078;
  double pitch = 1.4 * 0.0078;
  HoleLattice lattice = HoleLattice::Staggered;
  double perforated_x0 = 0.1;
  double perforated_x1 = 0.5;
  double x_origin = -1;         // < 0: perforated_x0 + pitch / 2
  double edge_clearance = 0;    // minimum ligament between a hole and the side edges
  int hole_segments = 32;       // polygon sides of a hole in surface() only
};

// Feature ids for spheres: a centre outside the outline gets the slab's outer face, edge or
// corner, ix + 3 iy + 9 iz (each 0/1/2 for below/within/above the slab's range); the top face
// is 22, the bottom face 4; hole n is 32 + 4n (its top rim, wall and bottom rim are one
// continuous feature).
class PerforatedPlateShape : public WallShape {
 public:
  explicit PerforatedPlateShape(const PerforatedPlateParams& params);
  void sphere_contacts(const Vec3& c, double r, double margin,
                       std::vector<WallContact>& out) const override;
  // Ellipsoids: faces (contact point off the holes), each nearby hole's rims and wall
  // (soydem/ellipsoid.hpp), kept only inside their Voronoi cones; the outline as a mesh.
  // Feature ids: 22 top, 4 bottom, hole n: 32 + 8n + k (k = 0/1 top rim, 2/3 wall, 4/5
  // bottom rim, by the side of a fixed line through the hole centre), outline 0x80000000 + mesh id.
  void ellipsoid_contacts(const Vec3& c, const Mat3& R, const Vec3& semi_axes, double margin,
                          std::vector<WallContact>& out) const override;
  Aabb bounds() const override;
  std::string describe() const override;
  SurfaceMesh surface(double extent) const override;

  const PerforatedPlateParams& params() const { return p_; }
  std::size_t hole_count() const { return hole_count_; }
  std::vector<Vec3> hole_centers() const;  // on the top face (z = 0)
  // The hole whose disc (radius D/2) contains (x, y), by lattice arithmetic; -1 if none.
  long hole_at(double x, double y, double* cx = nullptr, double* cy = nullptr) const;
  // Fraction of the perforated region's area that is open.
  double open_area_fraction() const;

  static constexpr std::uint32_t kTopFace = 22;
  static constexpr std::uint32_t kBottomFace = 4;
  static constexpr std::uint32_t kHoleBase = 32;

 private:
  bool row_exists(long j) const;
  double row_shift(long j) const;
  double row_spacing_;
  PerforatedPlateParams p_;
  long row_max_ = -1;                 // rows -row_max_..row_max_ may exist
  std::vector<long> k_min_, k_max_;   // per row index j + row_max_
  std::vector<long> row_offset_;      // first hole index of each row
  std::size_t hole_count_ = 0;
  std::shared_ptr<const MeshShape> outline_;  // the slab without holes, for its outer edges
};

}  // namespace soydem
