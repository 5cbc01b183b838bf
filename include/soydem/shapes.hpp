// Soybean particle models: the paper's multi-ball models (Yan-5B/9B/13B), the comparison
// models (1B, 4B, Lv-*, Xu-*, assumed reconstructions), the true ellipsoid, user sub-sphere
// tables, mass properties, body templates, the three variety presets and size sampling.
// See docs/models.md for the rules and formulas.
#pragma once

#include "soydem/body_template.hpp"
#include "soydem/material.hpp"
#include "soydem/types.hpp"

#include <cstdint>
#include <iosfwd>
#include <random>
#include <string>
#include <vector>

namespace soydem {

// ---------------------------------------------------------------------------------------
// Seed size and the target ellipsoid
// ---------------------------------------------------------------------------------------

// Triaxial seed size in metres, L >= W >= T > 0. Seed frame: x length, y width, z thickness.
struct SeedSize {
  double L = 0, W = 0, T = 0;
  Vec3 semi_axes() const { return {L / 2, W / 2, T / 2}; }
};

// The seed dimensions a model may have: 0.01 mm to 1 m. Far outside, the volumes and moments
// (up to the fifth power of a length) under- or overflow a double.
constexpr double kMinSeedDimension = 1e-5, kMaxSeedDimension = 1.0;
// Throws Error naming `context` unless L >= W >= T > 0, all finite and within the range above.
void check_seed_size(const SeedSize& size, const std::string& context);

// S = (L W T)^(1/3) / L.
double sphericity(const SeedSize& size);
double ellipsoid_volume(const Vec3& semi_axes);

// Distance from p to the surface of the axis-aligned ellipsoid centred at the origin with the
// given semi-axes (any order), for p inside or outside.
double distance_to_ellipsoid_surface(const Vec3& p, const Vec3& semi_axes);
// How far the sphere pokes out of the ellipsoid (<= 0 when it lies inside).
double sphere_protrusion(const SubSphere& s, const Vec3& semi_axes);

// ---------------------------------------------------------------------------------------
// Particle models
// ---------------------------------------------------------------------------------------

struct ParticleModel {
  std::string name;     // canonical key: "1b", "4b", "yan-5", ..., "ellipsoid", "user"
  std::string label;    // for people: "Yan-13B"
  std::string variety;  // preset name, may be empty
  double L = 0, W = 0, T = 0;          // m, the target seed size
  std::vector<SubSphere> spheres;      // seed frame, m (empty for the ellipsoid)
  bool reconstruction = false;         // true: an assumed reconstruction, not published data
  std::string rule;                    // how the spheres were placed, one sentence
  bool ellipsoid = false;              // true: a true ellipsoid particle (ShapeKind::Ellipsoid)
  std::vector<std::string> warnings;   // e.g. a ball that pokes out of the ellipsoid

  SeedSize size() const { return {L, W, T}; }
  Vec3 semi_axes() const { return {L / 2, W / 2, T / 2}; }
  ShapeKind kind() const { return ellipsoid ? ShapeKind::Ellipsoid : ShapeKind::Spheres; }
  // Extents of the sphere union (or the ellipsoid) along x, y, z: [lo, hi] per axis.
  Aabb extents() const;
};

// Canonical names of the built-in models, in the paper's order.
const std::vector<std::string>& model_names();
// "Yan-13B", "yan13b", "YAN_13" ... -> "yan-13". Unknown names throw Error listing the valid ones.
std::string canonical_model_name(const std::string& name);
// "yan-13" -> "Yan-13B".
std::string model_label(const std::string& canonical_name);

// Builds a built-in model (any accepted spelling) for the seed size.
ParticleModel build_model(const std::string& name, const SeedSize& size,
                          const std::string& variety = "");

// The Yan balls 1..n (n = 5, 9 or 13) exactly as the decoded Table 1, semi-axes a >= b >= c.
std::vector<SubSphere> yan_spheres(double a, double b, double c, int n);
// r6 of Table 1: the closed form c*sqrt(8)/3 ...
double yan_r6_closed_form(double a, double c);
// ... and the table's literal expression (needs a > c), kept to test the closed form.
double yan_r6_table_formula(double a, double c);

// ---------------------------------------------------------------------------------------
// User sub-sphere tables (CSV: x,y,z,r per row)
// ---------------------------------------------------------------------------------------

// "7.6mm", "0.76cm" or "0.0076m" -> metres; a missing or unknown unit throws Error naming
// `context`.
double parse_length_with_unit(const std::string& text, const std::string& context);

// Reads a table: one sphere per row "x,y,z,r", each number times `metres_per_unit` (the table's
// unit: length_unit_factor, soydem/types.hpp), an optional header row, '#' starts a
// comment, blank lines ignored. Errors name the source and line. The spheres must overlap
// into one connected body.
std::vector<SubSphere> parse_sphere_table(std::istream& in, const std::string& source,
                                          double metres_per_unit);
std::vector<SubSphere> read_sphere_table(const std::string& path, double metres_per_unit);
// A model from a user's table; L, W, T are the extents of the union along x, y, z.
ParticleModel model_from_sphere_table(const std::vector<SubSphere>& spheres,
                                      const std::string& source);
// Writes "x,y,z,r" in mm (header row, no comments), readable by EDEM/LIGGGHTS importers
// and by read_sphere_table(..., Millimetre).
void write_sphere_table_mm(const std::vector<SubSphere>& spheres, const std::string& path);

// Index of a sphere not connected (through overlaps) to sphere 0, or -1 when all are.
int first_disconnected_sphere(const std::vector<SubSphere>& spheres);

// ---------------------------------------------------------------------------------------
// Mass properties
// ---------------------------------------------------------------------------------------

struct MassOptions {
  // Grid refinement stops when two successive grids agree to this relative difference
  // (volume, principal moments, centroid / size); the finer result is returned.
  double rel_tolerance = 2e-4;
  int initial_cells = 96;   // cells along the longest side of the first grid
  int max_cells = 3072;     // refinement limit (raised for long thin bodies); not converged by then -> Error
  bool single_pass = false; // fast path: one grid of initial_cells, no convergence check

  // Fast path for per-particle rebuilds (size distributions): one 160-cell grid, about 1 ms
  // for 13 balls; its error is below 0.1 % (tests/unit/test_shapes_mass.cpp checks it).
  static MassOptions fast() {
    MassOptions o;
    o.single_pass = true;
    o.initial_cells = 160;
    return o;
  }
};

// Per unit density (multiply by rho for kg): volume m^3, inertia m^5.
struct MassProperties {
  double volume = 0;
  Vec3 centroid{Vec3::Zero()};              // seed frame
  Mat3 inertia{Mat3::Zero()};               // about the centroid, seed frame
  Vec3 principal_moments{Vec3::Zero()};     // about principal axis i
  Mat3 principal_axes{Mat3::Identity()};    // column i = principal axis i in the seed frame,
                                            // a proper rotation, ordered to follow x, y, z
  double estimated_rel_error = 0;           // difference of the last two refinements
  int cells = 0;                            // finest grid (cells along the longest side)
  int grids = 0;                            // grids evaluated
};

// Union of overlapping spheres (overlaps counted once), by columns along z on a grid in x-y:
// each column's union of z-intervals is exact, the x-y sum is a centred midpoint rule.
MassProperties union_mass_properties(const std::vector<SubSphere>& spheres,
                                     const MassOptions& options = {});
// Analytical solid ellipsoid (semi-axes along x, y, z), per unit density:
// V = 4/3 pi a b c, principal moments V/5 (b^2+c^2, a^2+c^2, a^2+b^2), centroid at the
// origin, exact (estimated_rel_error 0). Throws Error for a semi-axis that is not > 0 and finite.
MassProperties ellipsoid_mass_properties(const Vec3& semi_axes);
// Principal moments and axes of a symmetric inertia tensor, axes ordered to follow x, y, z.
void principal_frame(const Mat3& inertia, Vec3& moments, Mat3& axes);

enum class MassConvention {
  Union,      // mass = rho * union volume (what a multi-sphere "calculate properties" does)
  Ellipsoid,  // mass = rho * ellipsoid volume (the real seed); inertia scaled by the same factor
};
MassConvention parse_mass_convention(const std::string& text, const std::string& context);
std::string to_string(MassConvention c);

// Mass and inertia in kg, kg m^2 for a model; the properties computed once can be reused.
struct PhysicalProperties {
  MassProperties geometry;       // per unit density, of what is simulated (union or ellipsoid)
  double density = 0;
  MassConvention convention = MassConvention::Union;
  double mass = 0;
  Vec3 principal_moments{Vec3::Zero()};
  double ellipsoid_volume = 0;
};
PhysicalProperties physical_properties(const ParticleModel& model, double density,
                                       MassConvention convention,
                                       const MassOptions& options = {});

// Body template in its principal frame (COM at the origin), for both shape kinds; finalized.
BodyTemplate make_body_template(const ParticleModel& model, double density, int material,
                                MassConvention convention = MassConvention::Union,
                                const MassOptions& options = {});
BodyTemplate make_body_template(const ParticleModel& model, const PhysicalProperties& props,
                                int material);

// ---------------------------------------------------------------------------------------
// Variety presets (paper Table 2) and materials
// ---------------------------------------------------------------------------------------

inline constexpr const char* kSoybeanMaterial = "soybean";
inline constexpr const char* kOrganicGlassMaterial = "organic-glass";
inline constexpr const char* kGalvanizedSteelMaterial = "galvanized-steel";

struct VarietyPreset {
  std::string name;           // "J-17"
  std::string full_name;      // "Jidou 17"
  std::vector<std::string> aliases;
  double sphericity_paper = 0;  // fraction, as published
  SeedSize size;                // m; **assumed**, chosen to match the published sphericity
  bool size_assumed = true;
  double moisture = 0;          // fraction (wet basis as published)
  Material soybean;             // name kSoybeanMaterial: density, E, nu
  PairCoefficients soybean_soybean, soybean_glass, soybean_steel;
};

const std::vector<VarietyPreset>& variety_presets();
// "J-17", "j17", "Jidou17", "jidou 17" ... ; unknown names throw Error listing the presets.
const VarietyPreset& find_variety(const std::string& name);
// One line per preset, for --help texts and listings.
std::string describe_variety_presets();

Material organic_glass_material();
Material galvanized_steel_material();

struct PresetMaterials {
  int soybean = -1, organic_glass = -1, galvanized_steel = -1;
};
// Adds the soybean (name `soybean_name`), organic glass and galvanized steel materials and
// all three pair coefficient sets of the preset (glass-steel pairs are not in the paper and
// are left unset).
PresetMaterials add_preset_materials(MaterialTable& table, const VarietyPreset& preset,
                                     const std::string& soybean_name = kSoybeanMaterial);

// ---------------------------------------------------------------------------------------
// Size distributions
// ---------------------------------------------------------------------------------------

struct SizeDistribution {
  SeedSize mean;
  double relative_sd = 0.04;   // **assumed**: sd = 4 % of the mean, per dimension
  double truncation_sd = 2.5;  // each dimension kept within mean +- 2.5 sd
};
// The largest relative_sd of a size distribution: the sampler's, a config's
// factories.size_distribution and the rigs' --size-sd.
constexpr double kMaxRelativeSd = 0.2;
// The sampler's other limits, which the config names at its keys too: the truncation in standard
// deviations, and relative_sd x truncation_sd (below it, every size stays above a tenth of the mean).
constexpr double kMinTruncationSd = 0.5;
constexpr double kMaxSpreadReach = 0.9;

// Portable standard normal (Box-Muller on 53-bit uniforms from mt19937_64), so a seed gives
// the same sizes with any standard library.
class PortableNormal {
 public:
  double operator()(std::mt19937_64& rng);

 private:
  bool has_spare_ = false;
  double spare_ = 0;
};

// Per-particle L, W, T: independent truncated normals, then sorted so L >= W >= T (the
// longest sampled dimension is the length, as when a seed is measured).
class SeedSizeSampler {
 public:
  SeedSizeSampler(const SizeDistribution& distribution, std::uint64_t seed);
  SeedSize next();
  const SizeDistribution& distribution() const { return dist_; }

 private:
  double truncated(double mean);
  SizeDistribution dist_;
  std::mt19937_64 rng_;
  PortableNormal normal_;
};

// Per-particle scale factors for a template grown as a whole (scaled_template): a normal of
// mean 1 and standard deviation relative_sd, truncated at +-truncation_sd standard deviations
// (the same bounds, checks and draws as one dimension of SeedSizeSampler).
class ScaleSampler {
 public:
  ScaleSampler(double relative_sd, double truncation_sd, std::uint64_t seed);
  double next();

 private:
  double relative_sd_, truncation_sd_;
  std::mt19937_64 rng_;
  PortableNormal normal_;
};

// ---------------------------------------------------------------------------------------
// Pictures
// ---------------------------------------------------------------------------------------

// Three orthographic views (top x-y, front x-z, side y-z) with the ellipsoid outline, to PNG.
void draw_model_png(const ParticleModel& model, const std::string& path);
// Every model in `models` in one comparison figure (three views each), to PNG.
void draw_models_comparison_png(const std::vector<ParticleModel>& models,
                                const std::string& title, const std::string& path);

}  // namespace soydem
