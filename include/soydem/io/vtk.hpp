// ParaView output: VTK XML UnstructuredGrid files (.vtu) written by hand, and a .pvd
// collection that ties them into a time series. See docs/output.md for how to view them.
//
// Files are written atomically (temporary file + rename); a failure throws soydem::Error
// naming the path; a NaN or infinite value is never written: the writer throws an Error
// naming the array and the index instead.
#pragma once

#include "soydem/geometry.hpp"
#include "soydem/types.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace soydem::io {

// How numbers are stored in the file. Integer types require integral values in range.
enum class VtkType { Float64, Float32, Int32, Int64, UInt8 };

// One named point or cell attribute. Tuple-major: values[i * components + c].
struct DataArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
  VtkType type = VtkType::Float64;

  std::size_t tuples() const {
    return components > 0 ? values.size() / static_cast<std::size_t>(components) : 0;
  }

  static DataArray scalars(std::string name, std::vector<double> values,
                           VtkType type = VtkType::Float64);
  static DataArray vectors(std::string name, const std::vector<Vec3>& values,
                           VtkType type = VtkType::Float64);
  static DataArray integers(std::string name, const std::vector<int>& values);
  static DataArray integers(std::string name, const std::vector<std::int64_t>& values);
};

enum class VtkEncoding {
  Base64Inline,  // format="binary": a valid XML file, 4/3 the size of the raw data
  RawAppended,   // <AppendedData encoding="raw">: smallest and fastest, not plain XML
};

struct VtkOptions {
  VtkEncoding encoding = VtkEncoding::Base64Inline;
  // Written as the field-data array "TimeValue", which ParaView shows as the time when a
  // file is opened on its own (without the .pvd).
  std::optional<double> time;
};

// Spheres as VTK_VERTEX cells: one point per sphere at its centre, the point array
// "radius", then `point_fields` (one tuple per sphere each). Positions are Float64.
void write_spheres_vtu(const std::string& path, const std::vector<Vec3>& centers,
                       const std::vector<double>& radii,
                       const std::vector<DataArray>& point_fields = {},
                       const VtkOptions& options = {});

// Ellipsoids (orientation: principal frame -> world) as VTK_VERTEX points with the arrays
// "radius" (largest semi-axis), "semi_axes" (3) and "shape" (9, the active tensors): the
// symmetric tensor R diag(a, b, c) R^T, whose eigenvectors are the principal axes and whose
// eigenvalues are the semi-axes, so ParaView's Tensor Glyph (sphere, Extract Eigenvalues,
// Scale Factor 2) draws each ellipsoid. Then `point_fields`.
void write_ellipsoids_vtu(const std::string& path, const std::vector<Vec3>& centers,
                          const std::vector<Quat>& orientations, const std::vector<Vec3>& semi_axes,
                          const std::vector<DataArray>& point_fields = {},
                          const VtkOptions& options = {});

// A triangle surface (walls) as VTK_TRIANGLE cells; cell_fields have one tuple per
// triangle, point_fields one per vertex.
void write_surface_vtu(const std::string& path, const SurfaceMesh& mesh,
                       const std::vector<DataArray>& cell_fields = {},
                       const std::vector<DataArray>& point_fields = {},
                       const VtkOptions& options = {});

// Line segments (VTK_LINE cells) between points[a] and points[b] of each segment, e.g. the
// contact network (force chains): cell_fields have one tuple per segment.
void write_lines_vtu(const std::string& path, const std::vector<Vec3>& points,
                     const std::vector<std::array<int, 2>>& segments,
                     const std::vector<DataArray>& cell_fields = {}, const VtkOptions& options = {});

// Several surfaces in one mesh; part[t] is the index in `parts` of triangle t (write it as a
// cell field, e.g. "wall", to colour or threshold the walls in ParaView).
struct MergedSurface {
  SurfaceMesh mesh;
  std::vector<int> part;
};
MergedSurface merge_surfaces(const std::vector<SurfaceMesh>& parts);

// The mesh moved by a wall group's pose (local -> world).
SurfaceMesh transform_surface(const SurfaceMesh& mesh, const Pose& pose);

// A ParaView collection (.pvd): one DataSet entry per (time, part) with a file name relative
// to the .pvd's directory. The .pvd is rewritten atomically after every add(), so a run that
// stops at any point leaves a valid series of the files written so far.
class PvdCollection {
 public:
  struct Entry {
    double time = 0;
    std::string file;   // relative to the .pvd's directory, '/' separators
    int part = 0;
    std::string group;
    std::string name;   // block name shown by ParaView's reader when several parts
  };

  explicit PvdCollection(std::string pvd_path);

  // `dataset_path` is a path as the caller wrote it (absolute or relative to the current
  // directory); the file must exist. Throws Error for a non-finite time or a missing file.
  void add(double time, const std::string& dataset_path, int part = 0,
           const std::string& group = "", const std::string& name = "");

  const std::string& path() const { return path_; }
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  void rewrite() const;
  std::string path_;
  std::vector<Entry> entries_;
};

// One numbered .vtu per frame plus the .pvd that lists them:
//   <directory>/<name>.pvd  and  <directory>/<name>/<name>_000000.vtu, _000001.vtu, ...
// Each add_* writes the next frame, then rewrites the .pvd (both atomically).
class VtuSeries {
 public:
  VtuSeries(std::string directory, std::string name, VtkOptions options = {});

  void add_spheres(double time, const std::vector<Vec3>& centers, const std::vector<double>& radii,
                   const std::vector<DataArray>& point_fields = {});
  void add_ellipsoids(double time, const std::vector<Vec3>& centers,
                      const std::vector<Quat>& orientations, const std::vector<Vec3>& semi_axes,
                      const std::vector<DataArray>& point_fields = {});
  void add_surface(double time, const SurfaceMesh& mesh,
                   const std::vector<DataArray>& cell_fields = {},
                   const std::vector<DataArray>& point_fields = {});

  std::size_t frames() const { return next_; }
  const PvdCollection& collection() const { return pvd_; }

 private:
  // Checks the time, lets `write` write the next frame's file with the series options at that
  // time, and lists it in the collection.
  void add_frame(double time, const std::function<void(const std::string& path, const VtkOptions& o)>& write);
  std::string directory_, name_;
  VtkOptions options_;
  PvdCollection pvd_;
  std::size_t next_ = 0;
};

// Characters that must be escaped inside an XML attribute value.
std::string xml_escape(const std::string& text);

}  // namespace soydem::io
