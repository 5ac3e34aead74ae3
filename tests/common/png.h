// A minimal PNG reader for tests of rendered plots: checks the signature,
// reads IHDR, inflates the IDAT stream with zlib and undoes the scanline
// filters (PNG spec §9) for 8-bit greyscale, RGB, palette, grey+alpha and
// RGBA images without interlacing (what gnuplot's pngcairo writes), so a
// test can count the distinct colours actually drawn.
#pragma once

#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace nsfg::testing {

struct PngImage {
  std::string error;  // empty when decoded
  int width = 0, height = 0;
  int colour_type = -1, bit_depth = 0;
  // Pixels as 0xRRGGBBAA (palette and greyscale expanded).
  std::vector<std::uint32_t> pixels;

  int DistinctColours() const {
    return static_cast<int>(std::set<std::uint32_t>(pixels.begin(), pixels.end()).size());
  }
  // Fraction of pixels that differ from the most common colour (the background).
  double NonBackgroundFraction() const {
    std::map<std::uint32_t, int> counts;
    int most = 0;
    for (std::uint32_t p : pixels) most = std::max(most, ++counts[p]);
    return pixels.empty() ? 0.0 : 1.0 - double(most) / pixels.size();
  }
};

inline std::uint32_t BigEndian32(const unsigned char* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) |
         p[3];
}

inline PngImage ReadPng(const std::string& path) {
  PngImage img;
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 8 ||
      std::string(bytes, 0, 8) != std::string(reinterpret_cast<const char*>(kSignature), 8)) {
    img.error = path + ": no PNG signature";
    return img;
  }
  std::string idat;
  std::vector<std::uint32_t> palette;
  int interlace = 0;
  for (std::size_t pos = 8; pos + 12 <= bytes.size();) {
    const std::uint32_t length = BigEndian32(b + pos);
    const std::string type(bytes, pos + 4, 4);
    if (pos + 12 + length > bytes.size()) {
      img.error = path + ": truncated chunk " + type;
      return img;
    }
    const unsigned char* data = b + pos + 8;
    if (type == "IHDR") {
      img.width = static_cast<int>(BigEndian32(data));
      img.height = static_cast<int>(BigEndian32(data + 4));
      img.bit_depth = data[8];
      img.colour_type = data[9];
      interlace = data[12];
    } else if (type == "PLTE") {
      for (std::uint32_t i = 0; i + 2 < length; i += 3)
        palette.push_back((std::uint32_t(data[i]) << 24) | (std::uint32_t(data[i + 1]) << 16) |
                          (std::uint32_t(data[i + 2]) << 8) | 0xFF);
    } else if (type == "IDAT") {
      idat.append(reinterpret_cast<const char*>(data), length);
    } else if (type == "IEND") {
      break;
    }
    pos += 12 + length;
  }
  const int channels_of[7] = {1, 0, 3, 1, 2, 0, 4};
  if (img.width <= 0 || img.height <= 0 || img.bit_depth != 8 || img.colour_type < 0 ||
      img.colour_type > 6 || channels_of[img.colour_type] == 0 || interlace != 0) {
    img.error = path + ": unsupported PNG (depth " + std::to_string(img.bit_depth) +
                ", colour type " + std::to_string(img.colour_type) + ", interlace " +
                std::to_string(interlace) + ")";
    return img;
  }
  const int channels = channels_of[img.colour_type];
  const std::size_t stride = std::size_t(img.width) * channels;
  std::vector<unsigned char> raw((stride + 1) * img.height);
  uLongf raw_size = raw.size();
  if (uncompress(raw.data(), &raw_size, reinterpret_cast<const Bytef*>(idat.data()), idat.size()) !=
          Z_OK ||
      raw_size != raw.size()) {
    img.error = path + ": IDAT does not inflate to " + std::to_string(raw.size()) + " bytes";
    return img;
  }
  std::vector<unsigned char> prev(stride, 0), line(stride);
  img.pixels.reserve(std::size_t(img.width) * img.height);
  for (int y = 0; y < img.height; ++y) {
    const unsigned char* row = raw.data() + y * (stride + 1);
    const int filter = row[0];
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= std::size_t(channels) ? line[i - channels] : 0;
      const int up = prev[i];
      const int c = i >= std::size_t(channels) ? prev[i - channels] : 0;
      int predictor = 0;
      switch (filter) {
        case 0:
          predictor = 0;
          break;
        case 1:
          predictor = a;
          break;
        case 2:
          predictor = up;
          break;
        case 3:
          predictor = (a + up) / 2;
          break;
        case 4: {
          const int p = a + up - c, pa = std::abs(p - a), pb = std::abs(p - up),
                    pc = std::abs(p - c);
          predictor = (pa <= pb && pa <= pc) ? a : (pb <= pc ? up : c);
          break;
        }
        default:
          img.error =
              path + ": bad filter type " + std::to_string(filter) + " in row " + std::to_string(y);
          return img;
      }
      line[i] = static_cast<unsigned char>(row[1 + i] + predictor);
    }
    for (int x = 0; x < img.width; ++x) {
      const unsigned char* p = line.data() + x * channels;
      std::uint32_t v = 0;
      switch (img.colour_type) {
        case 0:
          v = (std::uint32_t(p[0]) * 0x01010100u) | 0xFF;
          break;
        case 2:
          v = (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) |
              (std::uint32_t(p[2]) << 8) | 0xFF;
          break;
        case 3:
          v = p[0] < palette.size() ? palette[p[0]] : 0;
          break;
        case 4:
          v = (std::uint32_t(p[0]) * 0x01010100u) | p[1];
          break;
        case 6:
          v = (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) |
              (std::uint32_t(p[2]) << 8) | p[3];
          break;
      }
      img.pixels.push_back(v);
    }
    prev.swap(line);
  }
  return img;
}

}  // namespace nsfg::testing
