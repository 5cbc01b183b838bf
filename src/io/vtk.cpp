#include "soydem/io/vtk.hpp"

#include "soydem/io/file_output.hpp"

#include <fmt/core.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>

namespace soydem::io {

namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little,
              "the VTK writer stores native bytes and declares them LittleEndian");

// ---------------------------------------------------------------------------------------
// DataArray helpers

DataArray DataArray::scalars(std::string name, std::vector<double> values, VtkType type) {
  return DataArray{std::move(name), 1, std::move(values), type};
}

DataArray DataArray::vectors(std::string name, const std::vector<Vec3>& values, VtkType type) {
  DataArray a{std::move(name), 3, {}, type};
  a.values.reserve(values.size() * 3);
  for (const Vec3& v : values) a.values.insert(a.values.end(), {v.x(), v.y(), v.z()});
  return a;
}

DataArray DataArray::integers(std::string name, const std::vector<int>& values) {
  return DataArray{std::move(name), 1, std::vector<double>(values.begin(), values.end()),
                   VtkType::Int32};
}

DataArray DataArray::integers(std::string name, const std::vector<std::int64_t>& values) {
  DataArray a{std::move(name), 1, {}, VtkType::Int64};
  a.values.reserve(values.size());
  for (std::int64_t v : values) {
    // Doubles hold integers exactly up to 2^53; ids beyond that would be silently changed.
    if (std::abs(static_cast<double>(v)) > 9007199254740992.0)
      throw Error(fmt::format("array '{}': integer {} is too large to store exactly", a.name, v));
    a.values.push_back(static_cast<double>(v));
  }
  return a;
}

std::string xml_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char ch : text) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      case '\n': out += "&#10;"; break;
      case '\t': out += "&#9;"; break;
      default:
        // Other control characters are not allowed in XML 1.0 at all.
        out += (static_cast<unsigned char>(ch) < 0x20) ? '?' : ch;
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// Encoding

namespace {

const char* type_name(VtkType t) {
  switch (t) {
    case VtkType::Float64: return "Float64";
    case VtkType::Float32: return "Float32";
    case VtkType::Int32: return "Int32";
    case VtkType::Int64: return "Int64";
    case VtkType::UInt8: return "UInt8";
  }
  return "?";
}

std::size_t type_size(VtkType t) {
  switch (t) {
    case VtkType::Float64: return 8;
    case VtkType::Float32: return 4;
    case VtkType::Int32: return 4;
    case VtkType::Int64: return 8;
    case VtkType::UInt8: return 1;
  }
  return 0;
}

// An array ready to be written: a pointer to the caller's values (not copied).
struct ArrayView {
  std::string name;  // empty for the Points array
  int components = 1;
  VtkType type = VtkType::Float64;
  const double* values = nullptr;
  std::size_t count = 0;  // number of values (tuples * components)
  std::size_t bytes() const { return count * type_size(type); }
};

template <class T>
void append_as(std::vector<unsigned char>& out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.insert(out.end(), b, b + sizeof(T));
}

// Converts to the stored type, refusing values that would be written wrong.
std::vector<unsigned char> to_bytes(const ArrayView& a, const std::string& path) {
  std::vector<unsigned char> out;
  out.reserve(8 + a.bytes());
  append_as<std::uint64_t>(out, a.bytes());  // header_type="UInt64": byte count of the data
  const std::string label = a.name.empty() ? std::string("Points") : a.name;
  auto bad = [&](std::size_t k, const char* why) {
    const std::size_t tuple = k / static_cast<std::size_t>(a.components);
    const int comp = static_cast<int>(k % static_cast<std::size_t>(a.components));
    return Error(fmt::format("'{}': array '{}' value {} at index {} (component {}) {}", path,
                             label, a.values[k], tuple, comp, why));
  };
  for (std::size_t k = 0; k < a.count; ++k) {
    const double v = a.values[k];
    if (!std::isfinite(v)) throw bad(k, "is not finite");
    switch (a.type) {
      case VtkType::Float64: append_as<double>(out, v); break;
      case VtkType::Float32:
        if (std::abs(v) > std::numeric_limits<float>::max()) throw bad(k, "overflows Float32");
        append_as<float>(out, static_cast<float>(v));
        break;
      case VtkType::Int32:
        if (v != std::floor(v) || v < -2147483648.0 || v > 2147483647.0)
          throw bad(k, "is not an Int32");
        append_as<std::int32_t>(out, static_cast<std::int32_t>(v));
        break;
      case VtkType::Int64:
        if (v != std::floor(v) || std::abs(v) > 9.2e18) throw bad(k, "is not an Int64");
        append_as<std::int64_t>(out, static_cast<std::int64_t>(v));
        break;
      case VtkType::UInt8:
        if (v != std::floor(v) || v < 0 || v > 255) throw bad(k, "is not a UInt8");
        append_as<std::uint8_t>(out, static_cast<std::uint8_t>(v));
        break;
    }
  }
  return out;
}

std::string base64(const std::vector<unsigned char>& in) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= in.size(); i += 3) {
    const unsigned v = (in[i] << 16) | (in[i + 1] << 8) | in[i + 2];
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += table[v & 63];
  }
  const std::size_t rest = in.size() - i;
  if (rest > 0) {
    unsigned v = in[i] << 16;
    if (rest == 2) v |= in[i + 1] << 8;
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += rest == 2 ? table[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// Writes one UnstructuredGrid piece. All arrays are converted (and so validated) before the
// first byte goes to disk: a rejected value leaves no file behind.
class VtuWriter {
 public:
  VtuWriter(std::string path, const VtkOptions& options) : path_(std::move(path)), opt_(options) {}

  void write(std::size_t points, std::size_t cells, const ArrayView& point_coords,
             const std::vector<ArrayView>& point_data, const std::string& active_scalars,
             const std::string& active_tensors, const std::vector<ArrayView>& cell_data, const ArrayView& connectivity,
             const ArrayView& offsets, const ArrayView& types) {
    std::vector<const ArrayView*> order;  // in file order
    std::vector<ArrayView> field;
    double time_value = 0;
    if (opt_.time) {
      time_value = *opt_.time;
      field.push_back({"TimeValue", 1, VtkType::Float64, &time_value, 1});
    }
    for (auto& a : field) order.push_back(&a);
    for (auto& a : point_data) order.push_back(&a);
    for (auto& a : cell_data) order.push_back(&a);
    order.push_back(&point_coords);
    order.push_back(&connectivity);
    order.push_back(&offsets);
    order.push_back(&types);

    std::vector<std::vector<unsigned char>> blobs;
    blobs.reserve(order.size());
    for (const ArrayView* a : order) blobs.push_back(to_bytes(*a, path_));

    const bool appended = opt_.encoding == VtkEncoding::RawAppended;
    std::size_t next_offset = 0;
    std::size_t index = 0;
    std::string xml;
    auto array_xml = [&](const ArrayView& a, const std::string& indent, bool tuples_attr) {
      std::string s = fmt::format("{}<DataArray type=\"{}\"", indent, type_name(a.type));
      if (!a.name.empty()) s += fmt::format(" Name=\"{}\"", xml_escape(a.name));
      if (a.components != 1) s += fmt::format(" NumberOfComponents=\"{}\"", a.components);
      if (tuples_attr) s += fmt::format(" NumberOfTuples=\"{}\"", a.count / a.components);
      const std::vector<unsigned char>& blob = blobs[index++];
      if (appended) {
        s += fmt::format(" format=\"appended\" offset=\"{}\"/>\n", next_offset);
        next_offset += blob.size();
      } else {
        s += fmt::format(" format=\"binary\">{}</DataArray>\n", base64(blob));
      }
      return s;
    };

    xml += "<?xml version=\"1.0\"?>\n";
    xml += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
           "header_type=\"UInt64\">\n";
    xml += "  <UnstructuredGrid>\n";
    if (!field.empty()) {
      xml += "    <FieldData>\n";
      for (auto& a : field) xml += array_xml(a, "      ", true);
      xml += "    </FieldData>\n";
    }
    xml += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", points, cells);
    if (point_data.empty()) {
      xml += "      <PointData/>\n";
    } else {
      xml += "      <PointData";
      if (!active_scalars.empty()) xml += fmt::format(" Scalars=\"{}\"", xml_escape(active_scalars));
      if (!active_tensors.empty()) xml += fmt::format(" Tensors=\"{}\"", xml_escape(active_tensors));
      xml += ">\n";
      for (auto& a : point_data) xml += array_xml(a, "        ", false);
      xml += "      </PointData>\n";
    }
    if (cell_data.empty()) {
      xml += "      <CellData/>\n";
    } else {
      xml += "      <CellData>\n";
      for (auto& a : cell_data) xml += array_xml(a, "        ", false);
      xml += "      </CellData>\n";
    }
    xml += "      <Points>\n" + array_xml(point_coords, "        ", false) + "      </Points>\n";
    xml += "      <Cells>\n";
    xml += array_xml(connectivity, "        ", false);
    xml += array_xml(offsets, "        ", false);
    xml += array_xml(types, "        ", false);
    xml += "      </Cells>\n";
    xml += "    </Piece>\n";
    xml += "  </UnstructuredGrid>\n";

    AtomicOutputFile out{fs::path(path_)};
    out.write(xml);
    if (appended) {
      out.write("  <AppendedData encoding=\"raw\">\n   _");
      for (auto& blob : blobs) out.write(blob.data(), blob.size());
      out.write("\n  </AppendedData>\n");
    }
    out.write("</VTKFile>\n");
    out.commit();
  }

 private:
  std::string path_;
  VtkOptions opt_;
};

void check_fields(const std::string& path, const std::vector<DataArray>& fields,
                  std::size_t tuples, const char* what, std::set<std::string>& names) {
  for (const DataArray& f : fields) {
    if (f.name.empty()) throw Error(fmt::format("'{}': a {} array has no name", path, what));
    if (!names.insert(f.name).second)
      throw Error(fmt::format("'{}': array name '{}' is used twice", path, f.name));
    if (f.components < 1)
      throw Error(fmt::format("'{}': array '{}' has {} components", path, f.name, f.components));
    if (f.values.size() != tuples * static_cast<std::size_t>(f.components))
      throw Error(fmt::format("'{}': {} array '{}' has {} values, expected {} ({} x {})", path,
                              what, f.name, f.values.size(),
                              tuples * static_cast<std::size_t>(f.components), tuples,
                              f.components));
  }
}

std::vector<ArrayView> views_of(const std::vector<DataArray>& fields) {
  std::vector<ArrayView> v;
  for (const DataArray& f : fields)
    v.push_back({f.name, f.components, f.type, f.values.data(), f.values.size()});
  return v;
}

std::vector<double> flatten(const std::vector<Vec3>& points) {
  std::vector<double> flat;
  flat.reserve(points.size() * 3);
  for (const Vec3& p : points) flat.insert(flat.end(), {p.x(), p.y(), p.z()});
  return flat;
}

constexpr double kVtkVertex = 1;
constexpr double kVtkLine = 3;
constexpr double kVtkTriangle = 5;

}  // namespace

// ---------------------------------------------------------------------------------------

void write_spheres_vtu(const std::string& path, const std::vector<Vec3>& centers,
                       const std::vector<double>& radii,
                       const std::vector<DataArray>& point_fields, const VtkOptions& options) {
  const std::size_t n = centers.size();
  if (radii.size() != n)
    throw Error(fmt::format("'{}': {} centres but {} radii", path, n, radii.size()));
  for (std::size_t i = 0; i < n; ++i)
    if (!(radii[i] >= 0))
      throw Error(fmt::format("'{}': radius {} at index {} is not >= 0", path, radii[i], i));
  std::set<std::string> names{"radius"};
  check_fields(path, point_fields, n, "point", names);

  const std::vector<double> coords = flatten(centers);
  std::vector<double> connectivity(n), offsets(n), types(n, kVtkVertex);
  for (std::size_t i = 0; i < n; ++i) {
    connectivity[i] = static_cast<double>(i);
    offsets[i] = static_cast<double>(i + 1);
  }
  std::vector<ArrayView> pd{{"radius", 1, VtkType::Float64, radii.data(), n}};
  for (auto& v : views_of(point_fields)) pd.push_back(v);
  VtuWriter(path, options)
      .write(n, n, {"", 3, VtkType::Float64, coords.data(), coords.size()}, pd, "radius", "", {},
             {"connectivity", 1, VtkType::Int32, connectivity.data(), n},
             {"offsets", 1, VtkType::Int32, offsets.data(), n},
             {"types", 1, VtkType::UInt8, types.data(), n});
}

void write_ellipsoids_vtu(const std::string& path, const std::vector<Vec3>& centers,
                          const std::vector<Quat>& orientations, const std::vector<Vec3>& semi_axes,
                          const std::vector<DataArray>& point_fields, const VtkOptions& options) {
  const std::size_t n = centers.size();
  if (orientations.size() != n || semi_axes.size() != n)
    throw Error(fmt::format("'{}': {} centres, {} orientations and {} semi-axes", path, n,
                            orientations.size(), semi_axes.size()));
  std::set<std::string> names{"radius", "semi_axes", "shape"};
  check_fields(path, point_fields, n, "point", names);
  std::vector<double> radius(n), axes, shape;
  axes.reserve(3 * n);
  shape.reserve(9 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& a = semi_axes[i];
    if (!(a.minCoeff() > 0) || !a.allFinite())
      throw Error(fmt::format("'{}': semi-axes ({}, {}, {}) at index {} are not all > 0", path,
                              a.x(), a.y(), a.z(), i));
    const double qn = orientations[i].norm();
    if (!(std::abs(qn - 1) < 1e-6))
      throw Error(fmt::format("'{}': orientation at index {} is not a unit quaternion (norm {})",
                              path, i, qn));
    radius[i] = a.maxCoeff();
    axes.insert(axes.end(), {a.x(), a.y(), a.z()});
    // Symmetric, eigenvectors = principal axes (world), eigenvalues = semi-axes.
    const Mat3 R = orientations[i].normalized().toRotationMatrix();
    const Mat3 T = R * a.asDiagonal() * R.transpose();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) shape.push_back(0.5 * (T(r, c) + T(c, r)));
  }
  const std::vector<double> coords = flatten(centers);
  std::vector<double> connectivity(n), offsets(n), types(n, kVtkVertex);
  for (std::size_t i = 0; i < n; ++i) {
    connectivity[i] = static_cast<double>(i);
    offsets[i] = static_cast<double>(i + 1);
  }
  std::vector<ArrayView> pd{{"radius", 1, VtkType::Float64, radius.data(), n},
                            {"semi_axes", 3, VtkType::Float64, axes.data(), axes.size()},
                            {"shape", 9, VtkType::Float64, shape.data(), shape.size()}};
  for (auto& v : views_of(point_fields)) pd.push_back(v);
  VtuWriter(path, options)
      .write(n, n, {"", 3, VtkType::Float64, coords.data(), coords.size()}, pd, "radius", "shape",
             {}, {"connectivity", 1, VtkType::Int32, connectivity.data(), n},
             {"offsets", 1, VtkType::Int32, offsets.data(), n},
             {"types", 1, VtkType::UInt8, types.data(), n});
}

namespace {

// Cells of N points each (triangles, line segments) over `points`, as one .vtu: the indices
// checked against the points (named in the message as `cell_word` and `point_word`), Int32.
template <std::size_t N>
void write_cells_vtu(const std::string& path, const std::vector<Vec3>& points, VtkType point_type,
                     const std::vector<std::array<int, N>>& cells, double cell_type, const char* cell_word,
                     const char* point_word, const std::vector<DataArray>& point_fields,
                     const std::vector<DataArray>& cell_fields, const VtkOptions& options) {
  const std::size_t np = points.size(), nc = cells.size();
  std::set<std::string> names;
  check_fields(path, point_fields, np, "point", names);
  check_fields(path, cell_fields, nc, "cell", names);
  std::vector<double> connectivity, offsets(nc), types(nc, cell_type);
  connectivity.reserve(N * nc);
  for (std::size_t c = 0; c < nc; ++c) {
    for (int k : cells[c]) {
      if (k < 0 || static_cast<std::size_t>(k) >= np)
        throw Error(fmt::format("'{}': {} {} refers to {} {} of {}", path, cell_word, c, point_word, k, np));
      connectivity.push_back(k);
    }
    offsets[c] = static_cast<double>(N * (c + 1));
  }
  const std::vector<double> coords = flatten(points);
  VtuWriter(path, options)
      .write(np, nc, {"", 3, point_type, coords.data(), coords.size()}, views_of(point_fields), "", "",
             views_of(cell_fields), {"connectivity", 1, VtkType::Int32, connectivity.data(), connectivity.size()},
             {"offsets", 1, VtkType::Int32, offsets.data(), nc}, {"types", 1, VtkType::UInt8, types.data(), nc});
}

}  // namespace

void write_surface_vtu(const std::string& path, const SurfaceMesh& mesh,
                       const std::vector<DataArray>& cell_fields,
                       const std::vector<DataArray>& point_fields, const VtkOptions& options) {
  // Walls in single precision (0.03 µm at half a metre, far below what a picture shows) and 32-bit
  // indices: a perforated deck was 3.3 MB a frame, written again at every frame it moves.
  write_cells_vtu(path, mesh.vertices, VtkType::Float32, mesh.triangles, kVtkTriangle, "triangle", "vertex",
                  point_fields, cell_fields, options);
}

void write_lines_vtu(const std::string& path, const std::vector<Vec3>& points,
                     const std::vector<std::array<int, 2>>& segments, const std::vector<DataArray>& cell_fields,
                     const VtkOptions& options) {
  write_cells_vtu(path, points, VtkType::Float64, segments, kVtkLine, "segment", "point", {}, cell_fields, options);
}

MergedSurface merge_surfaces(const std::vector<SurfaceMesh>& parts) {
  MergedSurface m;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const int base = static_cast<int>(m.mesh.vertices.size());
    m.mesh.vertices.insert(m.mesh.vertices.end(), parts[p].vertices.begin(),
                           parts[p].vertices.end());
    for (const auto& t : parts[p].triangles) {
      m.mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
      m.part.push_back(static_cast<int>(p));
    }
  }
  return m;
}

SurfaceMesh transform_surface(const SurfaceMesh& mesh, const Pose& pose) {
  SurfaceMesh out = mesh;
  for (Vec3& v : out.vertices) v = pose.to_world(v);
  return out;
}

// ---------------------------------------------------------------------------------------
// PVD

PvdCollection::PvdCollection(std::string pvd_path) : path_(std::move(pvd_path)) {
  if (path_.empty()) throw Error("pvd collection: empty path");
}

void PvdCollection::add(double time, const std::string& dataset_path, int part,
                        const std::string& group, const std::string& name) {
  if (!std::isfinite(time))
    throw Error(fmt::format("'{}': time {} of '{}' is not finite", path_, time, dataset_path));
  std::error_code ec;
  if (!fs::is_regular_file(dataset_path, ec))
    throw Error(fmt::format("'{}': data set '{}' does not exist", path_, dataset_path));
  const fs::path pvd_dir = fs::absolute(fs::path(path_)).lexically_normal().parent_path();
  const fs::path file = fs::absolute(fs::path(dataset_path)).lexically_normal();
  fs::path rel = file.lexically_relative(pvd_dir);
  if (rel.empty()) rel = file;
  entries_.push_back({time, rel.generic_string(), part, group, name});
  try {
    rewrite();
  } catch (...) {
    entries_.pop_back();
    throw;
  }
}

void PvdCollection::rewrite() const {
  std::string xml = "<?xml version=\"1.0\"?>\n";
  xml += "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n";
  xml += "  <Collection>\n";
  for (const Entry& e : entries_) {
    xml += fmt::format("    <DataSet timestep=\"{}\" group=\"{}\" part=\"{}\"", format_double(e.time),
                       xml_escape(e.group), e.part);
    if (!e.name.empty()) xml += fmt::format(" name=\"{}\"", xml_escape(e.name));
    xml += fmt::format(" file=\"{}\"/>\n", xml_escape(e.file));
  }
  xml += "  </Collection>\n";
  xml += "</VTKFile>\n";
  write_file_atomically(fs::path(path_), xml);
}

}  // namespace soydem::io

namespace soydem::io {

VtuSeries::VtuSeries(std::string directory, std::string name, VtkOptions options)
    : directory_(std::move(directory)),
      name_(std::move(name)),
      options_(options),
      pvd_((fs::path(directory_) / (name_ + ".pvd")).string()) {
  if (name_.empty() || name_.find('/') != std::string::npos)
    throw Error(fmt::format("output series in '{}': invalid name '{}'", directory_, name_));
}

void VtuSeries::add_frame(double time,
                          const std::function<void(const std::string& path, const VtkOptions& o)>& write) {
  if (!std::isfinite(time)) throw Error(fmt::format("'{}': time {} is not finite", pvd_.path(), time));
  const std::string path = (fs::path(directory_) / name_ / fmt::format("{}_{:06d}.vtu", name_, next_)).string();
  VtkOptions o = options_;
  o.time = time;
  write(path, o);
  pvd_.add(time, path);
  ++next_;
}

void VtuSeries::add_spheres(double time, const std::vector<Vec3>& centers,
                            const std::vector<double>& radii,
                            const std::vector<DataArray>& point_fields) {
  add_frame(time, [&](const std::string& path, const VtkOptions& o) {
    write_spheres_vtu(path, centers, radii, point_fields, o);
  });
}

void VtuSeries::add_ellipsoids(double time, const std::vector<Vec3>& centers,
                               const std::vector<Quat>& orientations,
                               const std::vector<Vec3>& semi_axes,
                               const std::vector<DataArray>& point_fields) {
  add_frame(time, [&](const std::string& path, const VtkOptions& o) {
    write_ellipsoids_vtu(path, centers, orientations, semi_axes, point_fields, o);
  });
}

void VtuSeries::add_surface(double time, const SurfaceMesh& mesh,
                            const std::vector<DataArray>& cell_fields,
                            const std::vector<DataArray>& point_fields) {
  add_frame(time, [&](const std::string& path, const VtkOptions& o) {
    write_surface_vtu(path, mesh, cell_fields, point_fields, o);
  });
}

}  // namespace soydem::io
