#include "vilc/sim/texture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/sim/random.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

constexpr int kMinTextureSize = 16;
constexpr int kMaxTextureSize = 8192;
// Contrast stretch of the noise texture: standard deviation 0.22 around 0.5
// after the stretch, and the floor of the standard deviation it divides by.
constexpr double kNoiseContrast = 0.22;
constexpr double kMinNoiseStddev = 1e-6;

using Random = DeterministicRandom;

cv::Scalar RandomColour(Random& random) {
  return {random.Uniform(0, 255), random.Uniform(0, 255), random.Uniform(0, 255)};
}

// Value noise: octave k is a (4 * 2^k + 1)^2 grid of uniform values,
// upsampled bicubically to the texture size, weighted by 0.6^k. Coarse
// octaves give large shading variations, fine ones texel-level detail, so
// SIFT finds blobs at every scale. The sum is normalised to [0, 1].
cv::Mat ValueNoise(Random& random, int width, int height) {
  cv::Mat sum = cv::Mat::zeros(height, width, CV_32FC1);
  double amplitude = 1.0;
  double total = 0.0;
  for (int cells = 4; cells <= std::max(width, height) / 2; cells *= 2) {
    cv::Mat grid(cells + 1, cells + 1, CV_32FC1);
    for (int r = 0; r < grid.rows; ++r) {
      for (int c = 0; c < grid.cols; ++c) {
        grid.at<float>(r, c) = static_cast<float>(random.Uniform());
      }
    }
    cv::Mat up;
    cv::resize(grid, up, cv::Size(width, height), 0, 0, cv::INTER_CUBIC);
    sum += up * amplitude;
    total += amplitude;
    amplitude *= 0.6;
  }
  sum /= total;
  // Stretch contrast around the mean: the sum of many octaves is narrow.
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(sum, mean, stddev);
  sum = (sum - mean[0]) * (kNoiseContrast / std::max(stddev[0], kMinNoiseStddev)) + 0.5;
  return cv::min(cv::max(sum, 0.0), 1.0);
}

cv::Mat NoiseImage(Random& random, int width, int height) {
  std::vector<cv::Mat> channels;
  // A base colour per texture keeps surfaces distinguishable; the three
  // channels share one luminance field plus a weaker independent one each.
  const cv::Mat luminance = ValueNoise(random, width, height);
  for (int c = 0; c < 3; ++c) {
    const double base = random.Uniform(60, 200);
    const cv::Mat own = ValueNoise(random, width, height);
    cv::Mat channel = base + (luminance - 0.5) * 180.0 + (own - 0.5) * 60.0;
    cv::Mat bytes;
    channel.convertTo(bytes, CV_8UC1);
    channels.push_back(bytes);
  }
  cv::Mat image;
  cv::merge(channels, image);
  return image;
}

void DrawShapes(Random& random, cv::Mat& image, int count) {
  const int size = std::min(image.cols, image.rows);
  for (int i = 0; i < count; ++i) {
    const cv::Point centre(random.Int(0, image.cols - 1), random.Int(0, image.rows - 1));
    const int extent = std::max(2, static_cast<int>(size * std::pow(random.Uniform(), 2.0) * 0.08));
    const cv::Scalar colour = RandomColour(random);
    switch (random.Int(0, 3)) {
      case 0:
        cv::circle(image, centre, extent, colour, cv::FILLED, cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(image, centre - cv::Point(extent, extent / 2),
                      centre + cv::Point(extent, extent / 2), colour, cv::FILLED, cv::LINE_AA);
        break;
      case 2: {
        std::vector<cv::Point> polygon;
        const int corners = random.Int(3, 6);
        polygon.reserve(static_cast<size_t>(corners));
        for (int k = 0; k < corners; ++k) {
          polygon.emplace_back(centre.x + random.Int(-extent, extent),
                               centre.y + random.Int(-extent, extent));
        }
        cv::fillPoly(image, std::vector<std::vector<cv::Point>>{polygon}, colour, cv::LINE_AA);
        break;
      }
      default:
        cv::line(
            image, centre,
            centre + cv::Point(random.Int(-extent, extent) * 2, random.Int(-extent, extent) * 2),
            colour, random.Int(1, std::max(1, extent / 6)), cv::LINE_AA);
        break;
    }
  }
}

// One printed label: a white card with a border, a few lines of text, a bar
// code and either a small checker or a random binary grid (QR-like).
void DrawLabel(Random& random, cv::Mat& image, double scale) {
  const int w = static_cast<int>(random.Uniform(120, 260) * scale);
  const int h = static_cast<int>(random.Uniform(70, 150) * scale);
  const int x0 = random.Int(-w / 4, image.cols - 3 * w / 4);
  const int y0 = random.Int(-h / 4, image.rows - 3 * h / 4);
  const cv::Rect card(x0, y0, w, h);
  const cv::Scalar paper(random.Uniform(215, 250), random.Uniform(215, 250),
                         random.Uniform(200, 245));
  const cv::Scalar ink(random.Uniform(0, 60), random.Uniform(0, 60), random.Uniform(0, 90));
  cv::rectangle(image, card, paper, cv::FILLED);
  cv::rectangle(image, card, ink, std::max(1, static_cast<int>(2 * scale)));
  static constexpr std::array<const char*, 8> kWords = {"LOT", "PART", "ABB",  "IRB",
                                                        "REF", "QTY",  "CELL", "BATCH"};
  const double font = 0.45 * scale;
  const int lines = random.Int(1, 3);
  for (int k = 0; k < lines; ++k) {
    const std::string text =
        std::string(
            kWords.at(static_cast<size_t>(random.Int(0, static_cast<int>(kWords.size()) - 1)))) +
        " " + std::to_string(random.Int(100, 99999));
    cv::putText(
        image, text,
        cv::Point(x0 + static_cast<int>(8 * scale), y0 + static_cast<int>((20 + 18 * k) * scale)),
        cv::FONT_HERSHEY_SIMPLEX, font, ink, std::max(1, static_cast<int>(scale)), cv::LINE_AA);
  }
  // Bar code along the bottom.
  int x = x0 + static_cast<int>(8 * scale);
  const int bar_top = y0 + h - static_cast<int>(30 * scale);
  const int bar_bottom = y0 + h - static_cast<int>(8 * scale);
  const int bar_end = x0 + w / 2;
  while (x < bar_end) {
    const int bar = std::max(1, static_cast<int>(random.Int(1, 4) * scale));
    if (random.Uniform() < 0.55) {
      cv::rectangle(image, cv::Point(x, bar_top), cv::Point(x + bar - 1, bar_bottom), ink,
                    cv::FILLED);
    }
    x += bar;
  }
  // Checker or binary grid at the right.
  const int cells = random.Int(4, 7);
  const int cell = std::max(2, static_cast<int>(std::min(w / 3, h - 16) / cells));
  const int gx = x0 + w - cells * cell - static_cast<int>(8 * scale);
  const int gy = y0 + h - cells * cell - static_cast<int>(8 * scale);
  const bool checker = random.Uniform() < 0.4;
  for (int r = 0; r < cells; ++r) {
    for (int c = 0; c < cells; ++c) {
      const bool dark = checker ? ((r + c) % 2 == 1) : (random.Uniform() < 0.5);
      if (dark) {
        cv::rectangle(image, cv::Rect(gx + c * cell, gy + r * cell, cell, cell), ink, cv::FILLED);
      }
    }
  }
}

}  // namespace

const char* TextureKindName(TextureKind kind) {
  switch (kind) {
    case TextureKind::kNoise:
      return "noise";
    case TextureKind::kMixed:
      return "mixed";
    case TextureKind::kLabels:
      return "labels";
    case TextureKind::kCheckerboard:
      return "checkerboard";
  }
  return "unknown";
}

StatusOr<TextureKind> ParseTextureKind(const std::string& name) {
  for (TextureKind kind : {TextureKind::kNoise, TextureKind::kMixed, TextureKind::kLabels,
                           TextureKind::kCheckerboard}) {
    if (name == TextureKindName(kind)) {
      return kind;
    }
  }
  return InvalidArgument("unknown texture kind '{}' (use noise, mixed, labels or checkerboard)",
                         name);
}

Status ProceduralTextureOptions::Validate() const {
  if (width < kMinTextureSize || height < kMinTextureSize || width > kMaxTextureSize ||
      height > kMaxTextureSize) {
    return InvalidArgument("texture width x height {}x{} is outside [{}, {}]", width, height,
                           kMinTextureSize, kMaxTextureSize);
  }
  if (kind == TextureKind::kCheckerboard) {
    if (squares_x < 4 || squares_y < 4) {
      return InvalidArgument(
          "a checkerboard needs squares_x x squares_y of at least 4x4, got {}x{}", squares_x,
          squares_y);
    }
    if (width % squares_x != 0 || height % squares_y != 0 ||
        width / squares_x != height / squares_y) {
      return InvalidArgument(
          "checkerboard width x height {}x{} must be divisible into squares_x x squares_y {}x{} "
          "square squares",
          width, height, squares_x, squares_y);
    }
  }
  return Status::Ok();
}

cv::Mat CheckerboardTexture(int squares_x, int squares_y, int square_texels) {
  VILC_CHECK(squares_x >= 4 && squares_y >= 4 && square_texels >= 1, "bad checkerboard {}x{}x{}",
             squares_x, squares_y, square_texels);
  cv::Mat image(squares_y * square_texels, squares_x * square_texels, CV_8UC3,
                cv::Scalar(255, 255, 255));
  for (int j = 1; j < squares_y - 1; ++j) {
    for (int i = 1; i < squares_x - 1; ++i) {
      if ((i + j) % 2 == 1) {
        image(cv::Rect(i * square_texels, j * square_texels, square_texels, square_texels))
            .setTo(cv::Scalar(0, 0, 0));
      }
    }
  }
  return image;
}

cv::Mat GenerateTexture(const ProceduralTextureOptions& options) {
  const Status valid = options.Validate();
  VILC_CHECK(valid.ok(), "{}", valid.message());
  if (options.kind == TextureKind::kCheckerboard) {
    return CheckerboardTexture(options.squares_x, options.squares_y,
                               options.width / options.squares_x);
  }
  Random random(options.seed);
  const int w = options.width;
  const int h = options.height;
  // Labels and shapes are sized relative to a 1024-texel texture.
  const double scale = std::max(w, h) / 1024.0;
  const double area = static_cast<double>(w) * h / (1024.0 * 1024.0);
  cv::Mat image;
  switch (options.kind) {
    case TextureKind::kNoise:
      image = NoiseImage(random, w, h);
      break;
    case TextureKind::kMixed:
      image = NoiseImage(random, w, h);
      DrawShapes(random, image, static_cast<int>(260 * area));
      for (int k = 0; k < static_cast<int>(10 * area); ++k) {
        DrawLabel(random, image, scale * random.Uniform(0.6, 1.4));
      }
      break;
    case TextureKind::kLabels: {
      image = cv::Mat(h, w, CV_8UC3, cv::Scalar(170, 165, 150));
      DrawShapes(random, image, static_cast<int>(40 * area));
      for (int k = 0; k < static_cast<int>(40 * area); ++k) {
        DrawLabel(random, image, scale * random.Uniform(0.5, 1.5));
      }
      break;
    }
    case TextureKind::kCheckerboard:
      break;
  }
  return image;
}

namespace {

// The cache file of `o`: every option that changes the image, and the version.
std::string TextureCacheFile(const std::string& dir, const ProceduralTextureOptions& o) {
  return fmt::format("{}/{}-{}-{}x{}-{}x{}-v{}.png", dir, TextureKindName(o.kind), o.seed, o.width,
                     o.height, o.squares_x, o.squares_y, kTextureGeneratorVersion);
}

// The cached texture of `o` (RGB), empty when the file is missing, unreadable
// or not of the size the options give.
cv::Mat ReadCachedTexture(const std::string& path, const ProceduralTextureOptions& o) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return {};
  }
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (bgr.empty() || bgr.type() != CV_8UC3 || bgr.cols != o.width || bgr.rows != o.height) {
    return {};
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

// Stores `rgb` as a PNG (BGR on disk, as image viewers expect); failures only
// cost the next process the generation.
void WriteCachedTexture(const std::string& path, const cv::Mat& rgb) {
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uchar> png;
  // Level 1: noise hardly compresses, and reading back is what counts.
  if (!cv::imencode(".png", bgr, png, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
    return;
  }
  (void)WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

}  // namespace

std::string TextureCacheDir() {
  const char* vilc_dir = std::getenv("VILC_CACHE_DIR");
  if (vilc_dir != nullptr && *vilc_dir != '\0') {
    return std::string(vilc_dir) == "off" ? "" : std::string(vilc_dir) + "/textures";
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0') {
    return std::string(xdg) + "/vilc/textures";
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    return std::string(home) + "/.cache/vilc/textures";
  }
  return "";
}

cv::Mat CachedTexture(const ProceduralTextureOptions& options) {
  const std::string dir = TextureCacheDir();
  if (dir.empty() || options.kind == TextureKind::kCheckerboard) {
    return GenerateTexture(options);  // a checkerboard is drawn faster than read
  }
  const std::string path = TextureCacheFile(dir, options);
  if (cv::Mat cached = ReadCachedTexture(path, options); !cached.empty()) {
    return cached;
  }
  cv::Mat texture = GenerateTexture(options);
  WriteCachedTexture(path, texture);
  return texture;
}

}  // namespace vilc
