// User errors of the piling-angle measurement: each throws soydem::Error naming the cause.
#include "soydem/angle.hpp"
#include "unit/angle_test_images.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <unistd.h>

using soydem::AngleOptions;
using soydem::measure_piling_angle;
using soydem::test::make_valley;
using soydem::test::ValleySpec;

namespace {

// Expects f() to throw soydem::Error whose message contains every one of `parts`.
void expect_error(const std::function<void()>& f, std::initializer_list<const char*> parts) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const soydem::Error& e) {
    const std::string msg = e.what();
    for (const char* p : parts) EXPECT_NE(msg.find(p), std::string::npos) << msg;
  }
}

const cv::Mat& valley() {
  static const cv::Mat img = make_valley(ValleySpec{});
  return img;
}

TEST(AngleErrors, EmptyImage) {
  expect_error([] { measure_piling_angle(cv::Mat(), AngleOptions{}, "shot.png"); },
               {"shot.png", "empty"});
}

TEST(AngleErrors, CropOutsideTheImage) {
  for (cv::Rect crop : {cv::Rect(800, 0, 100, 100), cv::Rect(-1, 0, 10, 10),
                        cv::Rect(0, 0, 0, 10), cv::Rect(0, 750, 10, 51)}) {
    AngleOptions o;
    o.crop = crop;
    expect_error([&] { measure_piling_angle(valley(), o, "shot.png"); },
                 {"shot.png", "--crop", "880x800"});
  }
}

// An analysed region above 10^8 pixels is refused at once, naming the size and --crop (a
// 20000 x 20000 image ran for minutes: the automatic clean-up apertures grow with the side); a
// crop within the limit is analysed.
TEST(AngleErrors, HugeImagesAreRefusedUnlessCropped) {
  const cv::Mat huge(10001, 10000, CV_8UC1, cv::Scalar(0));
  AngleOptions o;
  o.median_px = o.morph_px = 1;  // so that a missing check fails fast (on "no material")
  expect_error([&] { measure_piling_angle(huge, o, "huge.png"); },
               {"huge.png", "10000 x 10001", "10^8", "--crop"});
  o.crop = cv::Rect(0, 9001, 10000, 1000);
  expect_error([&] { measure_piling_angle(huge, o, "huge.png"); }, {"huge.png", "no material"});
}

TEST(AngleErrors, NoMaterial) {
  const cv::Mat black(400, 400, CV_8UC1, cv::Scalar(0));
  expect_error([&] { measure_piling_angle(black, AngleOptions{}, "dark.png"); },
               {"dark.png", "no material"});
}

TEST(AngleErrors, MaterialFillingTheTopMeansWrongPolarity) {
  const cv::Mat white(400, 400, CV_8UC1, cv::Scalar(255));
  expect_error([&] { measure_piling_angle(white, AngleOptions{}, "white.png"); },
               {"white.png", "top edge", "--invert"});
}

TEST(AngleErrors, SideWithTooFewOutlinePoints) {
  ValleySpec s;
  cv::Mat one_heap = make_valley(s);
  one_heap.colRange(440, 880).setTo(0);  // only the left heap is there
  expect_error([&] { measure_piling_angle(one_heap, AngleOptions{}, "half.png"); },
               {"half.png", "right slope", "outline point"});
  cv::Mat flat(400, 600, CV_8UC1, cv::Scalar(0));
  flat.rowRange(300, 400).setTo(255);  // a level layer has no slope at all
  expect_error([&] { measure_piling_angle(flat, AngleOptions{}, "flat.png"); },
               {"flat.png", "left slope"});
  AngleOptions o;
  o.min_points = 100000;
  expect_error([&] { measure_piling_angle(valley(), o, "big.png"); }, {"at least 100000"});
  // Without soydem angle's options (the piling rig) the message suggests none of them.
  AngleOptions rig;
  rig.option_hints = false;
  try {
    measure_piling_angle(one_heap, rig, "view");
    ADD_FAILURE() << "no error thrown";
  } catch (const soydem::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("no right slope"), std::string::npos) << msg;
    EXPECT_EQ(msg.find("--"), std::string::npos) << msg;
  }
}

TEST(AngleErrors, InvalidOptions) {
  auto with = [](auto set) {
    AngleOptions o;
    set(o);
    return o;
  };
  const std::vector<std::pair<AngleOptions, const char*>> cases = {
      {with([](AngleOptions& o) { o.threshold = 300; }), "--threshold"},
      {with([](AngleOptions& o) { o.threshold = -1; }), "--threshold"},
      {with([](AngleOptions& o) { o.exclude_wall_fraction = 0.6; }), "--exclude"},
      {with([](AngleOptions& o) { o.exclude_slot_fraction = -0.1; }), "--exclude"},
      {with([](AngleOptions& o) { o.pixel_aspect = 0; }), "pixel_aspect"},
      {with([](AngleOptions& o) { o.median_px = 4; }), "median_px"},
      {with([](AngleOptions& o) { o.morph_px = -2; }), "morph_px"},
      {with([](AngleOptions& o) { o.min_points = 1; }), "min_points"},
      {with([](AngleOptions& o) { o.min_component_fraction = 0; }), "min_component_fraction"}};
  for (const auto& [o, name] : cases)
    expect_error([&] { measure_piling_angle(valley(), o, "opt.png"); }, {"opt.png", name});
}

TEST(AngleErrors, UnsupportedChannelCount) {
  cv::Mat two(100, 100, CV_8UC2, cv::Scalar(0, 0));
  expect_error([&] { measure_piling_angle(two, AngleOptions{}, "two.png"); },
               {"two.png", "2 channels"});
}

class AngleFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("soydem_angle_errors_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(AngleFiles, MissingUnreadableAndDirectory) {
  const std::string missing = (dir_ / "nope.png").string();
  expect_error([&] { soydem::read_angle_image(missing); }, {"nope.png", "does not exist"});
  const std::string text = (dir_ / "notes.png").string();
  std::ofstream(text) << "not an image";
  expect_error([&] { soydem::read_angle_image(text); }, {"notes.png", "cannot read"});
  expect_error([&] { soydem::read_angle_image(dir_.string()); }, {"directory"});
}

// A PNG whose header says 100000 x 100000 pixels (its data one pixel): the message was OpenCV's
// "(-215:Assertion failed) pixels <= CV_IO_MAX_IMAGE_PIXELS in function 'validateInputImageSize'".
TEST_F(AngleFiles, AnImageHeaderAnnouncingTooManyPixelsIsSaidSo) {
  std::vector<unsigned char> png;
  ASSERT_TRUE(cv::imencode(".png", cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)), png));
  // IHDR: length (4), "IHDR" (4), width (4), height (4), ... , CRC over type and data.
  ASSERT_GT(png.size(), 33u);
  ASSERT_EQ(std::string(png.begin() + 12, png.begin() + 16), "IHDR");
  for (int at : {16, 20}) {
    const std::uint32_t v = 100000;
    for (int k = 0; k < 4; ++k) png[at + k] = static_cast<unsigned char>(v >> (24 - 8 * k));
  }
  std::uint32_t crc = 0xFFFFFFFFu;
  for (int i = 12; i < 29; ++i) {
    crc ^= png[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  crc ^= 0xFFFFFFFFu;
  for (int k = 0; k < 4; ++k) png[29 + k] = static_cast<unsigned char>(crc >> (24 - 8 * k));
  const std::string path = (dir_ / "huge_header.png").string();
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), png.size());
  expect_error([&] { soydem::read_angle_image(path); },
               {"huge_header.png", "its header announces more pixels than OpenCV decodes"});
  try {
    soydem::read_angle_image(path);
  } catch (const soydem::Error& e) {
    EXPECT_EQ(std::string(e.what()).find("Assertion"), std::string::npos) << e.what();
  }
}

TEST_F(AngleFiles, DebugImageThatCannotBeWritten) {
  const auto result = measure_piling_angle(valley(), AngleOptions{});
  const std::string bad = (dir_ / "no_such_dir" / "dbg.png").string();
  expect_error([&] { soydem::write_angle_debug_image(bad, result); }, {"dbg.png"});
  const std::string good = (dir_ / "dbg.png").string();
  soydem::write_angle_debug_image(good, result);
  EXPECT_EQ(soydem::read_angle_image(good).size(), valley().size());
}

}  // namespace
