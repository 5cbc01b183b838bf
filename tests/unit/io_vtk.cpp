// VTK/PVD writers, checked by reading the files back with an independent Python reader
// (tests/tools/read_vtk.py, standard library only) and, when installed, with VTK itself.
#include "soydem/io/file_output.hpp"
#include "soydem/io/vtk.hpp"

#include "support/shell.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <unistd.h>

namespace fs = std::filesystem;
using namespace soydem;
using namespace soydem::io;

namespace {

using soydem::testing::python3;
using soydem::testing::read_vtk;
using soydem::testing::shell;
using soydem::testing::ShellResult;

const std::string kReader = std::string(SOYDEM_SOURCE_DIR) + "/tests/tools/read_vtk.py";

using VtkTest = soydem::testing::TempDirTest;

std::vector<double> values_of(const nlohmann::json& a) { return a["values"].get<std::vector<double>>(); }

// Five spheres with awkward numbers (not representable in short decimal or float).
struct SphereData {
  std::vector<Vec3> centers{{0.1, -0.2, 0.3}, {1.0 / 3, 2.0 / 7, -1e-9}, {12345.678, 0, 1e-300},
                            {-0.5, 0.25, 0.125}, {0, 0, 0}};
  std::vector<double> radii{0.001, 0.0035, 1.0 / 3000, 2.5e-3, 0.0};
  std::vector<Vec3> velocity{{1, 2, 3}, {-0.1, 0.2, -0.3}, {1e-12, 0, 0}, {0, 0, -9.81}, {0.7, 0.1, 0}};
  std::vector<std::int64_t> ids{10, 11, 12, 4000000000LL, -3};
  std::vector<int> material{0, 1, 2, 1, 0};
  std::vector<double> speed_f32{0.1, 1.0 / 3, 2, 1e-8, 7};
  std::vector<DataArray> fields() const {
    return {DataArray::vectors("velocity", velocity), DataArray::integers("id", ids),
            DataArray::integers("material", material),
            DataArray::scalars("speed", speed_f32, VtkType::Float32)};
  }
};

void expect_spheres(const nlohmann::json& j, const SphereData& d) {
  const std::size_t n = d.centers.size();
  ASSERT_EQ(j["number_of_points"].get<std::size_t>(), n);
  ASSERT_EQ(j["number_of_cells"].get<std::size_t>(), n);
  EXPECT_EQ(j["points_type"], "Float64");
  const auto pts = j["points"].get<std::vector<double>>();
  ASSERT_EQ(pts.size(), 3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(pts[3 * i + c], d.centers[i][c]) << i << "," << c;
  const auto& pd = j["point_data"];
  EXPECT_EQ(values_of(pd["radius"]), d.radii);
  EXPECT_EQ(pd["radius"]["type"], "Float64");
  ASSERT_EQ(pd["velocity"]["components"], 3);
  const auto vel = values_of(pd["velocity"]);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(vel[3 * i + c], d.velocity[i][c]);
  EXPECT_EQ(pd["id"]["type"], "Int64");
  EXPECT_EQ(pd["id"]["values"].get<std::vector<std::int64_t>>(), d.ids);
  EXPECT_EQ(pd["material"]["type"], "Int32");
  EXPECT_EQ(pd["material"]["values"].get<std::vector<int>>(), d.material);
  EXPECT_EQ(pd["speed"]["type"], "Float32");
  const auto sp = values_of(pd["speed"]);
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(sp[i], static_cast<double>(static_cast<float>(d.speed_f32[i])));
  // One VTK_VERTEX per sphere.
  const auto& cells = j["cells"];
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(cells["connectivity"][i], i);
    EXPECT_EQ(cells["offsets"][i], i + 1);
    EXPECT_EQ(cells["types"][i], 1);
  }
}

}  // namespace

TEST_F(VtkTest, SpheresBase64RoundTripIsExact) {
  SphereData d;
  const fs::path f = dir / "out" / "spheres.vtu";
  write_spheres_vtu(f.string(), d.centers, d.radii, d.fields(), {VtkEncoding::Base64Inline, 0.25});
  const auto j = read_vtk(f);
  EXPECT_EQ(j["encoding"], "inline");
  expect_spheres(j, d);
  EXPECT_EQ(values_of(j["field_data"]["TimeValue"]), std::vector<double>{0.25});
}

TEST_F(VtkTest, SpheresRawAppendedRoundTripIsExact) {
  SphereData d;
  const fs::path f = dir / "spheres_raw.vtu";
  write_spheres_vtu(f.string(), d.centers, d.radii, d.fields(), {VtkEncoding::RawAppended, {}});
  const auto j = read_vtk(f);
  EXPECT_EQ(j["encoding"], "appended");
  expect_spheres(j, d);
  EXPECT_TRUE(j["field_data"].empty());
  // Raw is the compact one: smaller than the base64 file of the same data.
  const fs::path g = dir / "spheres_b64.vtu";
  write_spheres_vtu(g.string(), d.centers, d.radii, d.fields());
  EXPECT_LT(fs::file_size(f), fs::file_size(g));
}

TEST_F(VtkTest, EmptySphereSetIsAValidFile) {
  const fs::path f = dir / "empty.vtu";
  write_spheres_vtu(f.string(), {}, {});
  const auto j = read_vtk(f);
  EXPECT_EQ(j["number_of_points"], 0);
  EXPECT_TRUE(j["points"].empty());
}

// Walls are written in single precision (points Float32, indices Int32: a perforated deck's
// frame halved), so a coordinate comes back as the nearest float: 0.1 within 1.5e-9.
TEST_F(VtkTest, SurfaceWithCellAndPointFields) {
  SurfaceMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0.1, 1, 0.5}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  for (auto enc : {VtkEncoding::Base64Inline, VtkEncoding::RawAppended}) {
    const fs::path f = dir / "wall.vtu";
    write_surface_vtu(f.string(), m,
                      {DataArray::integers("wall", std::vector<int>{3, 7}),
                       DataArray::vectors("force", {{0.5, 0, -1}, {1e-3, 2e-3, 3e-3}})},
                      {DataArray::scalars("height", {0, 0, 0, 0.5})}, {enc, {}});
    const auto j = read_vtk(f);
    EXPECT_EQ(j["number_of_points"], 4);
    EXPECT_EQ(j["number_of_cells"], 2);
    EXPECT_EQ(j["cells"]["connectivity"].get<std::vector<int>>(), (std::vector<int>{0, 1, 2, 0, 2, 3}));
    EXPECT_EQ(j["cells"]["offsets"].get<std::vector<int>>(), (std::vector<int>{3, 6}));
    EXPECT_EQ(j["cells"]["types"].get<std::vector<int>>(), (std::vector<int>{5, 5}));
    EXPECT_EQ(j["points"][11], 0.5);
    EXPECT_EQ(j["points_type"], "Float32");
    EXPECT_EQ(j["points"][9].get<double>(), static_cast<double>(0.1f));
    EXPECT_NEAR(j["points"][9].get<double>(), 0.1, 1.5e-9);
    EXPECT_EQ(j["cell_data"]["wall"]["values"].get<std::vector<int>>(), (std::vector<int>{3, 7}));
    EXPECT_EQ(values_of(j["cell_data"]["force"]), (std::vector<double>{0.5, 0, -1, 1e-3, 2e-3, 3e-3}));
    EXPECT_EQ(values_of(j["point_data"]["height"]), (std::vector<double>{0, 0, 0, 0.5}));
  }
}

TEST_F(VtkTest, MergeAndTransformSurfaces) {
  SurfaceMesh a{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}};
  SurfaceMesh b{{{0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}, {{0, 1, 2}, {1, 3, 2}}};
  const MergedSurface m = merge_surfaces({a, b});
  ASSERT_EQ(m.mesh.vertices.size(), 7u);
  ASSERT_EQ(m.mesh.triangles.size(), 3u);
  EXPECT_EQ(m.mesh.triangles[2], (std::array<int, 3>{4, 6, 5}));
  EXPECT_EQ(m.part, (std::vector<int>{0, 1, 1}));
  Pose pose;
  pose.rotation = Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()));
  pose.translation = Vec3(0, 0, 2);
  const SurfaceMesh t = transform_surface(a, pose);
  EXPECT_NEAR((t.vertices[1] - Vec3(0, 1, 2)).norm(), 0, 1e-15);  // x -> y, lifted by 2
}

TEST_F(VtkTest, NanIsRejectedNamingFieldAndIndexAndNoFileIsLeft) {
  SphereData d;
  auto fields = d.fields();
  fields[0].values[3 * 2 + 1] = std::numeric_limits<double>::quiet_NaN();  // velocity[2].y
  const fs::path f = dir / "bad.vtu";
  try {
    write_spheres_vtu(f.string(), d.centers, d.radii, fields);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("velocity"), std::string::npos) << msg;
    EXPECT_NE(msg.find("index 2"), std::string::npos) << msg;
    EXPECT_NE(msg.find("component 1"), std::string::npos) << msg;
    EXPECT_NE(msg.find(f.string()), std::string::npos) << msg;
  }
  EXPECT_FALSE(fs::exists(f));
  // Nothing else (no temporary file) was left in the directory either.
  if (fs::exists(dir)) EXPECT_TRUE(fs::is_empty(dir));

  auto centers = d.centers;
  centers[4].z() = std::numeric_limits<double>::infinity();
  try {
    write_spheres_vtu(f.string(), centers, d.radii);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Points"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("index 4"), std::string::npos) << e.what();
  }
  auto radii = d.radii;
  radii[1] = std::nan("");
  EXPECT_THROW(write_spheres_vtu(f.string(), d.centers, radii), Error);
}

TEST_F(VtkTest, FailedRewriteKeepsThePreviousFile) {
  SphereData d;
  const fs::path f = dir / "keep.vtu";
  write_spheres_vtu(f.string(), d.centers, d.radii);
  const auto before = fs::file_size(f);
  auto fields = d.fields();
  fields[3].values[0] = 1e300;  // overflows Float32
  EXPECT_THROW(write_spheres_vtu(f.string(), d.centers, d.radii, fields), Error);
  EXPECT_EQ(fs::file_size(f), before);
  read_vtk(f);
}

TEST_F(VtkTest, BadInputsAreErrors) {
  SphereData d;
  const std::string f = (dir / "x.vtu").string();
  EXPECT_THROW(write_spheres_vtu(f, d.centers, {0.1}), Error);                         // sizes
  EXPECT_THROW(write_spheres_vtu(f, d.centers, d.radii, {DataArray::scalars("a", {1, 2})}), Error);
  EXPECT_THROW(write_spheres_vtu(f, d.centers, d.radii, {DataArray::scalars("radius", d.radii)}), Error);
  EXPECT_THROW(write_spheres_vtu(f, d.centers, d.radii,
                                 {DataArray::scalars("m", {0, 1.5, 2, 3, 4}, VtkType::Int32)}), Error);
  auto neg = d.radii;
  neg[0] = -1;
  EXPECT_THROW(write_spheres_vtu(f, d.centers, neg), Error);
  SurfaceMesh m{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 3}}};
  EXPECT_THROW(write_surface_vtu(f, m), Error);
}

TEST_F(VtkTest, UnwritablePathIsErrorNamingIt) {
  fs::create_directories(dir);
  const fs::path blocker = dir / "a_file";
  std::ofstream(blocker) << "x";
  const std::string bad = (blocker / "sub" / "s.vtu").string();
  try {
    write_spheres_vtu(bad, {{0, 0, 0}}, {1});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

TEST_F(VtkTest, DiskFullIsAnError) {
  // /dev/full fails every write with ENOSPC, like a full disk.
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  CheckedFile f("/dev/full", "/dev/full");
  std::string big(1 << 20, 'x');
  try {
    f.write(big);
    f.flush();
    f.close();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No space"), std::string::npos) << e.what();
  }
}

TEST_F(VtkTest, PvdIsValidAfterEveryAddWithRelativeNames) {
  const fs::path out = dir / "run";
  PvdCollection pvd((out / "particles.pvd").string());
  const double times[] = {0, 0.1, 1.0 / 3};
  for (int k = 0; k < 3; ++k) {
    const fs::path f = out / "frames" / ("spheres_" + std::to_string(k) + ".vtu");
    write_spheres_vtu(f.string(), {{0, 0, double(k)}}, {0.01});
    pvd.add(times[k], f.string(), 0, "", "spheres");
    const fs::path w = out / ("walls_" + std::to_string(k) + ".vtu");
    write_surface_vtu(w.string(), SurfaceMesh{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}});
    pvd.add(times[k], w.string(), 1, "", "walls");
    const auto j = read_vtk(out / "particles.pvd");
    ASSERT_EQ(j["datasets"].size(), 2u * (k + 1));
    const auto& last = j["datasets"][2 * k];
    EXPECT_EQ(last["timestep"].get<double>(), times[k]);  // exact
    EXPECT_EQ(last["file"], "frames/spheres_" + std::to_string(k) + ".vtu");
    EXPECT_EQ(last["part"], 0);
    EXPECT_EQ(last["name"], "spheres");
    EXPECT_EQ(j["datasets"][2 * k + 1]["part"], 1);
    // The files just added exist relative to the .pvd and are themselves valid.
    read_vtk(out / j["datasets"][2 * k]["file"].get<std::string>());
    read_vtk(out / j["datasets"][2 * k + 1]["file"].get<std::string>());
  }
  EXPECT_EQ(pvd.entries().size(), 6u);
}

TEST_F(VtkTest, PvdRejectsBadEntries) {
  PvdCollection pvd((dir / "p.pvd").string());
  EXPECT_THROW(pvd.add(0, (dir / "missing.vtu").string()), Error);
  write_spheres_vtu((dir / "a.vtu").string(), {}, {});
  EXPECT_THROW(pvd.add(std::nan(""), (dir / "a.vtu").string()), Error);
  EXPECT_TRUE(pvd.entries().empty());
  // A relative dataset path is taken relative to the current directory, like any path.
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  pvd.add(1, "a.vtu");
  fs::current_path(cwd);
  EXPECT_EQ(pvd.entries().at(0).file, "a.vtu");
}

TEST_F(VtkTest, XmlEscapingOfNames) {
  EXPECT_EQ(xml_escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
  const fs::path f = dir / "esc.vtu";
  write_spheres_vtu(f.string(), {{0, 0, 0}}, {1}, {DataArray::scalars("F<n> & \"x\"", {2})});
  const auto j = read_vtk(f);
  EXPECT_EQ(values_of(j["point_data"]["F<n> & \"x\""]), std::vector<double>{2});
}

TEST_F(VtkTest, StructureCheckerCatchesABrokenFile) {
  // The reader is the judge of validity in these tests, so it must reject a damaged file.
  const fs::path f = dir / "broken.vtu";
  write_spheres_vtu(f.string(), {{0, 0, 0}, {1, 1, 1}}, {1, 2});
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto pos = text.find("NumberOfPoints=\"2\"");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 18, "NumberOfPoints=\"3\"");
  std::ofstream(f) << text;
  const ShellResult c = shell(python3() + " '" + kReader + "' '" + f.string() + "'");
  EXPECT_NE(c.status, 0) << c.output;
}

// Reading with VTK's own XML reader (the one ParaView uses), when the Debian package
// python3-vtk9 is installed.
TEST_F(VtkTest, VtkLibraryReadsTheFiles) {
  std::string python;
  for (const char* candidate : {"/usr/bin/python3", "python3"})
    if (shell(std::string(candidate) + " -c 'import vtkmodules.vtkIOXML'").status == 0) {
      python = candidate;
      break;
    }
  if (python.empty()) GTEST_SKIP() << "python3-vtk9 not installed";
  SphereData d;
  const fs::path a = dir / "a.vtu", b = dir / "b.vtu", w = dir / "w.vtu", l = dir / "l.vtu";
  write_spheres_vtu(a.string(), d.centers, d.radii, d.fields(), {VtkEncoding::Base64Inline, {}});
  write_spheres_vtu(b.string(), d.centers, d.radii, d.fields(), {VtkEncoding::RawAppended, {}});
  write_surface_vtu(w.string(), SurfaceMesh{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}},
                    {DataArray::scalars("c", {4})});
  write_lines_vtu(l.string(), {{0, 0, 0}, {0, 0, 0.01}, {0.1, 0.2, 0.3}}, {{0, 1}, {1, 2}},
                  {DataArray::scalars("normal_force", {2.5, 0.125})});
  const fs::path script = dir / "vtk_check.py";
  std::ofstream(script) << R"PY(
import sys, json
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
out = {}
for path in sys.argv[1:]:
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    if r.GetErrorCode() != 0:
        raise SystemExit(f"{path}: error code {r.GetErrorCode()}")
    g = r.GetOutput()
    pd = g.GetPointData()
    arrays = {}
    for k in range(pd.GetNumberOfArrays()):
        a = pd.GetArray(k)
        arrays[a.GetName()] = [a.GetComponent(i, c) for i in range(a.GetNumberOfTuples())
                                for c in range(a.GetNumberOfComponents())]
    cd = g.GetCellData()
    for k in range(cd.GetNumberOfArrays()):
        a = cd.GetArray(k)
        arrays["cell:" + a.GetName()] = [a.GetComponent(i, 0) for i in range(a.GetNumberOfTuples())]
    out[path] = {"points": [g.GetPoint(i) for i in range(g.GetNumberOfPoints())],
                 "cell_types": [g.GetCellType(i) for i in range(g.GetNumberOfCells())],
                 "arrays": arrays}
json.dump(out, sys.stdout)
)PY";
  const ShellResult c = shell(python + " '" + script.string() + "' '" + a.string() + "' '" +
                        b.string() + "' '" + w.string() + "' '" + l.string() + "' 2>/dev/null");
  ASSERT_EQ(c.status, 0) << c.output;
  const auto j = nlohmann::json::parse(c.output);
  for (const fs::path& f : {a, b}) {
    const auto& r = j[f.string()];
    ASSERT_EQ(r["points"].size(), d.centers.size());
    for (std::size_t i = 0; i < d.centers.size(); ++i) {
      for (int k = 0; k < 3; ++k) EXPECT_EQ(r["points"][i][k].get<double>(), d.centers[i][k]);
      EXPECT_EQ(r["cell_types"][i], 1);
      EXPECT_EQ(r["arrays"]["radius"][i].get<double>(), d.radii[i]);
      EXPECT_EQ(r["arrays"]["id"][i].get<double>(), static_cast<double>(d.ids[i]));
      EXPECT_EQ(r["arrays"]["velocity"][3 * i + 2].get<double>(), d.velocity[i].z());
    }
  }
  EXPECT_EQ(j[w.string()]["cell_types"][0], 5);
  EXPECT_EQ(j[w.string()]["arrays"]["cell:c"][0], 4);
  // The contact network's lines (VTK_LINE, type 3) with their cell data.
  EXPECT_EQ(j[l.string()]["cell_types"], nlohmann::json::array({3, 3}));
  EXPECT_EQ(j[l.string()]["points"][2][2].get<double>(), 0.3);
  EXPECT_EQ(j[l.string()]["arrays"]["cell:normal_force"][1].get<double>(), 0.125);
}

TEST_F(VtkTest, EllipsoidsCarryAxesAndShapeTensor) {
  const std::vector<Vec3> centers{{0, 0, 0}, {0.1, 0.2, 0.3}};
  const std::vector<Quat> q{Quat::Identity(),
                            Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()))};
  const std::vector<Vec3> axes{{0.004, 0.003, 0.002}, {0.0045, 0.0035, 0.0025}};
  const fs::path f = dir / "ell.vtu";
  write_ellipsoids_vtu(f.string(), centers, q, axes, {DataArray::integers("id", std::vector<int>{5, 6})});
  const auto j = read_vtk(f);
  const auto& pd = j["point_data"];
  EXPECT_EQ(values_of(pd["radius"]), (std::vector<double>{0.004, 0.0045}));
  EXPECT_EQ(values_of(pd["semi_axes"])[4], 0.0035);
  ASSERT_EQ(pd["shape"]["components"], 9);
  const auto t = values_of(pd["shape"]);
  for (std::size_t i = 0; i < 2; ++i) {
    Mat3 T;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) T(r, c) = t[9 * i + 3 * r + c];
    const Mat3 R = q[i].toRotationMatrix();
    for (int k = 0; k < 3; ++k)  // principal axis k (world) is an eigenvector, eigenvalue a_k
      EXPECT_NEAR((T * R.col(k) - axes[i][k] * R.col(k)).norm(), 0, 1e-15);
    EXPECT_EQ(T(0, 1), T(1, 0));
  }
  EXPECT_EQ(pd["id"]["values"][1], 6);
  EXPECT_THROW(write_ellipsoids_vtu(f.string(), centers, q, {{0.1, 0, 0.1}, axes[1]}), Error);
  EXPECT_THROW(write_ellipsoids_vtu(f.string(), centers, {q[0], Quat(2, 0, 0, 0)}, axes), Error);
}

// The ParaView recipes in docs/output.md, run with VTK's own glyph filters: Glyph with a
// default sphere, scaled by "radius" with factor 2, gives the true radius; Tensor Glyph with
// a default sphere, eigenvalues extracted, factor 2, gives the true ellipsoid.
TEST_F(VtkTest, DocumentedGlyphSettingsReproduceTheParticles) {
  const std::string py = "/usr/bin/python3";
  if (shell(py + " -c 'import vtkmodules.vtkFiltersCore'").status != 0)
    GTEST_SKIP() << "python3-vtk9 not installed";
  const fs::path s = dir / "s.vtu", e = dir / "e.vtu";
  write_spheres_vtu(s.string(), {{0, 0, 0}, {1, 2, 3}}, {0.25, 0.5});
  const Quat q(Eigen::AngleAxisd(0.9, Vec3(0.3, -1, 0.5).normalized()));
  const Vec3 c(0.5, -0.25, 2), a(0.3, 0.2, 0.1);
  write_ellipsoids_vtu(e.string(), {c}, {q}, {a});
  const fs::path script = dir / "glyph_check.py";
  std::ofstream(script) << R"PY(
import sys, json
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkFiltersCore import vtkGlyph3D, vtkTensorGlyph
def read(p):
    r = vtkXMLUnstructuredGridReader(); r.SetFileName(p); r.Update(); return r
r = read(sys.argv[1])
g = vtkGlyph3D()
sphere = vtkSphereSource()  # default radius 0.5; kept alive while the pipeline runs
g.SetInputConnection(r.GetOutputPort()); g.SetSourceConnection(sphere.GetOutputPort())
g.SetInputArrayToProcess(0, 0, 0, 0, "radius")
g.SetScaleModeToScaleByScalar(); g.SetScaleFactor(2); g.OrientOff(); g.Update()
o = g.GetOutput()
pts = [o.GetPoint(i) for i in range(o.GetNumberOfPoints())]
r2 = read(sys.argv[2])
t = vtkTensorGlyph()
t.SetInputConnection(r2.GetOutputPort()); t.SetSourceConnection(sphere.GetOutputPort())
t.ExtractEigenvaluesOn(); t.SetScaleFactor(2); t.ColorGlyphsOff(); t.Update()
o2 = t.GetOutput()
json.dump({"spheres": pts, "ellipsoid": [o2.GetPoint(i) for i in range(o2.GetNumberOfPoints())]}, sys.stdout)
)PY";
  const ShellResult cmd = shell(py + " '" + script.string() + "' '" + s.string() + "' '" + e.string() + "' 2>/dev/null");
  ASSERT_EQ(cmd.status, 0) << cmd.output;
  const auto j = nlohmann::json::parse(cmd.output);
  // Every glyph vertex lies on its sphere: |p - c| = r.
  const auto& pts = j["spheres"];
  ASSERT_GT(pts.size(), 20u);
  const std::size_t half = pts.size() / 2;  // the glyphs come in input order
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec3 p(pts[i][0], pts[i][1], pts[i][2]);
    const bool first = i < half;
    EXPECT_NEAR((p - (first ? Vec3(0, 0, 0) : Vec3(1, 2, 3))).norm(), first ? 0.25 : 0.5, 1e-5) << i;  // glyph points are Float32
  }
  // Every vertex of the tensor glyph lies on the ellipsoid: |diag(1/a) R^T (p - c)| = 1.
  const auto& ep = j["ellipsoid"];
  ASSERT_GT(ep.size(), 20u);
  const Mat3 R = q.toRotationMatrix();
  double lo = 1e9, hi = 0;
  for (const auto& v : ep) {
    const Vec3 p(v[0], v[1], v[2]);
    const double k = (R.transpose() * (p - c)).cwiseQuotient(a).norm();
    lo = std::min(lo, k), hi = std::max(hi, k);
  }
  EXPECT_NEAR(lo, 1, 1e-5);
  EXPECT_NEAR(hi, 1, 1e-5);
}

TEST_F(VtkTest, SeriesNumbersFramesAndKeepsThePvdCurrent) {
  VtuSeries particles(dir.string(), "particles", {VtkEncoding::RawAppended, {}});
  VtuSeries walls(dir.string(), "walls");
  for (int k = 0; k < 3; ++k) {
    particles.add_spheres(0.01 * k, {{0, 0, 0.1 * k}}, {0.003},
                          {DataArray::vectors("velocity", {{0, 0, -0.5 * k}})});
    walls.add_surface(0.01 * k, SurfaceMesh{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}});
  }
  particles.add_ellipsoids(0.03, {{0, 0, 0}}, {Quat::Identity()}, {{0.004, 0.003, 0.002}});
  EXPECT_EQ(particles.frames(), 4u);
  const auto j = read_vtk(dir / "particles.pvd");
  ASSERT_EQ(j["datasets"].size(), 4u);
  EXPECT_EQ(j["datasets"][2]["file"], "particles/particles_000002.vtu");
  EXPECT_EQ(j["datasets"][2]["timestep"].get<double>(), 0.02);
  const auto f = read_vtk(dir / "particles" / "particles_000002.vtu");
  EXPECT_EQ(f["encoding"], "appended");
  EXPECT_EQ(values_of(f["field_data"]["TimeValue"]), std::vector<double>{0.02});
  EXPECT_EQ(f["points"][2].get<double>(), 0.1 * 2);
  EXPECT_EQ(read_vtk(dir / "walls.pvd")["datasets"].size(), 3u);
  // A failed frame adds nothing to the series.
  EXPECT_THROW(particles.add_spheres(0.04, {{0, 0, 0}}, {std::nan("")}), Error);
  EXPECT_EQ(particles.frames(), 4u);
  EXPECT_EQ(read_vtk(dir / "particles.pvd")["datasets"].size(), 4u);
  EXPECT_THROW(VtuSeries(dir.string(), "a/b"), Error);
}

// The stdlib reader is the judge of the other tests, so it must read what VTK's own writer
// produces (uncompressed, binary inline and raw appended, 64-bit headers).
TEST_F(VtkTest, IndependentReaderReadsFilesWrittenByVtk) {
  const std::string py = "/usr/bin/python3";
  if (shell(py + " -c 'import vtkmodules.vtkIOXML'").status != 0)
    GTEST_SKIP() << "python3-vtk9 not installed";
  SphereData d;
  const fs::path src = dir / "src.vtu";
  write_spheres_vtu(src.string(), d.centers, d.radii, d.fields());
  const fs::path script = dir / "rewrite.py";
  std::ofstream(script) << R"PY(
import sys
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader, vtkXMLUnstructuredGridWriter
r = vtkXMLUnstructuredGridReader(); r.SetFileName(sys.argv[1]); r.Update()
for mode, name in ((1, sys.argv[2]), (2, sys.argv[3])):
    w = vtkXMLUnstructuredGridWriter(); w.SetInputData(r.GetOutput()); w.SetFileName(name)
    w.SetDataMode(mode); w.SetHeaderTypeToUInt64(); w.SetCompressorTypeToNone()
    w.EncodeAppendedDataOff()
    if w.Write() != 1: raise SystemExit("write failed")
)PY";
  const fs::path b = dir / "vtk_binary.vtu", a = dir / "vtk_appended.vtu";
  const ShellResult c = shell(py + " '" + script.string() + "' '" + src.string() + "' '" + b.string() +
                        "' '" + a.string() + "' 2>/dev/null");
  ASSERT_EQ(c.status, 0) << c.output;
  for (const fs::path& f : {b, a}) {
    const auto j = read_vtk(f);
    ASSERT_EQ(j["number_of_points"], d.centers.size()) << f;
    const auto pts = j["points"].get<std::vector<double>>();
    for (std::size_t i = 0; i < d.centers.size(); ++i) EXPECT_EQ(pts[3 * i + 1], d.centers[i].y());
    EXPECT_EQ(values_of(j["point_data"]["radius"]), d.radii);
    EXPECT_EQ(j["point_data"]["id"]["values"].get<std::vector<std::int64_t>>(), d.ids);
  }
}
