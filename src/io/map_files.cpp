#include "io/map_files.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "core/error.hpp"
#include "io/png.hpp"

namespace travd {
namespace {

namespace fs = std::filesystem;

constexpr double kOccupiedThresh = 0.65;
constexpr double kFreeThresh = 0.196;
// Guards the int arithmetic on sizes and keeps a corrupt header from asking
// for gigabytes; 2^15 cells a side is over a kilometre at 4 cm.
constexpr std::int64_t kMaxRasterSidePx = 1 << 15;

std::uint8_t cell_value(CellState state) {
  switch (state) {
    case CellState::kTraversable: return kMapTraversable;
    case CellState::kNonTraversable: return kMapNonTraversable;
    case CellState::kUnknown:
    case CellState::kUnobserved: break;
  }
  return kMapUnknown;
}

CellState state_from_value(std::uint8_t value) {
  if (value == kMapTraversable) return CellState::kTraversable;
  if (value == kMapNonTraversable) return CellState::kNonTraversable;
  return CellState::kUnknown;
}

void check_raster(const MapRaster& raster) {
  if (raster.width_px <= 0 || raster.height_px <= 0 || raster.width_px > kMaxRasterSidePx ||
      raster.height_px > kMaxRasterSidePx) {
    throw std::invalid_argument("map raster: size " + std::to_string(raster.width_px) + "x" +
                                std::to_string(raster.height_px) + " is empty or too large");
  }
  const std::size_t n = static_cast<std::size_t>(raster.width_px) * static_cast<std::size_t>(raster.height_px);
  if (raster.cells.size() != n) {
    throw std::invalid_argument("map raster: " + std::to_string(raster.cells.size()) + " cells for a " +
                                std::to_string(raster.width_px) + "x" + std::to_string(raster.height_px) +
                                " raster");
  }
  if (!raster.state.empty() && raster.state.size() != n) {
    throw std::invalid_argument("map raster: state has " + std::to_string(raster.state.size()) +
                                " entries, cells has " + std::to_string(n));
  }
  if (!std::isfinite(raster.resolution_m) || raster.resolution_m <= 0.0 || !std::isfinite(raster.origin_x_m) ||
      !std::isfinite(raster.origin_y_m)) {
    throw std::invalid_argument("map raster: resolution must be positive and origin finite");
  }
}

// Shortest text that reads back to the same double.
std::string format_double(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  std::string text(buffer.data(), result.ptr);
  if (text.find_first_of(".en") == std::string::npos) text += ".0";
  return text;
}

// Writes to a temporary name and renames, so a reader never sees half a file
// (the daemon may re-export while a viewer polls the directory).
template <typename Writer>
void write_atomically(const fs::path& path, Writer&& writer) {
  const fs::path tmp = fs::path(path).concat(".tmp");
  writer(tmp.string());
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(path.string(), "cannot rename temporary file into place: " + ec.message());
  }
}

void write_text_file(const std::string& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path, std::string("cannot open for writing: ") + std::strerror(errno));
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  out.flush();
  if (!out) throw InputError(path, "write failed");
}

// ---------------------------------------------------------------- YAML subset

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

// YAML starts a comment at a '#' that opens the line or follows whitespace.
std::string_view strip_comment(std::string_view line) {
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i] == '#' && (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) return line.substr(0, i);
  }
  return line;
}

struct YamlValue {
  std::string text;
  int line = 0;
};

class YamlReader {
 public:
  explicit YamlReader(std::string path) : path_(std::move(path)) {}

  void parse(const std::string& content) {
    static constexpr std::array<std::string_view, 7> kKnownKeys{
        "image", "mode", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"};
    int line_number = 0;
    std::size_t pos = 0;
    while (pos < content.size()) {
      const std::size_t end = std::min(content.find('\n', pos), content.size());
      const std::string_view line = trim(strip_comment(std::string_view(content).substr(pos, end - pos)));
      pos = end + 1;
      ++line_number;
      if (line.empty() || line == "---") continue;  // "---": document start some writers emit
      const auto colon = line.find(':');
      if (colon == std::string_view::npos) fail(line_number, "expected 'key: value', got '" + std::string(line) + "'");
      const std::string key(trim(line.substr(0, colon)));
      const std::string_view value = trim(line.substr(colon + 1));
      if (std::find(kKnownKeys.begin(), kKnownKeys.end(), key) == kKnownKeys.end()) {
        fail(line_number, "unknown key '" + key +
                              "' (expected image, mode, resolution, origin, negate, occupied_thresh, free_thresh)");
      }
      if (const auto it = values_.find(key); it != values_.end()) {
        fail(line_number, "duplicate key '" + key + "' (first given on line " + std::to_string(it->second.line) + ")");
      }
      if (value.empty()) fail(line_number, "key '" + key + "' has no value");
      values_[key] = YamlValue{std::string(value), line_number};
    }
  }

  [[nodiscard]] bool has(const std::string& key) const { return values_.count(key) != 0; }

  const YamlValue& require(const std::string& key) const {
    const auto it = values_.find(key);
    if (it == values_.end()) throw InputError(path_, "missing key '" + key + "'");
    return it->second;
  }

  [[nodiscard]] double number(const std::string& key) const {
    const YamlValue& v = require(key);
    return parse_number(v.text, v.line, key);
  }

  [[nodiscard]] std::string string(const std::string& key) const {
    const YamlValue& v = require(key);
    std::string_view text = v.text;
    if (text.size() >= 2 && (text.front() == '"' || text.front() == '\'')) {
      if (text.back() != text.front()) fail(v.line, "key '" + key + "': unterminated quoted string");
      text = text.substr(1, text.size() - 2);
    }
    if (text.empty()) fail(v.line, "key '" + key + "' is empty");
    return std::string(text);
  }

  // A flow sequence "[a, b, c]" of numbers.
  [[nodiscard]] std::vector<double> number_list(const std::string& key) const {
    const YamlValue& v = require(key);
    std::string_view text = v.text;
    if (text.size() < 2 || text.front() != '[' || text.back() != ']') {
      fail(v.line, "key '" + key + "': expected a list '[x, y, yaw]', got '" + v.text + "'");
    }
    text = text.substr(1, text.size() - 2);
    std::vector<double> numbers;
    while (true) {
      const auto comma = text.find(',');
      numbers.push_back(parse_number(trim(text.substr(0, comma)), v.line, key));
      if (comma == std::string_view::npos) break;
      text = text.substr(comma + 1);
    }
    return numbers;
  }

  [[noreturn]] void fail(int line, const std::string& message) const { throw InputError(path_, line, message); }

 private:
  double parse_number(std::string_view text, int line, const std::string& key) const {
    double value = 0.0;
    const char* first = text.data();
    const char* last = text.data() + text.size();
    if (!text.empty() && text.front() == '+') ++first;
    const auto result = std::from_chars(first, last, value);
    if (text.empty() || result.ec != std::errc() || result.ptr != last || !std::isfinite(value)) {
      fail(line, "key '" + key + "': malformed number '" + std::string(text) + "'");
    }
    return value;
  }

  std::string path_;
  std::map<std::string, YamlValue> values_;
};

std::string read_whole_file(const std::string& path, const char* what) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path, std::string("cannot read ") + what + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open ") + what + ": " + std::strerror(errno));
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, std::string("cannot read ") + what);
  return content;
}

// ---------------------------------------------------------------- PGM

struct PgmImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> pixels;
};

PgmImage read_pgm(const std::string& path) {
  const std::string data = read_whole_file(path, "PGM");
  if (data.size() < 2 || data[0] != 'P' || data[1] != '5') {
    throw InputError(path, "not a binary PGM (magic 'P5' expected)");
  }
  std::size_t pos = 2;
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; };
  const auto next_token = [&](const char* what) -> std::int64_t {
    // Whitespace and '#' comments (to end of line) may separate header fields.
    while (pos < data.size() && (is_space(data[pos]) || data[pos] == '#')) {
      if (data[pos] == '#') {
        while (pos < data.size() && data[pos] != '\n') ++pos;
      } else {
        ++pos;
      }
    }
    if (pos >= data.size()) throw InputError(path, std::string("truncated header (no ") + what + ")");
    std::int64_t value = 0;
    const auto result = std::from_chars(data.data() + pos, data.data() + data.size(), value);
    if (result.ec != std::errc() || (result.ptr != data.data() + data.size() && !is_space(*result.ptr))) {
      throw InputError(path, std::string("malformed header: bad ") + what);
    }
    pos = static_cast<std::size_t>(result.ptr - data.data());
    return value;
  };
  if (pos >= data.size() || !is_space(data[pos])) throw InputError(path, "not a binary PGM (magic 'P5' expected)");
  const std::int64_t width = next_token("width");
  const std::int64_t height = next_token("height");
  const std::int64_t maxval = next_token("maxval");
  if (width <= 0 || height <= 0 || width > kMaxRasterSidePx || height > kMaxRasterSidePx) {
    throw InputError(path, "unsupported size " + std::to_string(width) + "x" + std::to_string(height));
  }
  if (maxval != 255) throw InputError(path, "maxval " + std::to_string(maxval) + " unsupported (expected 255)");
  if (pos >= data.size()) throw InputError(path, "truncated: no pixel data");
  ++pos;  // exactly one whitespace byte separates the header from the pixels
  const auto expected = static_cast<std::size_t>(width * height);
  const std::size_t available = data.size() - pos;
  if (available < expected) {
    throw InputError(path, "truncated: " + std::to_string(available) + " bytes of pixel data, expected " +
                               std::to_string(expected) + " for " + std::to_string(width) + "x" +
                               std::to_string(height));
  }
  if (available > expected) {
    throw InputError(path, "size mismatch: " + std::to_string(available - expected) +
                               " bytes after the " + std::to_string(width) + "x" + std::to_string(height) +
                               " pixel data");
  }
  PgmImage image;
  image.width_px = static_cast<int>(width);
  image.height_px = static_cast<int>(height);
  image.pixels.assign(data.begin() + static_cast<std::ptrdiff_t>(pos), data.end());
  return image;
}

}  // namespace

int map_png_pixels_per_cell(int width_cells, int height_cells) {
  const int long_side = std::max({width_cells, height_cells, 1});
  return std::clamp((kMapPngMinLongSidePx + long_side - 1) / long_side, 1, kMapPngMaxPixelsPerCell);
}

MapRaster rasterize(const TraversabilityMap& map, int margin_cells) {
  if (margin_cells < 0) throw std::invalid_argument("rasterize: margin_cells must be >= 0");
  const MapBounds bounds = map.bounds();
  std::int64_t min_ix = 0, min_iy = 0, width = 0, height = 0;
  if (bounds.empty()) {
    width = height = std::max<std::int64_t>(1, 2 * static_cast<std::int64_t>(margin_cells));
    min_ix = min_iy = -static_cast<std::int64_t>(margin_cells);
  } else {
    min_ix = static_cast<std::int64_t>(bounds.min_ix) - margin_cells;
    min_iy = static_cast<std::int64_t>(bounds.min_iy) - margin_cells;
    width = static_cast<std::int64_t>(bounds.max_ix) - bounds.min_ix + 1 + 2 * static_cast<std::int64_t>(margin_cells);
    height = static_cast<std::int64_t>(bounds.max_iy) - bounds.min_iy + 1 + 2 * static_cast<std::int64_t>(margin_cells);
  }
  if (width > kMaxRasterSidePx || height > kMaxRasterSidePx) {
    throw std::invalid_argument("rasterize: map of " + std::to_string(width) + "x" + std::to_string(height) +
                                " cells is too large to export");
  }
  MapRaster raster;
  raster.width_px = static_cast<int>(width);
  raster.height_px = static_cast<int>(height);
  raster.resolution_m = map.cell_m();
  raster.origin_x_m = static_cast<double>(min_ix) * map.cell_m();
  raster.origin_y_m = static_cast<double>(min_iy) * map.cell_m();
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  raster.cells.assign(n, kMapUnknown);
  raster.state.assign(n, static_cast<std::uint8_t>(CellState::kUnobserved));
  raster.height_m.assign(n, std::numeric_limits<float>::quiet_NaN());
  if (bounds.empty()) return raster;
  const std::int64_t top_iy = min_iy + height - 1;
  for (int row = 0; row < raster.height_px; ++row) {
    const auto iy = static_cast<std::int32_t>(top_iy - row);
    for (int column = 0; column < raster.width_px; ++column) {
      const auto ix = static_cast<std::int32_t>(min_ix + column);
      const MapCell* cell = map.find(ix, iy);
      const CellState state = map.state_of(cell);
      const std::size_t i = raster.index(column, row);
      raster.cells[i] = cell_value(state);
      raster.state[i] = static_cast<std::uint8_t>(state);
      if (cell != nullptr && cell->height_samples > 0) raster.height_m[i] = cell->height_m;
    }
  }
  return raster;
}

MapPicture map_picture_of(const MapRaster& raster, const MapOverlay& overlay) {
  check_raster(raster);
  MapPicture picture;
  picture.width_cells = raster.width_px;
  picture.height_cells = raster.height_px;
  picture.top_row_first = true;
  picture.cell_m = raster.resolution_m;
  picture.origin_x_m = raster.origin_x_m;
  picture.origin_y_m = raster.origin_y_m;
  picture.states = raster.state;
  if (picture.states.empty()) {
    picture.states.reserve(raster.cells.size());
    for (const std::uint8_t value : raster.cells) picture.states.push_back(static_cast<std::uint8_t>(state_from_value(value)));
  }
  picture.robot = overlay.robot;
  picture.path_m = overlay.path_m;
  picture.degraded_reasons = overlay.degraded_reasons;
  return picture;
}

void write_map(const MapRaster& raster, const std::string& out_dir, const std::string& basename,
               const MapOverlay& overlay) {
  check_raster(raster);
  if (basename.empty() || basename.find('/') != std::string::npos) {
    throw std::invalid_argument("write_map: basename '" + basename + "' must be a plain file name");
  }
  const fs::path dir(out_dir.empty() ? std::string(".") : out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw InputError(dir.string(), "cannot create output directory" + (ec ? ": " + ec.message() : std::string()));
  }

  const fs::path pgm_path = dir / (basename + ".pgm");
  write_atomically(pgm_path, [&](const std::string& path) {
    std::string content = "P5\n" + std::to_string(raster.width_px) + " " + std::to_string(raster.height_px) + "\n255\n";
    content.append(reinterpret_cast<const char*>(raster.cells.data()), raster.cells.size());
    write_text_file(path, content);
  });

  const fs::path png_path = dir / (basename + ".png");
  const RgbImage picture = render_map_picture(map_picture_of(raster, overlay));
  write_atomically(png_path, [&](const std::string& path) {
    write_png_rgb8(path, picture.width_px, picture.height_px, picture.rgb.data());
  });

  // Last, so a reader that finds the YAML also finds the image it names.
  const fs::path yaml_path = dir / (basename + ".yaml");
  write_atomically(yaml_path, [&](const std::string& path) {
    const std::string yaml = "image: " + basename + ".pgm\n" +
                             "mode: trinary\n"
                             "resolution: " + format_double(raster.resolution_m) + "\n" +
                             "origin: [" + format_double(raster.origin_x_m) + ", " +
                             format_double(raster.origin_y_m) + ", 0.0]\n" +
                             "negate: 0\n"
                             "occupied_thresh: " + format_double(kOccupiedThresh) + "\n" +
                             "free_thresh: " + format_double(kFreeThresh) + "\n";
    write_text_file(path, yaml);
  });
}

MapRaster read_map(const std::string& yaml_path) {
  YamlReader yaml(yaml_path);
  yaml.parse(read_whole_file(yaml_path, "map YAML"));

  if (yaml.has("mode")) {
    const std::string mode = yaml.string("mode");
    if (mode != "trinary") {
      yaml.fail(yaml.require("mode").line, "mode '" + mode + "' unsupported (only trinary)");
    }
  }
  const double resolution = yaml.number("resolution");
  if (resolution <= 0.0) yaml.fail(yaml.require("resolution").line, "key 'resolution' must be > 0");

  const std::vector<double> origin = yaml.number_list("origin");
  const int origin_line = yaml.require("origin").line;
  if (origin.size() != 3) {
    yaml.fail(origin_line, "key 'origin': expected 3 numbers [x, y, yaw], got " + std::to_string(origin.size()));
  }
  if (origin[2] != 0.0) {
    yaml.fail(origin_line, "key 'origin': rotated maps (yaw " + format_double(origin[2]) + ") are not supported");
  }

  const double negate = yaml.number("negate");
  if (negate != 0.0 && negate != 1.0) yaml.fail(yaml.require("negate").line, "key 'negate' must be 0 or 1");
  const double occupied_thresh = yaml.number("occupied_thresh");
  const double free_thresh = yaml.number("free_thresh");
  if (!(free_thresh >= 0.0 && free_thresh < occupied_thresh && occupied_thresh <= 1.0)) {
    yaml.fail(yaml.require("free_thresh").line,
              "thresholds must satisfy 0 <= free_thresh < occupied_thresh <= 1");
  }

  fs::path image_path(yaml.string("image"));
  if (image_path.is_relative()) image_path = fs::path(yaml_path).parent_path() / image_path;
  const PgmImage pgm = read_pgm(image_path.string());

  MapRaster raster;
  raster.width_px = pgm.width_px;
  raster.height_px = pgm.height_px;
  raster.resolution_m = resolution;
  raster.origin_x_m = origin[0];
  raster.origin_y_m = origin[1];
  raster.cells.resize(pgm.pixels.size());
  raster.state.resize(pgm.pixels.size());
  for (std::size_t i = 0; i < pgm.pixels.size(); ++i) {
    // map_server: occupancy from brightness, then the two thresholds.
    const double pixel = pgm.pixels[i];
    const double occupancy = negate != 0.0 ? pixel / 255.0 : (255.0 - pixel) / 255.0;
    std::uint8_t value = kMapUnknown;
    if (occupancy > occupied_thresh) {
      value = kMapNonTraversable;
    } else if (occupancy < free_thresh) {
      value = kMapTraversable;
    }
    raster.cells[i] = value;
    raster.state[i] = static_cast<std::uint8_t>(state_from_value(value));
  }
  return raster;
}

}  // namespace travd
