// `soydem angle`: runs the program on PNG files written here and checks its output.
#include "soydem/angle.hpp"
#include "unit/angle_test_images.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

using soydem::test::make_mound;
using soydem::test::make_valley;
using soydem::test::ValleySpec;

namespace {

class AngleCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("soydem_angle_cli_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    ValleySpec s;
    s.left_deg = 27;
    s.right_deg = 34;
    s.material = 210;
    s.background = 40;
    photo_ = (dir_ / "pile.png").string();
    ASSERT_TRUE(cv::imwrite(photo_, make_valley(s)));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Runs soydem with `args`; returns the exit status, stdout and stderr in out_/err_.
  int run(const std::string& args) {
    const std::string out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
    const std::string cmd = std::string("'") + SOYDEM_BINARY + "' " + args + " >'" + out +
                            "' 2>'" + err + "'";
    const int status = std::system(cmd.c_str());
    out_ = slurp(out);
    err_ = slurp(err);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  static std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::filesystem::path dir_;
  std::string photo_, out_, err_;
};

TEST_F(AngleCli, JsonOutput) {
  ASSERT_EQ(run("angle '" + photo_ + "' --json"), 0) << err_;
  const auto j = nlohmann::json::parse(out_);
  EXPECT_NEAR(j.at("angle_left_deg").get<double>(), 27, 0.3);
  EXPECT_NEAR(j.at("angle_right_deg").get<double>(), 34, 0.3);
  EXPECT_NEAR(j.at("angle_mean_deg").get<double>(), 30.5, 0.3);
  const double threshold = j.at("threshold").get<double>();
  EXPECT_GE(threshold, 40);
  EXPECT_LT(threshold, 210);
  EXPECT_TRUE(j.at("otsu").get<bool>());
  EXPECT_GT(j.at("fit").at("left").at("r_squared").get<double>(), 0.99);
  EXPECT_GT(j.at("fit").at("right").at("points").get<int>(), 100);
}

TEST_F(AngleCli, TableOutputAndOptions) {
  ASSERT_EQ(run("angle '" + photo_ + "' --threshold 100 --exclude 0.15 --crop 0,100,880,700"),
            0)
      << err_;
  EXPECT_NE(out_.find("threshold 100"), std::string::npos) << out_;
  EXPECT_NE(out_.find("left"), std::string::npos);
  EXPECT_NE(out_.find("right"), std::string::npos);
  EXPECT_NE(out_.find("mean"), std::string::npos);
  EXPECT_NE(out_.find("27.0"), std::string::npos) << out_;  // left angle, 2 decimals
}

TEST_F(AngleCli, DebugImageIsWritten) {
  const std::string dbg = (dir_ / "debug.png").string();
  ASSERT_EQ(run("angle '" + photo_ + "' --crop 10,20,860,780 --debug-image '" + dbg + "'"), 0)
      << err_;
  const cv::Mat picture = cv::imread(dbg, cv::IMREAD_COLOR);
  ASSERT_FALSE(picture.empty());
  EXPECT_EQ(picture.cols, 860);
  EXPECT_EQ(picture.rows, 780);
}

TEST_F(AngleCli, InvertForDarkOnLight) {
  ValleySpec s;
  s.left_deg = 21;
  s.right_deg = 29;
  s.material = 30;
  s.background = 230;
  const std::string dark = (dir_ / "dark.png").string();
  ASSERT_TRUE(cv::imwrite(dark, make_valley(s)));
  ASSERT_EQ(run("angle '" + dark + "' --invert --json"), 0) << err_;
  const auto j = nlohmann::json::parse(out_);
  EXPECT_NEAR(j.at("angle_left_deg").get<double>(), 21, 0.3);
  EXPECT_NEAR(j.at("angle_right_deg").get<double>(), 29, 0.3);
  EXPECT_EQ(run("angle '" + dark + "' --json"), 2);
  EXPECT_NE(err_.find("--invert"), std::string::npos) << err_;
}

TEST_F(AngleCli, UserErrorsExitWithStatus2AndNameTheCause) {
  EXPECT_EQ(run("angle '" + (dir_ / "missing.png").string() + "'"), 2);
  EXPECT_NE(err_.find("missing.png"), std::string::npos) << err_;
  EXPECT_EQ(run("angle '" + photo_ + "' --threshold bright"), 2);
  EXPECT_NE(err_.find("--threshold"), std::string::npos) << err_;
  EXPECT_EQ(run("angle '" + photo_ + "' --threshold 256"), 2);
  EXPECT_NE(err_.find("--threshold"), std::string::npos) << err_;
  EXPECT_EQ(run("angle '" + photo_ + "' --crop 1,2,3"), 2);
  EXPECT_NE(err_.find("--crop"), std::string::npos) << err_;
  EXPECT_EQ(run("angle '" + photo_ + "' --crop 0,0,5000,10"), 2);
  EXPECT_NE(err_.find("--crop"), std::string::npos) << err_;
  EXPECT_NE(err_.find("pile.png"), std::string::npos) << err_;
  EXPECT_EQ(run("angle '" + photo_ + "' --exclude 0.7"), 2);
  EXPECT_NE(err_.find("--exclude"), std::string::npos) << err_;
}

// Option values outside their ranges are refused naming the option (they used to fail an
// OpenCV assertion, exhaust memory or print NaN), and so is an outline that is no slope.
TEST_F(AngleCli, OptionRangesAndMeaninglessFitsAreRefused) {
  EXPECT_EQ(run("angle '" + photo_ + "' --median 511"), 2);
  EXPECT_NE(err_.find("--median"), std::string::npos) << err_;
  EXPECT_NE(err_.find("255"), std::string::npos) << err_;
  EXPECT_EQ(run("angle '" + photo_ + "' --morph 100000"), 2);
  EXPECT_NE(err_.find("--morph"), std::string::npos) << err_;
  EXPECT_EQ(err_.find("internal error"), std::string::npos) << err_;
  for (const char* aspect : {"1e300", "1e-300", "nan", "inf", "0"}) {
    EXPECT_EQ(run("angle '" + photo_ + "' --json --pixel-aspect " + aspect), 2) << aspect << ": " << out_;
    EXPECT_NE(err_.find("--pixel-aspect"), std::string::npos) << aspect << ": " << err_;
    EXPECT_EQ(out_.find("nan"), std::string::npos) << out_;
    EXPECT_EQ(out_.find("null"), std::string::npos) << out_;
  }
  EXPECT_EQ(run("angle '" + photo_ + "' --min-r2 2"), 2);
  EXPECT_NE(err_.find("--min-r2"), std::string::npos) << err_;
  // The limits themselves are accepted.
  EXPECT_EQ(run("angle '" + photo_ + "' --median 255 --morph 255 --pixel-aspect 100 --json"), 0) << err_;

  // Pure noise: no straight slope, so no angle.
  cv::Mat noise(400, 440, CV_8UC1);
  cv::randu(noise, 0, 256);
  const std::string noisy = (dir_ / "noise.png").string();
  ASSERT_TRUE(cv::imwrite(noisy, noise));
  EXPECT_EQ(run("angle '" + noisy + "' --median 1 --morph 1"), 2) << out_;
  EXPECT_NE(err_.find("R^2"), std::string::npos) << err_;
  EXPECT_NE(err_.find("noise.png"), std::string::npos) << err_;
  EXPECT_EQ(out_.find("mean"), std::string::npos) << out_;
  // The clean image passes the default rule.
  EXPECT_EQ(run("angle '" + photo_ + "'"), 0) << err_;
}

// A mound has no valley to split at: the error says so in plain words and names the option
// that measures it (it used to say only "the left slope has only 1 outline points" while the
// docs promised negative angles); with --split-centre its sides are -30 deg.
TEST_F(AngleCli, AMoundIsExplainedAndMeasuredWithSplitCentre) {
  const std::string mound = (dir_ / "mound.png").string();
  ASSERT_TRUE(cv::imwrite(mound, make_mound(880, 800, 30)));
  EXPECT_EQ(run("angle '" + mound + "'"), 2) << out_;
  EXPECT_NE(err_.find("left slope has only 1 outline point "), std::string::npos) << err_;
  EXPECT_NE(err_.find("no left slope"), std::string::npos) << err_;
  EXPECT_NE(err_.find("mound"), std::string::npos) << err_;
  EXPECT_NE(err_.find("--split-centre"), std::string::npos) << err_;
  ASSERT_EQ(run("angle '" + mound + "' --split-centre --json"), 0) << err_;
  const auto j = nlohmann::json::parse(out_);
  EXPECT_NEAR(j.at("angle_left_deg").get<double>(), -30, 0.1);
  EXPECT_NEAR(j.at("angle_right_deg").get<double>(), -30, 0.1);
}

}  // namespace
