#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.hpp"
#include "fakenect_dump_writer.hpp"
#include "kinect/fakenect_dump.hpp"

using travd::InputError;
using travd::kinect::validate_fakenect_dump;
using travd::test::FakenectScene;
using travd::test::ScratchDir;
using travd::test::write_fakenect_dump;

namespace {

void write_index(const std::string& dir, const std::string& text) {
  std::ofstream(dir + "/INDEX.txt", std::ios::binary) << text;
}

std::string index_of(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) text += line + "\n";
  return text;
}

// The InputError message for dir, or "" when validation passes.
std::string validation_error(const std::string& dir) {
  try {
    validate_fakenect_dump(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a written dump validates and counts its depth records", "[unit]") {
  ScratchDir dir;
  FakenectScene scene;
  scene.depth_frames = 3;
  write_fakenect_dump(dir.path(), scene);
  CHECK(validate_fakenect_dump(dir.path()) == 3);
}

TEST_CASE("dump defects that would make fakenect exit are InputErrors naming the INDEX line", "[unit]") {
  ScratchDir dir;
  FakenectScene scene;
  scene.depth_frames = 2;
  auto lines = write_fakenect_dump(dir.path(), scene);
  REQUIRE(lines.size() == 3);  // a, d, d
  const std::string index = dir.path() + "/INDEX.txt";

  SECTION("missing INDEX.txt") {
    std::filesystem::remove(index);
    CHECK(validation_error(dir.path()) == index + ": cannot open (fakenect would exit(1))");
  }
  SECTION("listed file missing") {
    std::filesystem::remove(dir.path() + "/" + lines[2]);
    CHECK_THAT(validation_error(dir.path()), Catch::StartsWith(index + ":3: cannot open"));
  }
  SECTION("CRLF line endings make every name unopenable") {
    std::string text;
    for (const auto& line : lines) text += line + "\r\n";
    write_index(dir.path(), text);
    CHECK_THAT(validation_error(dir.path()), Catch::StartsWith(index + ":1: cannot open"));
  }
  SECTION("unparsable name") {
    std::ofstream(dir.path() + "/depth.pgm") << "x";
    lines.insert(lines.begin() + 1, "depth.pgm");
    write_index(dir.path(), index_of(lines));
    CHECK_THAT(validation_error(dir.path()), Catch::StartsWith(index + ":2: 'depth.pgm' is not"));
  }
  SECTION("depth file without a header line") {
    std::ofstream(dir.path() + "/" + lines[1], std::ios::binary | std::ios::trunc) << "P5 640 480 65535";
    CHECK_THAT(validation_error(dir.path()), Catch::Contains(":2: '" + lines[1] + "' has no one-line PGM header"));
  }
  SECTION("truncated depth file") {
    std::filesystem::resize_file(dir.path() + "/" + lines[2], 17 + 614399);
    CHECK_THAT(validation_error(dir.path()), Catch::Contains(":3: '" + lines[2] + "' holds 614399 depth bytes"));
  }
  SECTION("records after an empty line are not played, so not checked") {
    write_index(dir.path(), lines[0] + "\n" + lines[1] + "\n\nd-9.0-1-missing.pgm\n");
    CHECK(validate_fakenect_dump(dir.path()) == 1);
  }
}
