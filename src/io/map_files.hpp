// Export and import of 2D traversability maps in the ROS map_server format.
//
// Purpose: turn a fused TraversabilityMap into a raster that ROS tools (and
// our own scorer) can read, and read such rasters back, e.g. a simulator's
// ground truth.
//
// Files written by write_map(out_dir, basename):
//   basename.yaml  map_server metadata: image, mode: trinary, resolution,
//                  origin: [x, y, 0.0], negate: 0, occupied_thresh: 0.65,
//                  free_thresh: 0.196
//   basename.pgm   binary P5, maxval 255, one byte per cell (see MapRaster)
//   basename.png   the picture for people (io/map_picture.hpp): the cells
//                  in the paper's Fig. 2 colours, green traversable, red
//                  non-traversable, yellow unknown, dark grey unobserved,
//                  each a square of map_png_pixels_per_cell() pixels
//                  (nearest neighbour), as one pixel per 4 cm cell is too
//                  small to look at; the overlay's robot, path and degraded
//                  banner; a legend and scale bar below. The PGM + YAML pair
//                  is the machine-readable map.
//
// Contract: every file problem (cannot create, cannot write, malformed YAML,
// malformed PGM) throws InputError naming the file (and the line, for YAML).
// A raster whose sizes are inconsistent is a caller error
// (std::invalid_argument).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fuse/traversability_map.hpp"
#include "io/map_picture.hpp"

namespace travd {

// Cell values of MapRaster::cells, the map_server trinary convention with
// negate 0 (occupancy = (255 - value) / 255).
inline constexpr std::uint8_t kMapNonTraversable = 0;
inline constexpr std::uint8_t kMapTraversable = 254;
inline constexpr std::uint8_t kMapUnknown = 205;

struct MapRaster {
  int width_px = 0;
  int height_px = 0;
  double resolution_m = 0.0;
  // World position of the lower-left corner of the lower-left cell (ROS origin).
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  // Row-major, row 0 = TOP (max y), as in the image file. Values are
  // kMapNonTraversable, kMapTraversable or kMapUnknown.
  std::vector<std::uint8_t> cells;
  // Parallel to cells: static_cast<std::uint8_t>(CellState). Keeps "never
  // observed" apart from "observed but undecided", which the PGM cannot; a
  // raster read from files has kUnknown wherever cells is kMapUnknown.
  std::vector<std::uint8_t> state;
  // Parallel to cells: the cell's fused height (MapCell::height_m), NaN where
  // it has none; empty in a raster read from files (map_server has no heights).
  std::vector<float> height_m;

  [[nodiscard]] std::size_t index(int column, int row) const {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(width_px) +
           static_cast<std::size_t>(column);
  }
};

// Covers map.bounds() plus margin_cells unobserved cells on every side. Raster
// column c, row r holds map cell (min_ix - margin + c, max_iy + margin - r);
// map cell (ix, iy) spans [ix * cell_m, (ix + 1) * cell_m) in x (same in y), so
// origin = ((min_ix - margin) * cell_m, (min_iy - margin) * cell_m). An empty
// map gives a (2 * margin) square (at least 1x1) of unobserved cells around
// the world origin. margin_cells < 0 throws std::invalid_argument.
MapRaster rasterize(const TraversabilityMap& map, int margin_cells = 2);

// Scale of basename.png: the smallest whole number of pixels per cell that
// makes its long side at least kMapPngMinLongSidePx, but at most
// kMapPngMaxPixelsPerCell (a small map stays small) and at least 1 (a large
// map stays one pixel per cell).
inline constexpr int kMapPngMinLongSidePx = 800;
inline constexpr int kMapPngMaxPixelsPerCell = 8;
[[nodiscard]] int map_png_pixels_per_cell(int width_cells, int height_cells);

// What basename.png draws over the cells (map frame, metres).
struct MapOverlay {
  std::optional<PlanarPose> robot;
  std::vector<std::array<double, 2>> path_m;  // oldest first
  std::vector<std::string> degraded_reasons;
};

// The raster with an overlay, as io/map_picture.hpp draws it.
[[nodiscard]] MapPicture map_picture_of(const MapRaster& raster, const MapOverlay& overlay = {});

// Writes basename.{yaml,pgm,png} into out_dir, creating it when missing.
void write_map(const MapRaster& raster, const std::string& out_dir, const std::string& basename = "map",
               const MapOverlay& overlay = {});

// Reads a map_server YAML (the subset write_map produces: "key: value" lines,
// '#' comments; mode may be omitted and then means trinary) and the PGM it
// names (relative to the YAML's directory unless absolute). Each pixel is
// classified with the file's negate, occupied_thresh and free_thresh exactly
// as map_server does, so cells always holds the three values above. Only
// trinary mode and a zero origin yaw are supported; anything else is refused.
MapRaster read_map(const std::string& yaml_path);

}  // namespace travd
