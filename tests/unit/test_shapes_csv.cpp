// User sub-sphere tables: parsing, units, errors that name the file and line, round trip.
#include "soydem/shapes.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

using namespace soydem;

namespace {

std::vector<SubSphere> parse(const std::string& text, double unit = 1e-3) {
  std::istringstream in(text);
  return parse_sphere_table(in, "seed.csv", unit);
}

// The Error message of parsing `text`, or "" when it parses.
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ShapesCsv, ParsesHeaderCommentsAndUnits) {
  const auto s = parse("# my seed\nx,y,z,r\n0,0,0,2.5  # centre\n\n 1.5 , 0 , 0 , 2\n");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s[0].radius, 2.5e-3);
  EXPECT_DOUBLE_EQ(s[1].center.x(), 1.5e-3);
  const auto m = parse("0,0,0,0.0025\n0.0015,0,0,0.002\n", length_unit_factor("m", "test"));
  EXPECT_DOUBLE_EQ(m[1].radius, 2e-3);
  const auto cm = parse("0,0,0,0.25\n0.15,0,0,0.2\n", length_unit_factor("cm", "test"));
  EXPECT_DOUBLE_EQ(cm[1].radius, 2e-3);
  EXPECT_DOUBLE_EQ(cm[1].center.x(), 1.5e-3);
  const auto no_header = parse("0,0,0,1\n");
  EXPECT_EQ(no_header.size(), 1u);
}

TEST(ShapesCsv, ErrorsNameFileAndLine) {
  auto has = [](const std::string& msg, const std::string& part) {
    return msg.find(part) != std::string::npos;
  };
  std::string e = error_of("x,y,z,r\n0,0,0,1\n1,0,0,-1\n");
  EXPECT_TRUE(has(e, "seed.csv line 3") && has(e, "radius")) << e;
  e = error_of("0,0,0,0\n");
  EXPECT_TRUE(has(e, "seed.csv line 1") && has(e, "radius")) << e;
  e = error_of("# nothing\n\n");
  EXPECT_TRUE(has(e, "seed.csv") && has(e, "no spheres")) << e;
  e = error_of("");
  EXPECT_TRUE(has(e, "no spheres")) << e;
  e = error_of("x,y,z,r\n");
  EXPECT_TRUE(has(e, "no spheres")) << e;
  e = error_of("0,0,0,1\n0.5,abc,0,1\n");
  EXPECT_TRUE(has(e, "seed.csv line 2") && has(e, "abc") && has(e, "column y")) << e;
  e = error_of("0,0,0,1\n0.5,0,0\n");
  EXPECT_TRUE(has(e, "seed.csv line 2") && has(e, "4 columns")) << e;
  e = error_of("0,0,0,1,7\n");
  EXPECT_TRUE(has(e, "seed.csv line 1") && has(e, "found 5")) << e;
  e = error_of("0,0,0,1\n0,0,0,nan\n");
  EXPECT_TRUE(has(e, "line 2")) << e;
  // A first row of values that are not finite is no header: it was skipped as one, silently.
  e = error_of("nan,nan,nan,nan\n0,0,0,1\n");
  EXPECT_TRUE(has(e, "seed.csv line 1") && has(e, "column x ('nan') is not a finite number")) << e;
  e = error_of("1e999,0,0,1e999\n0,0,0,1\n");
  EXPECT_TRUE(has(e, "seed.csv line 1") && has(e, "'1e999'")) << e;
  e = error_of("inf,-inf,x,r\n0,0,0,1\n");
  EXPECT_TRUE(has(e, "seed.csv line 1") && has(e, "'inf'")) << e;
  EXPECT_EQ(parse("x,y,z,r_mm\n0,0,0,1\n").size(), 1u);  // a header of names still is one
  // A field of 100 000 characters is quoted by its start and length, not whole.
  e = error_of("0,0,0," + std::string(100000, '7') + "e\n");
  EXPECT_TRUE(has(e, "column r ('" + std::string(60, '7') + "... (100001 characters)')")) << e.substr(0, 300);
  // disconnected: the third sphere touches nothing
  e = error_of("x,y,z,r\n0,0,0,1\n1.5,0,0,1\n# gap\n10,0,0,1\n");
  EXPECT_TRUE(has(e, "seed.csv line 5") && has(e, "connected")) << e;
  // exactly touching is not overlapping
  e = error_of("0,0,0,1\n2,0,0,1\n");
  EXPECT_TRUE(has(e, "line 2") && has(e, "overlap")) << e;
  // connected through a chain, in any order
  EXPECT_EQ(error_of("0,0,0,1\n3,0,0,1\n1.5,0,0,1\n"), "");
}

TEST(ShapesCsv, MissingFileIsAnError) {
  try {
    read_sphere_table("/nonexistent/seed.csv", 1e-3);
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("sphere table '/nonexistent/seed.csv': cannot open it: No such file or directory"),
              std::string::npos)
        << m;
  }
}

TEST(ShapesCsv, RoundTripInMillimetres) {
  const auto model = build_model("yan-13", find_variety("S-42").size);
  const std::string path = ::testing::TempDir() + "/soydem_yan13.csv";
  write_sphere_table_mm(model.spheres, path);
  const auto back = read_sphere_table(path, 1e-3);
  ASSERT_EQ(back.size(), model.spheres.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_NEAR(back[i].radius, model.spheres[i].radius, 1e-9);
    EXPECT_LT((back[i].center - model.spheres[i].center).norm(), 1e-9);
  }
  const auto user = model_from_sphere_table(back, path);
  EXPECT_EQ(user.name, "user");
  EXPECT_NEAR(user.L, model.L, 2e-9);
  EXPECT_NEAR(user.T, model.T, 2e-9);
  EXPECT_FALSE(user.reconstruction);
  std::remove(path.c_str());
}

TEST(ShapesCsv, LengthsNeedUnits) {
  EXPECT_DOUBLE_EQ(parse_length_with_unit("7.6mm", "--L"), 7.6e-3);
  EXPECT_DOUBLE_EQ(parse_length_with_unit("0.0076m", "--L"), 0.0076);
  EXPECT_DOUBLE_EQ(parse_length_with_unit(" 7.6 mm", "--L"), 7.6e-3);
  EXPECT_DOUBLE_EQ(parse_length_with_unit("0.76cm", "--L"), 7.6e-3);
  for (const char* bad : {"7.6", "7.6in", "mm", "abcmm", ""}) {
    try {
      parse_length_with_unit(bad, "--L");
      FAIL() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--L"), std::string::npos);
    }
  }
  // Every reader of a unit takes the same three (configs, STL meshes, sphere tables, options).
  try {
    length_unit_factor("inch", "--unit");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "--unit: unknown length unit 'inch' (use m, cm or mm)");
  }
}
