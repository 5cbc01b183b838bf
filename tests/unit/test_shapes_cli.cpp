// `soydem model`: JSON output, units, errors, CSV and PNG files.
#include "soydem/shapes.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <array>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sys/wait.h>

using namespace soydem;

namespace {

struct CliRun {
  int status;
  std::string out;  // stdout and stderr
};

CliRun run(const std::string& args, bool merge_stderr = false) {
  const std::string cmd = std::string(SOYDEM_BINARY) + " " + args + (merge_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return {-1, ""};
  std::string out;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int st = pclose(pipe);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

}  // namespace

TEST(ShapesCli, ModelJsonForAVariety) {
  const CliRun r = run("model --variety J-17 --model yan-13 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);  // exactly one JSON object
  ASSERT_TRUE(j.is_object());
  for (const char* key : {"model", "variety", "L_m", "W_m", "T_m", "sphericity", "spheres",
                          "volume_m3", "ellipsoid_volume_m3", "volume_ratio", "mass_kg",
                          "principal_moments_kgm2", "reconstruction"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["model"], "yan-13");
  EXPECT_EQ(j["variety"], "J-17");
  EXPECT_DOUBLE_EQ(j["L_m"].get<double>(), 7.6e-3);
  EXPECT_EQ(j["spheres"].size(), 13u);
  EXPECT_DOUBLE_EQ(j["spheres"][0]["r"].get<double>(), 5.57e-3 / 2);
  EXPECT_FALSE(j["reconstruction"].get<bool>());
  const double v = j["volume_m3"], ve = j["ellipsoid_volume_m3"];
  EXPECT_NEAR(ve, ellipsoid_volume(Vec3(3.8e-3, 3.4e-3, 2.785e-3)), 1e-18);
  EXPECT_NEAR(j["volume_ratio"].get<double>(), v / ve, 1e-12);
  EXPECT_NEAR(j["mass_kg"].get<double>(), 1213 * v, 1e-12);
  EXPECT_NEAR(j["sphericity"].get<double>(), sphericity({7.6e-3, 6.8e-3, 5.57e-3}), 1e-12);
  EXPECT_EQ(j["principal_moments_kgm2"].size(), 3u);
}

TEST(ShapesCli, SizesWithUnitsAndMassConvention) {
  const CliRun r = run("model --L 7.6mm --W 0.0068m --T 5.57mm --model lv-9 --density 1213 "
                    "--mass-convention ellipsoid --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_DOUBLE_EQ(j["W_m"].get<double>(), 6.8e-3);
  EXPECT_TRUE(j["reconstruction"].get<bool>());
  EXPECT_NEAR(j["mass_kg"].get<double>(), 1213 * j["ellipsoid_volume_m3"].get<double>(), 1e-12);
  EXPECT_EQ(j["mass_convention"], "ellipsoid");
}

TEST(ShapesCli, UserErrorsExitWithStatus2) {
  CliRun r = run("model --L 7.6 --W 6.8mm --T 5.57mm", true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--L"), std::string::npos) << r.out;
  r = run("model --variety J-17 --model yan-7", true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("yan-13"), std::string::npos) << r.out;
  r = run("model --variety Q-1", true);
  EXPECT_EQ(r.status, 2);
  r = run("model", true);
  EXPECT_EQ(r.status, 2);
  r = run("model --variety J-17 --mass-convention seed", true);
  EXPECT_EQ(r.status, 2);
}

// Absurd dimensions are refused naming the option and the range (1e-200 m used to fail in the
// mass properties with a message naming no option; 1e30 m printed balls "poking out" by 10^31 mm).
TEST(ShapesCli, SeedDimensionsOutsideTheRangeNameTheOption) {
  for (const char* bad : {"--L 1e-200m --W 1e-200m --T 1e-200m", "--L 1e-200m --W 6mm --T 5mm",
                          "--L 1e30m --W 1e30m --T 1e30m", "--L 7mm --W 0mm --T 5mm", "--L 7mm --W 6mm --T -5mm"}) {
    const CliRun r = run(std::string("model ") + bad, true);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.out;
    const std::string opt = std::string(bad).find("--W 0") != std::string::npos      ? "--W"
                            : std::string(bad).find("--T -5") != std::string::npos ? "--T"
                                                                                  : "--L";
    EXPECT_NE(r.out.find("error: " + opt + ":"), std::string::npos) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("0.01 mm to 1000 mm"), std::string::npos) << bad << ": " << r.out;
  }
  // The ends of the range are models.
  EXPECT_EQ(run("model --L 0.01mm --W 0.01mm --T 0.01mm --json").status, 0);
  EXPECT_EQ(run("model --L 1m --W 1m --T 1m --json").status, 0);
}

TEST(ShapesCli, CsvPngAndUserTable) {
  const std::string dir = ::testing::TempDir();
  const std::string csv = dir + "/soydem_cli_xu13.csv", png = dir + "/soydem_cli_xu13.png";
  CliRun r = run("model --variety S-42 --model Xu-13B --csv " + csv + " --png " + png);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("ASSUMED RECONSTRUCTION"), std::string::npos);
  const auto back = read_sphere_table(csv, 1e-3);
  const auto model = build_model("xu-13", find_variety("S-42").size);
  ASSERT_EQ(back.size(), model.spheres.size());
  EXPECT_NEAR(back[4].center.y(), model.spheres[4].center.y(), 1e-9);
  const cv::Mat img = cv::imread(png);
  ASSERT_FALSE(img.empty());
  EXPECT_GT(img.cols, 400);
  // the table read back through --spheres-csv gives the same volume
  r = run("model --spheres-csv " + csv + " --unit mm --variety S-42 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto user = nlohmann::json::parse(r.out);
  const auto direct = nlohmann::json::parse(run("model --variety S-42 --model xu-13 --json").out);
  EXPECT_EQ(user["model"], "user");
  EXPECT_EQ(user["label"], "User (soydem_cli_xu13.csv)");  // it was "User", whatever the table
  EXPECT_NEAR(user["volume_m3"].get<double>() / direct["volume_m3"].get<double>(), 1, 1e-6);
  // a unit is required for the table
  EXPECT_EQ(run("model --spheres-csv " + csv).status, 2);
  std::remove(csv.c_str());
  std::remove(png.c_str());
}

// --vtk names the ParaView filter that draws the file: the Glyph of 'radius' for sub-spheres,
// the Tensor Glyph of 'shape' for the ellipsoid (a sphere glyph of its 'radius', the largest
// semi-axis, drew the bounding sphere; the message used to say so for both).
TEST(ShapesCli, VtkNamesTheGlyphThatDrawsTheModel) {
  const std::string dir = ::testing::TempDir();
  const std::string spheres = dir + "/soydem_cli_yan13.vtu", ell = dir + "/soydem_cli_ellipsoid.vtu";
  CliRun r = run("model --variety J-17 --model yan-13 --vtk " + spheres);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("Glyph filter, sphere, scale by 'radius', factor 2"), std::string::npos) << r.out;
  r = run("model --variety J-17 --model ellipsoid --vtk " + ell);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("Tensor Glyph filter, tensors 'shape'"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("scale by 'radius'"), std::string::npos) << r.out;
  std::ifstream f(ell);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Name=\"shape\""), std::string::npos);
  std::remove(spheres.c_str());
  std::remove(ell.c_str());
}

TEST(ShapesCli, AllModelsSideBySide) {
  const std::string png = ::testing::TempDir() + "/soydem_cli_all.png";
  CliRun r = run("model --variety Z-39 --all --json --png " + png);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["models"].size(), model_names().size());
  for (std::size_t i = 0; i < model_names().size(); ++i)
    EXPECT_EQ(j["models"][i]["model"], model_names()[i]);
  EXPECT_FALSE(cv::imread(png).empty());
  r = run("model --variety Z-39 --all");
  ASSERT_EQ(r.status, 0);
  for (const char* label : {"Yan-13B", "Lv-5B*", "Xu-9B*", "Ellipsoid", "4B*"})
    EXPECT_NE(r.out.find(label), std::string::npos) << label;
  std::remove(png.c_str());
}
