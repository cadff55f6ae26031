#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace pettwin::sim {

// A rendered picture: 8-bit RGB, rows top first, no padding.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3
};

// PNG encoding or decoding failed, or an image does not hold what it says.
class ImageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The PNG file of `image` (through libavcodec's PNG codec, so pictures and videos share one
// library). Throws ImageError.
std::string EncodePng(const Image& image);

// Decodes a PNG file's bytes to RGB; `name` labels errors. Throws ImageError.
Image DecodePng(const std::string& png, const std::string& name);

}  // namespace pettwin::sim
