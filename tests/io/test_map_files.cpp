#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <filesystem>

#include "io/map_files.hpp"
#include "io/test_files.hpp"
#include "support/png_read.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using travd::CellState;
using travd::InputError;
using travd::MapRaster;
using travd::test::input_error_message;
using travd::test::TempDir;

namespace {

constexpr auto kFree = travd::kMapTraversable;
constexpr auto kOcc = travd::kMapNonTraversable;
constexpr auto kUnk = travd::kMapUnknown;

std::uint8_t code(CellState s) { return static_cast<std::uint8_t>(s); }

// 3 wide, 2 tall; the state row keeps unobserved apart from unknown.
MapRaster sample_raster() {
  MapRaster r;
  r.width_px = 3;
  r.height_px = 2;
  r.resolution_m = 0.04;
  r.origin_x_m = -0.12;
  r.origin_y_m = 0.08;
  r.cells = {kFree, kOcc, kUnk, kUnk, kFree, kOcc};
  r.state = {code(CellState::kTraversable), code(CellState::kNonTraversable), code(CellState::kUnknown),
             code(CellState::kUnobserved),  code(CellState::kTraversable),    code(CellState::kNonTraversable)};
  return r;
}

std::array<int, 3> pixel(const travd::RgbImage& image, int x, int y) {
  const travd::Rgb8 p = image.at(x, y);
  return {p[0], p[1], p[2]};
}

// A valid YAML for image.pgm, with one line replaced or appended by the caller.
std::string yaml_with(const std::string& extra, const std::vector<std::string>& drop = {}) {
  const std::array<std::string, 7> lines{"image: image.pgm",   "mode: trinary",          "resolution: 0.05",
                                         "origin: [1.0, -2.5, 0.0]", "negate: 0", "occupied_thresh: 0.65",
                                         "free_thresh: 0.196"};
  std::string text;
  for (const auto& line : lines) {
    if (std::any_of(drop.begin(), drop.end(), [&](const std::string& key) { return line.rfind(key + ":", 0) == 0; })) {
      continue;
    }
    text += line + "\n";
  }
  return text + extra;
}

std::string pgm(int width, int height, const std::string& pixels, const std::string& maxval = "255") {
  return "P5\n" + std::to_string(width) + " " + std::to_string(height) + "\n" + maxval + "\n" + pixels;
}

}  // namespace

TEST_CASE("write_map writes the map_server YAML, a P5 PGM and a coloured PNG", "[io][map_files]") {
  TempDir tmp;
  const std::string out_dir = tmp.file("nested/out");  // does not exist yet
  travd::write_map(sample_raster(), out_dir, "run1");

  CHECK(travd::test::read_file(out_dir + "/run1.yaml") ==
        "image: run1.pgm\n"
        "mode: trinary\n"
        "resolution: 0.04\n"
        "origin: [-0.12, 0.08, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n");

  const std::string expected_pgm =
      "P5\n3 2\n255\n" + std::string{static_cast<char>(254), 0, static_cast<char>(205), static_cast<char>(205),
                                     static_cast<char>(254), 0};
  CHECK(travd::test::read_file(out_dir + "/run1.pgm") == expected_pgm);

  // 3 x 2 cells: 800 / 3 rounds up to 267 pixels per cell, capped at 8. The
  // cells fill the top-left 24 x 16 pixels (no banner: nothing degraded);
  // the legend below makes the picture wider and taller (io/map_picture.hpp).
  const travd::RgbImage png = travd::test::read_rgb_png(out_dir + "/run1.png");
  const travd::MapPictureLayout layout = travd::layout_map_picture(travd::map_picture_of(sample_raster()));
  REQUIRE(png.width_px == layout.width_px);
  REQUIRE(png.height_px == layout.height_px);
  REQUIRE(layout.map_y_px == 0);
  REQUIRE(layout.legend_y_px == 16);
  REQUIRE(png.width_px > 24);
  const auto traversable = pixel(png, 0, 0);
  const auto non_traversable = pixel(png, 8, 0);
  const auto unknown = pixel(png, 16, 0);
  const auto unobserved = pixel(png, 0, 8);
  // Green, red, yellow, dark grey: judged by which channels dominate.
  CHECK((traversable[1] > 2 * traversable[0] && traversable[1] > 2 * traversable[2]));
  CHECK((non_traversable[0] > 2 * non_traversable[1] && non_traversable[0] > 2 * non_traversable[2]));
  CHECK((unknown[0] > 150 && unknown[1] > 150 && unknown[2] < 100));
  CHECK((unobserved[0] == unobserved[1] && unobserved[1] == unobserved[2] && unobserved[0] < 100));
  // Every pixel has the colour of the cell it lies in (nearest neighbour).
  const std::array<std::array<std::array<int, 3>, 3>, 2> cell_colour{
      {{traversable, non_traversable, unknown}, {unobserved, traversable, non_traversable}}};
  std::size_t wrong_pixels = 0;
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 24; ++x) {
      if (pixel(png, x, y) != cell_colour[static_cast<std::size_t>(y / 8)][static_cast<std::size_t>(x / 8)]) {
        ++wrong_pixels;
      }
    }
  }
  CHECK(wrong_pixels == 0);

  // No temporary files are left behind.
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(out_dir)) ++files;
  CHECK(files == 3);
}

TEST_CASE("map.png has whole pixels per cell, a long side of 800 px or more, at most 8 per cell",
          "[io][map_files]") {
  CHECK(travd::map_png_pixels_per_cell(3, 2) == 8);       // cap: 24 x 16 px
  CHECK(travd::map_png_pixels_per_cell(100, 40) == 8);    // 800 px exactly
  CHECK(travd::map_png_pixels_per_cell(101, 40) == 8);    // ceil(800 / 101) = 8
  CHECK(travd::map_png_pixels_per_cell(40, 150) == 6);    // ceil(800 / 150): 900 px tall
  CHECK(travd::map_png_pixels_per_cell(400, 399) == 2);   // 800 px
  CHECK(travd::map_png_pixels_per_cell(401, 10) == 2);    // 802 px
  CHECK(travd::map_png_pixels_per_cell(800, 800) == 1);
  CHECK(travd::map_png_pixels_per_cell(5000, 20) == 1);   // a large map stays 1 px per cell

  // The written image follows it; the PGM stays one byte per cell.
  TempDir tmp;
  MapRaster r;
  r.width_px = 150;
  r.height_px = 1;
  r.resolution_m = 0.04;
  r.cells.assign(150, kFree);
  r.cells[149] = kOcc;
  travd::write_map(r, tmp.path().string(), "wide");
  const travd::RgbImage png = travd::test::read_rgb_png(tmp.file("wide.png"));
  CHECK(png.width_px == 900);
  CHECK(png.height_px > 6);  // the legend strip below the cells
  CHECK(pixel(png, 894, 5) == pixel(png, 899, 0));
  CHECK(pixel(png, 894, 5) != pixel(png, 893, 5));  // the last cell starts at x = 149 * 6
  const MapRaster back = travd::read_map(tmp.file("wide.yaml"));
  CHECK(back.width_px == 150);
  CHECK(back.height_px == 1);
  CHECK(back.cells == r.cells);
}

TEST_CASE("read_map reads back what write_map wrote", "[io][map_files]") {
  TempDir tmp;
  const MapRaster written = sample_raster();
  travd::write_map(written, tmp.path().string());
  const MapRaster read = travd::read_map(tmp.file("map.yaml"));
  CHECK(read.width_px == 3);
  CHECK(read.height_px == 2);
  CHECK(read.resolution_m == written.resolution_m);  // shortest round-trip text: exact
  CHECK(read.origin_x_m == written.origin_x_m);
  CHECK(read.origin_y_m == written.origin_y_m);
  CHECK(read.cells == written.cells);
  // The PGM cannot tell unobserved from unknown: both come back unknown.
  const std::vector<std::uint8_t> expected_state{
      code(CellState::kTraversable), code(CellState::kNonTraversable), code(CellState::kUnknown),
      code(CellState::kUnknown),     code(CellState::kTraversable),    code(CellState::kNonTraversable)};
  CHECK(read.state == expected_state);
}

TEST_CASE("read_map classifies pixels with the file's thresholds and negate", "[io][map_files]") {
  TempDir tmp;
  // Brightness 0, 100, 200, 230, 255: occupancy (255 - p) / 255 = 1, 0.61, 0.22, 0.098, 0.
  const std::string pixels{0, 100, static_cast<char>(200), static_cast<char>(230), static_cast<char>(255)};
  tmp.write("image.pgm", pgm(5, 1, pixels));

  SECTION("negate 0 as map_server: > occupied_thresh occupied, < free_thresh free") {
    const MapRaster r = travd::read_map(tmp.write("map.yaml", yaml_with("")));
    CHECK(r.cells == std::vector<std::uint8_t>{kOcc, kUnk, kUnk, kFree, kFree});
    CHECK(r.resolution_m == 0.05);
    CHECK(r.origin_x_m == 1.0);
    CHECK(r.origin_y_m == -2.5);
  }
  SECTION("negate 1 inverts brightness: occupancy p / 255") {
    const MapRaster r = travd::read_map(tmp.write("map.yaml", yaml_with("negate: 1\n", {"negate"})));
    CHECK(r.cells == std::vector<std::uint8_t>{kFree, kUnk, kOcc, kOcc, kOcc});
  }
  SECTION("other thresholds move the boundaries") {
    // Occupancies 1, 0.61, 0.22, 0.098, 0 against 0.5 and 0.3.
    const MapRaster r = travd::read_map(
        tmp.write("map.yaml", yaml_with("occupied_thresh: 0.5\nfree_thresh: 0.3\n", {"occupied_thresh", "free_thresh"})));
    CHECK(r.cells == std::vector<std::uint8_t>{kOcc, kOcc, kFree, kFree, kFree});
  }
  SECTION("mode may be omitted (map_server's default is trinary)") {
    const MapRaster r = travd::read_map(tmp.write("map.yaml", yaml_with("", {"mode"})));
    CHECK(r.cells == std::vector<std::uint8_t>{kOcc, kUnk, kUnk, kFree, kFree});
  }
}

TEST_CASE("read_map accepts comments, quotes and an absolute image path", "[io][map_files]") {
  TempDir tmp;
  const std::string image = tmp.write("sub/image.pgm", pgm(1, 1, std::string(1, static_cast<char>(254))));
  const std::string yaml = tmp.write("map.yaml",
                                     "# ground truth\n"
                                     "image: \"" + image + "\"  # absolute\n"
                                     "\n"
                                     "resolution: 0.04\n"
                                     "origin: [ 0.0 , 0.0 , 0 ]\n"
                                     "negate: 0\n"
                                     "occupied_thresh: 0.65\n"
                                     "free_thresh: 0.196\n");
  const MapRaster r = travd::read_map(yaml);
  CHECK(r.cells == std::vector<std::uint8_t>{kFree});
}

TEST_CASE("read_map refuses malformed YAML naming file and line", "[io][map_files]") {
  TempDir tmp;
  tmp.write("image.pgm", pgm(1, 1, std::string(1, 0)));
  const std::string path = tmp.file("map.yaml");
  const auto message_for = [&](const std::string& text) {
    tmp.write("map.yaml", text);
    return input_error_message([&] { travd::read_map(path); });
  };

  SECTION("unknown key") {
    CHECK_THAT(message_for(yaml_with("colour: red\n")), StartsWith(path + ":8: ") && Contains("unknown key 'colour'"));
  }
  SECTION("duplicate key") {
    CHECK_THAT(message_for(yaml_with("negate: 0\n")), StartsWith(path + ":8: ") && Contains("duplicate key 'negate'"));
  }
  SECTION("missing key") {
    CHECK_THAT(message_for(yaml_with("", {"resolution"})), StartsWith(path + ": ") && Contains("missing key 'resolution'"));
  }
  SECTION("malformed number") {
    CHECK_THAT(message_for(yaml_with("resolution: 0.05m\n", {"resolution"})),
               StartsWith(path + ":7: ") && Contains("malformed number '0.05m'"));
  }
  SECTION("non-finite number") {
    CHECK_THAT(message_for(yaml_with("free_thresh: nan\n", {"free_thresh"})),
               StartsWith(path + ":7: ") && Contains("malformed number"));
  }
  SECTION("line without a colon") {
    CHECK_THAT(message_for(yaml_with("just words\n")), StartsWith(path + ":8: ") && Contains("key: value"));
  }
  SECTION("key without a value") {
    CHECK_THAT(message_for(yaml_with("image:\n", {"image"})), StartsWith(path + ":7: ") && Contains("no value"));
  }
  SECTION("origin with two numbers") {
    CHECK_THAT(message_for(yaml_with("origin: [1.0, 2.0]\n", {"origin"})),
               StartsWith(path + ":7: ") && Contains("expected 3 numbers"));
  }
  SECTION("origin not a list") {
    CHECK_THAT(message_for(yaml_with("origin: 1.0\n", {"origin"})), StartsWith(path + ":7: ") && Contains("list"));
  }
  SECTION("rotated origin") {
    CHECK_THAT(message_for(yaml_with("origin: [1.0, 2.0, 0.5]\n", {"origin"})),
               StartsWith(path + ":7: ") && Contains("rotated maps"));
  }
  SECTION("mode other than trinary") {
    CHECK_THAT(message_for(yaml_with("mode: scale\n", {"mode"})),
               StartsWith(path + ":7: ") && Contains("mode 'scale' unsupported"));
  }
  SECTION("negate other than 0 or 1") {
    CHECK_THAT(message_for(yaml_with("negate: 2\n", {"negate"})), StartsWith(path + ":7: ") && Contains("0 or 1"));
  }
  SECTION("non-positive resolution") {
    CHECK_THAT(message_for(yaml_with("resolution: 0\n", {"resolution"})), StartsWith(path + ":7: ") && Contains("> 0"));
  }
  SECTION("thresholds in the wrong order") {
    CHECK_THAT(message_for(yaml_with("free_thresh: 0.7\n", {"free_thresh"})),
               StartsWith(path + ":7: ") && Contains("free_thresh < occupied_thresh"));
  }
  SECTION("missing YAML file") {
    const std::string missing = tmp.file("nothing.yaml");
    CHECK_THAT(input_error_message([&] { travd::read_map(missing); }), StartsWith(missing + ": "));
  }
}

TEST_CASE("read_map refuses malformed PGM naming the PGM", "[io][map_files]") {
  TempDir tmp;
  const std::string yaml = tmp.write("map.yaml", yaml_with(""));
  const std::string image = tmp.file("image.pgm");
  const auto message_for = [&](const std::string& content) {
    tmp.write("image.pgm", content);
    return input_error_message([&] { travd::read_map(yaml); });
  };
  SECTION("missing image") {
    CHECK_THAT(input_error_message([&] { travd::read_map(yaml); }), StartsWith(image + ": ") && Contains("cannot open"));
  }
  SECTION("ASCII PGM (P2)") {
    CHECK_THAT(message_for("P2\n1 1\n255\n0\n"), StartsWith(image + ": ") && Contains("P5"));
  }
  SECTION("16-bit PGM") {
    CHECK_THAT(message_for(pgm(1, 1, std::string(2, 0), "65535")), StartsWith(image + ": ") && Contains("maxval 65535"));
  }
  SECTION("truncated pixel data") {
    CHECK_THAT(message_for(pgm(3, 2, std::string(5, 0))), StartsWith(image + ": ") && Contains("truncated"));
  }
  SECTION("more pixel data than the size") {
    CHECK_THAT(message_for(pgm(3, 2, std::string(7, 0))), StartsWith(image + ": ") && Contains("size mismatch"));
  }
  SECTION("truncated header") {
    CHECK_THAT(message_for("P5\n3 "), StartsWith(image + ": ") && Contains("truncated header"));
  }
  SECTION("non-numeric size") {
    CHECK_THAT(message_for("P5\n3 x\n255\n"), StartsWith(image + ": ") && Contains("bad height"));
  }
  SECTION("zero size") {
    CHECK_THAT(message_for(pgm(0, 2, "")), StartsWith(image + ": ") && Contains("unsupported size"));
  }
}

TEST_CASE("read_map accepts comments in the PGM header", "[io][map_files]") {
  TempDir tmp;
  const std::string yaml = tmp.write("map.yaml", yaml_with(""));
  tmp.write("image.pgm", "P5\n# made by hand\n2 1\n# max\n255\n" + std::string{0, static_cast<char>(254)});
  CHECK(travd::read_map(yaml).cells == std::vector<std::uint8_t>{kOcc, kFree});
}

TEST_CASE("write_map reports an unusable output directory", "[io][map_files]") {
  TempDir tmp;
  const std::string blocker = tmp.write("file", "not a directory");
  CHECK_THAT(input_error_message([&] { travd::write_map(sample_raster(), blocker); }), StartsWith(blocker));
  CHECK_THAT(input_error_message([&] { travd::write_map(sample_raster(), blocker + "/sub"); }), Contains(blocker));
}

TEST_CASE("write_map refuses an inconsistent raster", "[io][map_files]") {
  TempDir tmp;
  MapRaster r = sample_raster();
  r.cells.pop_back();
  CHECK_THROWS_AS(travd::write_map(r, tmp.path().string()), std::invalid_argument);
  r = sample_raster();
  r.state.pop_back();
  CHECK_THROWS_AS(travd::write_map(r, tmp.path().string()), std::invalid_argument);
  r = sample_raster();
  r.resolution_m = 0.0;
  CHECK_THROWS_AS(travd::write_map(r, tmp.path().string()), std::invalid_argument);
  CHECK_THROWS_AS(travd::write_map(sample_raster(), tmp.path().string(), "a/b"), std::invalid_argument);
}
