// STL reading and writing: formats, units, placement and every kind of broken file.
#include "soydem/shapes_wall.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sys/stat.h>
#include <unistd.h>

using namespace soydem;
namespace fs = std::filesystem;

namespace {

// A unit cube with one corner at the origin (coordinates exact in float), 12 triangles.
SurfaceMesh cube() {
  SurfaceMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

fs::path temp_dir() {
  fs::path d = fs::temp_directory_path() / ("soydem_stl_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

// Expects read_stl to throw an Error whose message names the file and contains `what`.
void expect_error(const fs::path& p, const std::string& what) {
  try {
    read_stl(p.string());
    FAIL() << "no error for " << p;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

}  // namespace

TEST(Stl, AsciiAndBinaryReadIdentically) {
  const fs::path d = temp_dir();
  write_stl((d / "a.stl").string(), cube(), StlFormat::Ascii);
  write_stl((d / "b.stl").string(), cube(), StlFormat::Binary);
  const StlMesh a = read_stl((d / "a.stl").string());
  const StlMesh b = read_stl((d / "b.stl").string());
  EXPECT_EQ(a.format, StlFormat::Ascii);
  EXPECT_EQ(b.format, StlFormat::Binary);
  ASSERT_EQ(a.mesh.vertices.size(), 8u);  // welded: each corner once
  ASSERT_EQ(a.mesh.triangles.size(), 12u);
  ASSERT_EQ(b.mesh.vertices.size(), a.mesh.vertices.size());
  ASSERT_EQ(b.mesh.triangles, a.mesh.triangles);
  for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i)
    EXPECT_EQ(a.mesh.vertices[i], b.mesh.vertices[i]);
  EXPECT_EQ(a.skipped_degenerate, 0u);
  // A closed cube: every edge shared by exactly two triangles, so a sphere at a face centre
  // inside sees one contact per nearby face only.
  const MeshShape shape(a.mesh, "cube");
  std::vector<WallContact> out;
  shape.sphere_contacts(Vec3(0.5, 0.5, 0.1), 0.2, 0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].overlap, 0.1, 1e-12);
  fs::remove_all(d);
}

TEST(Stl, BinaryWhoseHeaderSaysSolidIsStillBinary) {
  const fs::path d = temp_dir();
  write_stl((d / "b.stl").string(), cube(), StlFormat::Binary);
  std::string data = slurp(d / "b.stl");
  std::memcpy(data.data(), "solid cube exported by a CAD tool", 33);
  spit(d / "s.stl", data);
  const StlMesh m = read_stl((d / "s.stl").string());
  EXPECT_EQ(m.format, StlFormat::Binary);
  EXPECT_EQ(m.mesh.triangles.size(), 12u);
  fs::remove_all(d);
}

TEST(Stl, UnitAndTransform) {
  const fs::path d = temp_dir();
  write_stl((d / "c.stl").string(), cube(), StlFormat::Ascii);
  StlReadOptions opt;
  opt.unit = length_unit_factor("mm", "test");
  opt.transform.scale = 2.0;
  opt.transform.rotation = MeshTransform::rotation_axis_angle_deg(Vec3(0, 0, 5), 90.0);
  opt.transform.translation = Vec3(0.1, 0.2, 0.3);
  const StlMesh m = read_stl((d / "c.stl").string(), opt);
  Aabb box;
  for (const auto& v : m.mesh.vertices) box.extend(v);
  // (x, y) -> (-y, x) after scaling 1 mm * 2 = 2 mm, then shifted.
  EXPECT_NEAR((box.lo - Vec3(0.1 - 0.002, 0.2, 0.3)).norm(), 0, 1e-12);
  EXPECT_NEAR((box.hi - Vec3(0.1, 0.2 + 0.002, 0.3 + 0.002)).norm(), 0, 1e-12);
  EXPECT_THROW(length_unit_factor("inch", "key 'unit'"), Error);
  fs::remove_all(d);
}

TEST(Stl, EulerAnglesAreExtrinsicXYZ) {
  const Quat q = MeshTransform::rotation_euler_xyz_deg(Vec3(90, 0, 90));
  // x-rotation first: y -> z; then z-rotation: z stays z. And x -> (z-rot) y.
  EXPECT_NEAR((q * Vec3::UnitY() - Vec3::UnitZ()).norm(), 0, 1e-12);
  EXPECT_NEAR((q * Vec3::UnitX() - Vec3::UnitY()).norm(), 0, 1e-12);
}

TEST(Stl, DegenerateTrianglesSkippedAndCounted) {
  const fs::path d = temp_dir();
  SurfaceMesh m = cube();
  m.vertices.emplace_back(2, 0, 0);
  m.triangles.push_back({0, 1, 8});  // collinear: zero area
  write_stl((d / "g.stl").string(), m, StlFormat::Binary);
  const StlMesh r = read_stl((d / "g.stl").string());
  EXPECT_EQ(r.triangles_in_file, 13u);
  EXPECT_EQ(r.skipped_degenerate, 1u);
  EXPECT_EQ(r.mesh.triangles.size(), 12u);
  SurfaceMesh all_bad;
  all_bad.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  all_bad.triangles = {{0, 1, 2}, {0, 0, 1}};
  write_stl((d / "bad.stl").string(), all_bad, StlFormat::Ascii);
  expect_error(d / "bad.stl", "degenerate");
  // Triangles of a real size lost to the weld (vertices within 1e-9 of the diagonal merge) when
  // one triangle lies 1e20 m away: they were "degenerate (zero area)".
  SurfaceMesh far = cube();
  for (const Vec3 p : {Vec3(1e20, 0, 0), Vec3(1e20 + 1e5, 0, 0), Vec3(1e20, 1e5, 0)}) far.vertices.push_back(p);
  far.triangles.push_back({8, 9, 10});
  write_stl((d / "far.stl").string(), far, StlFormat::Ascii);
  expect_error(d / "far.stl", "all 13 triangles collapse when vertices closer than");
  expect_error(d / "far.stl", "a stray vertex far away");
  fs::remove_all(d);
}

TEST(Stl, BrokenFilesNameTheFileAndTheProblem) {
  const fs::path d = temp_dir();
  expect_error(d / "missing.stl", "cannot open it: No such file or directory");
  // Refused before reading: a pipe (the format is told from the whole file's size) and a file
  // larger than 1 GiB (sparse here: nothing is written).
  ASSERT_EQ(::mkfifo((d / "pipe.stl").c_str(), 0600), 0);
  expect_error(d / "pipe.stl", "is a pipe or socket, not a regular file");
  { std::ofstream(d / "huge.stl").put('s'); }
  fs::resize_file(d / "huge.stl", (std::uintmax_t(1) << 30) + 1);
  expect_error(d / "huge.stl", "1073741825 bytes, more than the 1073741824 bytes (1 GiB) a wall mesh may have");
  fs::remove(d / "huge.stl");

  write_stl((d / "b.stl").string(), cube(), StlFormat::Binary);
  const std::string bin = slurp(d / "b.stl");
  spit(d / "trunc_bin.stl", bin.substr(0, bin.size() - 30));
  expect_error(d / "trunc_bin.stl", "truncated");

  write_stl((d / "a.stl").string(), cube(), StlFormat::Ascii);
  const std::string txt = slurp(d / "a.stl");
  spit(d / "trunc_ascii.stl", txt.substr(0, txt.size() / 2));
  expect_error(d / "trunc_ascii.stl", "truncated");

  std::string nan_txt = txt;
  const auto pos = nan_txt.find("vertex ") + 7;
  nan_txt.replace(pos, 1, "nan");
  spit(d / "nan_ascii.stl", nan_txt);
  expect_error(d / "nan_ascii.stl", "non-finite");

  std::string nan_bin = bin;
  const float bad = std::numeric_limits<float>::infinity();
  std::memcpy(nan_bin.data() + 84 + 50 * 3 + 12 + 4, &bad, 4);
  spit(d / "nan_bin.stl", nan_bin);
  expect_error(d / "nan_bin.stl", "non-finite");

  std::string empty_bin(84, '\0');
  spit(d / "zero_bin.stl", empty_bin);
  expect_error(d / "zero_bin.stl", "no triangles");
  spit(d / "zero_ascii.stl", "solid nothing\nendsolid nothing\n");
  expect_error(d / "zero_ascii.stl", "no triangles");

  spit(d / "tiny.stl", "abc");
  expect_error(d / "tiny.stl", "too short");
  spit(d / "junk.stl", "solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 zero\n");
  expect_error(d / "junk.stl", "not a number");
  fs::remove_all(d);
}

TEST(Stl, AsciiVariantsCrlfUppercaseSeveralSolids) {
  const fs::path d = temp_dir();
  const std::string facet =
      "FACET NORMAL 0 0 1\r\n OUTER LOOP\r\n VERTEX 0 0 0\r\n VERTEX 1 0 0\r\n VERTEX 0 1 0\r\n"
      " ENDLOOP\r\nENDFACET\r\n";
  const std::string facet2 =
      "facet normal 0 0 1\n outer loop\n vertex 1 0 0\n vertex 1 1 0\n vertex 0 1 0\n endloop\n"
      "endfacet\n";
  spit(d / "v.stl", "SOLID part one\r\n" + facet + "ENDSOLID part one\r\nsolid two\n" + facet2 +
                        "endsolid\n");
  const StlMesh m = read_stl((d / "v.stl").string());
  EXPECT_EQ(m.format, StlFormat::Ascii);
  EXPECT_EQ(m.mesh.triangles.size(), 2u);
  EXPECT_EQ(m.mesh.vertices.size(), 4u);  // the shared edge (1,0,0)-(0,1,0) is welded
  // The welded pair has one shared edge: a sphere on it sees one contact.
  const MeshShape shape(m.mesh, "two");
  std::vector<WallContact> out;
  shape.sphere_contacts(Vec3(0.5, 0.5, 0.1), 0.2, 0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].overlap, 0.1, 1e-12);
  fs::remove_all(d);
}

TEST(Stl, TruncatedBinaryWithSolidHeaderIsReported) {
  const fs::path d = temp_dir();
  write_stl((d / "b.stl").string(), cube(), StlFormat::Binary);
  std::string data = slurp(d / "b.stl");
  std::memcpy(data.data(), "solid cube", 10);
  spit(d / "t.stl", data.substr(0, data.size() - 7));
  expect_error(d / "t.stl", "truncated");
  fs::remove_all(d);
}
