#pragma once

// Procedural textures for the simulated cell: feature-rich, deterministic
// images for SIFT (thesis 4.1.4). Every texture is a pure function of its
// options: the same seed gives a bit-identical image on every run, because
// the random numbers come from std::mt19937_64 (whose output sequence the C++
// standard fixes) turned into numbers by our own code, not by the
// implementation-defined std::*_distribution classes.
//
// Kinds:
//   noise         multi-scale value noise (octaves of bicubically upsampled
//                 random grids, amplitude 0.6^k), a different field per channel
//   mixed         noise + random filled shapes (circles, rectangles, polygons,
//                 strokes) + printed labels; the default, richest in corners
//   labels        a light background covered with printed-label patterns:
//                 text lines, bar codes, small checker and binary-grid patches
//   checkerboard  black and white squares with a one-square white margin, for
//                 calibration-style tests (see CheckerboardTexture)
//
// Images are cv::Mat CV_8UC3 in RGB channel order (OpenGL's order), row 0 at
// the top of the image.

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "vilc/util/status.h"

namespace vilc {

enum class TextureKind { kNoise, kMixed, kLabels, kCheckerboard };

// "noise", "mixed", "labels", "checkerboard".
const char* TextureKindName(TextureKind kind);
StatusOr<TextureKind> ParseTextureKind(const std::string& name);

struct ProceduralTextureOptions {
  TextureKind kind = TextureKind::kMixed;
  uint64_t seed = 0;
  int width = 1024;  // texels
  int height = 1024;
  // checkerboard only: squares along x and y, including the one-square white
  // margin on every side (so squares_x - 3 inner corners along x).
  int squares_x = 12;
  int squares_y = 10;

  // Sizes between 16 and 8192 texels; a checkerboard needs at least 4x4
  // squares and a size divisible by the square count.
  Status Validate() const;
};

// Generates the texture. VILC_CHECK on invalid options (call Validate first).
cv::Mat GenerateTexture(const ProceduralTextureOptions& options);

// The version of GenerateTexture's output that cached textures are keyed on.
// Any change to what GenerateTexture returns must increase it (texture_test
// checks digests of its output, so a change fails there first).
inline constexpr int kTextureGeneratorVersion = 1;

// Where generated textures are kept between processes: $VILC_CACHE_DIR/
// textures, else $XDG_CACHE_HOME/vilc/textures, else ~/.cache/vilc/textures;
// empty (no cache) when VILC_CACHE_DIR is "off" or no directory is known.
std::string TextureCacheDir();

// GenerateTexture through the cache: a texture generated once (seconds for
// the thesis cell's 2048^2 surfaces) is read back from a lossless PNG named
// by its options and kTextureGeneratorVersion in later processes. A missing,
// unreadable or mismatched file is generated again and replaced (written
// atomically); a cache that cannot be written is skipped.
cv::Mat CachedTexture(const ProceduralTextureOptions& options);

// squares_x x squares_y squares of square_texels each. The outer ring of
// squares is white (the quiet zone cv::findChessboardCorners needs); inside,
// square (i, j) is black when i + j is odd. Inner corners lie exactly on texel
// boundaries, at texel coordinates (i * square_texels, j * square_texels) for
// i in [2, squares_x - 2], j in [2, squares_y - 2].
cv::Mat CheckerboardTexture(int squares_x, int squares_y, int square_texels);

}  // namespace vilc
