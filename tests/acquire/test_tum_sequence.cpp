#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>

#include "acquire/tum_sequence.hpp"
#include "io/png.hpp"
#include "io/test_files.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using travd::DepthImage;
using travd::Gray16Image;
using travd::TumSequence;
using travd::test::input_error_message;
using travd::test::TempDir;

namespace {

constexpr int kWidth = 4;
constexpr int kHeight = 3;

// Raw depth: pixel i holds 1000 * i units (0 = no depth at pixel 0).
void write_depth_png(const std::string& path, std::uint16_t scale = 1000, int width = kWidth, int height = kHeight) {
  std::vector<std::uint16_t> pixels(static_cast<std::size_t>(width * height));
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<std::uint16_t>(scale * i);
  travd::write_png_gray16(path, width, height, pixels.data());
}

// A sequence dir with three depth frames at t = 1.04, 1.16, 1.50 (PNGs for
// all of them) and a depth.txt with comments and a blank line.
struct SequenceDir {
  TempDir tmp;
  std::string dir = tmp.path().string();

  SequenceDir() {
    for (const char* name : {"depth/a.png", "depth/b.png", "depth/c.png"}) {
      std::filesystem::create_directories(tmp.path() / "depth");
      write_depth_png(tmp.file(name));
    }
    tmp.write("depth.txt",
              "# depth maps\n"
              "# timestamp filename\n"
              "1.04 depth/a.png\n"
              "\n"
              "1.16 depth/b.png\n"
              "1.50 depth/c.png\n");
  }
  std::string write(const std::string& name, const std::string& content) const { return tmp.write(name, content); }
};

}  // namespace

TEST_CASE("open reads depth.txt and defaults without the optional files", "[acquire][tum]") {
  SequenceDir seq;
  const TumSequence s = TumSequence::open(seq.dir);
  REQUIRE(s.size() == 3);
  CHECK(s.frame(0).timestamp_s == 1.04);
  CHECK(s.frame(2).timestamp_s == 1.50);
  CHECK(s.depth_path(1) == seq.tmp.file("depth/b.png"));
  CHECK(s.frame(0).depth_txt_line == 3);
  CHECK(s.frame(1).depth_txt_line == 5);
  CHECK_FALSE(s.has_poses());
  CHECK_FALSE(s.has_accelerometer());
  CHECK_FALSE(s.frame(0).camera_to_world.has_value());
  CHECK_FALSE(s.frame(0).gravity_cam.has_value());
  CHECK(s.depth_units_per_m() == 5000.0);
  // Kinect defaults scaled from 640 to 4 pixels wide.
  CHECK(s.intrinsics().width_px == kWidth);
  CHECK(s.intrinsics().height_px == kHeight);
  CHECK(s.intrinsics().fx_px == Approx(525.0 * kWidth / 640.0));
  CHECK(s.intrinsics().cy_px == Approx(240.0 * kHeight / 480.0 - 0.5));
  CHECK_THROWS_AS(s.frame(3), std::out_of_range);
}

TEST_CASE("load_depth converts units to metres and keeps 0 invalid", "[acquire][tum]") {
  SequenceDir seq;
  const TumSequence s = TumSequence::open(seq.dir);
  DepthImage depth;
  travd::TumSequence::LoadScratch scratch;
  s.load_depth(1, depth, scratch);
  REQUIRE(depth.width_px == kWidth);
  REQUIRE(depth.height_px == kHeight);
  CHECK(depth.at(0, 0) == 0.0f);
  CHECK(depth.at(1, 0) == Approx(1000.0 / 5000.0));
  CHECK(depth.at(3, 2) == Approx(11000.0 / 5000.0));

  // Same size again: buffers are reused, not reallocated.
  const float* depth_buffer = depth.depth_m.data();
  const std::uint16_t* raw_buffer = scratch.image.pixels.data();
  s.load_depth(2, depth, scratch);
  CHECK(depth.depth_m.data() == depth_buffer);
  CHECK(scratch.image.pixels.data() == raw_buffer);
}

TEST_CASE("depth_from_gray16 divides by the scale", "[acquire][tum]") {
  Gray16Image raw;
  raw.width_px = 3;
  raw.height_px = 1;
  raw.pixels = {0, 1000, 65535};
  DepthImage out;
  travd::depth_from_gray16(raw, 1000.0, out);
  CHECK(out.width_px == 3);
  CHECK(out.height_px == 1);
  CHECK(out.depth_m[0] == 0.0f);
  CHECK(out.depth_m[1] == Approx(1.0));
  CHECK(out.depth_m[2] == Approx(65.535));
  CHECK_THROWS_AS(travd::depth_from_gray16(raw, 0.0, out), std::invalid_argument);
}

TEST_CASE("poses and gravity are matched by nearest timestamp within the tolerance", "[acquire][tum]") {
  SequenceDir seq;
  // tx identifies the sample. The second pose is 90 deg about z with |q| = 1.005.
  seq.write("groundtruth.txt",
            "# timestamp tx ty tz qx qy qz qw\n"
            "1.00 1 0 0 0 0 0 1\n"
            "1.10 2 0 0 0 0 0.7106579 0.7106579\n"
            "1.20 3 0 0 0 0 0 1\n");
  seq.write("accelerometer.txt",
            "1.03 0 -9.81 0\n"
            "1.17 0 0 9.81\n");
  const TumSequence s = TumSequence::open(seq.dir, 0.05);
  CHECK(s.has_poses());
  CHECK(s.has_accelerometer());
  // 1.04: nearest 1.00 (0.04 away). 1.16: nearest 1.20 (0.04), not 1.10 (0.06).
  REQUIRE(s.frame(0).camera_to_world.has_value());
  CHECK(s.frame(0).camera_to_world->translation().x() == 1.0);
  REQUIRE(s.frame(1).camera_to_world.has_value());
  CHECK(s.frame(1).camera_to_world->translation().x() == 3.0);
  // 1.50 is 0.30 from the last pose.
  CHECK_FALSE(s.frame(2).camera_to_world.has_value());

  // Gravity is the negated specific force: a level camera at rest feels the
  // support push up, i.e. along its -y, so gravity points along +y.
  REQUIRE(s.frame(0).gravity_cam.has_value());
  CHECK(s.frame(0).gravity_cam->isApprox(Eigen::Vector3d(0, 9.81, 0)));
  REQUIRE(s.frame(1).gravity_cam.has_value());
  CHECK(s.frame(1).gravity_cam->isApprox(Eigen::Vector3d(0, 0, -9.81)));
  CHECK_FALSE(s.frame(2).gravity_cam.has_value());

  // The nearest sample wins, not the first within the tolerance; 1.50 is
  // reached only once the tolerance exceeds 0.30.
  const TumSequence wide = TumSequence::open(seq.dir, 0.25);
  CHECK(wide.frame(1).camera_to_world->translation().x() == 3.0);
  CHECK_FALSE(wide.frame(2).camera_to_world.has_value());
  const TumSequence wider = TumSequence::open(seq.dir, 0.35);
  REQUIRE(wider.frame(2).camera_to_world.has_value());
  CHECK(wider.frame(2).camera_to_world->translation().x() == 3.0);

  CHECK_THROWS_AS(TumSequence::open(seq.dir, -0.1), std::invalid_argument);
}

TEST_CASE("a nearly unit quaternion is normalised", "[acquire][tum]") {
  SequenceDir seq;
  // 90 deg about z, scaled to |q| = 1.005.
  const double c = 1.005 * std::sqrt(0.5);
  seq.write("groundtruth.txt", "1.04 0 0 0 0 0 " + std::to_string(c) + " " + std::to_string(c) + "\n");
  const TumSequence s = TumSequence::open(seq.dir);
  REQUIRE(s.frame(0).camera_to_world.has_value());
  const Eigen::Matrix3d r = s.frame(0).camera_to_world->rotation();
  CHECK((r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-9));
  // Camera x goes to world y.
  CHECK((r * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-6));
}

TEST_CASE("calibration.txt overrides intrinsics and the depth scale", "[acquire][tum]") {
  SequenceDir seq;
  SECTION("four fields keep the default scale") {
    seq.write("calibration.txt", "# fx fy cx cy\n3.0 3.5 1.5 1.0\n");
    const TumSequence s = TumSequence::open(seq.dir);
    CHECK(s.intrinsics().fx_px == 3.0);
    CHECK(s.intrinsics().fy_px == 3.5);
    CHECK(s.intrinsics().cx_px == 1.5);
    CHECK(s.intrinsics().cy_px == 1.0);
    CHECK(s.intrinsics().width_px == kWidth);
    CHECK(s.depth_units_per_m() == 5000.0);
  }
  SECTION("a fifth field sets the depth scale") {
    seq.write("calibration.txt", "3.0 3.5 1.5 1.0 1000\n");
    const TumSequence s = TumSequence::open(seq.dir);
    CHECK(s.depth_units_per_m() == 1000.0);
    DepthImage depth;
    travd::TumSequence::LoadScratch scratch;
    s.load_depth(0, depth, scratch);
    CHECK(depth.at(1, 0) == Approx(1.0));
  }
}

TEST_CASE("malformed text files are refused with file and line", "[acquire][tum]") {
  SequenceDir seq;
  const auto message_for = [&](const std::string& name, const std::string& content) {
    const std::string path = seq.write(name, content);
    return std::make_pair(path, input_error_message([&] { TumSequence::open(seq.dir); }));
  };
  const auto check = [](const std::pair<std::string, std::string>& result, int line, const std::string& what) {
    CHECK_THAT(result.second, StartsWith(result.first + ":" + std::to_string(line) + ": ") && Contains(what));
  };

  SECTION("depth.txt: wrong field count") { check(message_for("depth.txt", "# x\n1.0 a.png extra\n"), 2, "expected 2 fields"); }
  SECTION("depth.txt: non-numeric timestamp") { check(message_for("depth.txt", "one depth/a.png\n"), 1, "not a number"); }
  SECTION("depth.txt: non-increasing timestamps") {
    check(message_for("depth.txt", "1.0 depth/a.png\n1.0 depth/b.png\n"), 2, "does not increase");
  }
  SECTION("depth.txt: decreasing timestamps") {
    check(message_for("depth.txt", "2.0 depth/a.png\n\n1.0 depth/b.png\n"), 3, "does not increase");
  }
  SECTION("groundtruth: wrong field count") {
    check(message_for("groundtruth.txt", "1.0 0 0 0 0 0 0\n"), 1, "expected 8 fields");
  }
  SECTION("groundtruth: non-numeric field") {
    check(message_for("groundtruth.txt", "1.0 0 0 zero 0 0 0 1\n"), 1, "tz: not a number");
  }
  SECTION("groundtruth: NaN") { check(message_for("groundtruth.txt", "1.0 0 nan 0 0 0 0 1\n"), 1, "ty: not finite"); }
  SECTION("groundtruth: infinity") {
    check(message_for("groundtruth.txt", "1.0 0 0 0 0 0 0 inf\n"), 1, "qw: not finite");
  }
  SECTION("groundtruth: zero quaternion") {
    check(message_for("groundtruth.txt", "1.0 0 0 0 0 0 0 1\n1.1 0 0 0 0 0 0 0\n"), 2, "zero quaternion");
  }
  SECTION("groundtruth: far from unit quaternion") {
    check(message_for("groundtruth.txt", "1.0 0 0 0 0 0 0 1.02\n"), 1, "quaternion norm");
  }
  SECTION("groundtruth: non-increasing timestamps") {
    check(message_for("groundtruth.txt", "1.0 0 0 0 0 0 0 1\n0.9 0 0 0 0 0 0 1\n"), 2, "does not increase");
  }
  SECTION("accelerometer: wrong field count") {
    check(message_for("accelerometer.txt", "1.0 0 9.81\n"), 1, "expected 4 fields");
  }
  SECTION("accelerometer: non-numeric") { check(message_for("accelerometer.txt", "1.0 0 9.81 z\n"), 1, "az: not a number"); }
  SECTION("accelerometer: non-increasing") {
    check(message_for("accelerometer.txt", "1.0 0 9.81 0\n1.0 0 9.81 0\n"), 2, "does not increase");
  }
  SECTION("calibration: wrong field count") { check(message_for("calibration.txt", "3 3 1\n"), 1, "4 or 5 fields"); }
  SECTION("calibration: two data lines") {
    check(message_for("calibration.txt", "3 3 1 1\n# again\n3 3 1 1\n"), 3, "more than one data line");
  }
  SECTION("calibration: non-positive focal length") {
    check(message_for("calibration.txt", "0 3 1 1\n"), 1, "focal lengths must be > 0");
  }
  SECTION("calibration: non-positive depth scale") {
    check(message_for("calibration.txt", "3 3 1 1 -5000\n"), 1, "depth_scale must be > 0");
  }
  SECTION("calibration: principal point outside the image") {
    check(message_for("calibration.txt", "3 3 9 1\n"), 1, "principal point");
  }
  SECTION("calibration: no data line") {
    const auto result = message_for("calibration.txt", "# nothing\n");
    CHECK_THAT(result.second, StartsWith(result.first + ": ") && Contains("no data line"));
  }
  SECTION("depth.txt: no frames") {
    const auto result = message_for("depth.txt", "# empty\n");
    CHECK_THAT(result.second, StartsWith(result.first + ": ") && Contains("no depth images"));
  }
}

TEST_CASE("missing files and directories are named", "[acquire][tum]") {
  TempDir tmp;
  const std::string depth_txt = tmp.file("depth.txt");
  CHECK_THAT(input_error_message([&] { TumSequence::open(tmp.path().string()); }),
             StartsWith(depth_txt + ": ") && Contains("missing"));
  const std::string nowhere = tmp.file("nowhere");
  CHECK_THAT(input_error_message([&] { TumSequence::open(nowhere); }), StartsWith(nowhere + ": "));
}

TEST_CASE("open reads the first depth image and names it when it is bad", "[acquire][tum]") {
  SequenceDir seq;
  const std::string a = seq.tmp.file("depth/a.png");
  std::filesystem::remove(a);
  CHECK_THAT(input_error_message([&] { TumSequence::open(seq.dir); }), StartsWith(a + ": "));
  seq.write("depth/a.png", "not a png");
  CHECK_THAT(input_error_message([&] { TumSequence::open(seq.dir); }), StartsWith(a + ": "));
}

TEST_CASE("bad depth PNGs are refused naming the PNG", "[acquire][tum]") {
  SequenceDir seq;
  const TumSequence s = TumSequence::open(seq.dir);
  DepthImage depth;
  travd::TumSequence::LoadScratch scratch;
  const std::string b = seq.tmp.file("depth/b.png");
  SECTION("missing") {
    std::filesystem::remove(b);
    CHECK_THAT(input_error_message([&] { s.load_depth(1, depth, scratch); }), StartsWith(b + ": "));
  }
  SECTION("not a PNG") {
    seq.write("depth/b.png", "garbage");
    CHECK_THAT(input_error_message([&] { s.load_depth(1, depth, scratch); }), StartsWith(b + ": "));
  }
  SECTION("8-bit") {
    const std::vector<std::uint8_t> pixels(kWidth * kHeight, 7);
    travd::write_png_gray8(b, kWidth, kHeight, pixels.data());
    CHECK_THAT(input_error_message([&] { s.load_depth(1, depth, scratch); }), StartsWith(b + ": "));
  }
  SECTION("another size") {
    write_depth_png(b, 1000, kWidth + 1, kHeight);
    CHECK_THAT(input_error_message([&] { s.load_depth(1, depth, scratch); }),
               StartsWith(b + ": ") && Contains("differs from the sequence's 4x3"));
  }
}
