// Checks of camera images before anything allocates or decodes them. ROS-free, so the BEV and
// costmap nodelets and the fuzz targets share them. Sizes are computed in 64 bits: a message's
// width * channels can overflow 32 bits (1431655766 px of bgr8 wraps to 2 bytes per row).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace sterling {
namespace core {

/// What a compressed image's header says, read without decoding it.
struct CompressedImageInfo {
  std::string format;  ///< "jpeg" or "png"
  int width = 0;       ///< px
  int height = 0;      ///< px
};

/// Reads format and size of a JPEG (SOF marker) or PNG (IHDR) and checks that the data is complete
/// (JPEG ends with the EOI marker, PNG with the IEND chunk): libjpeg pads a truncated JPEG with grey
/// and decodes it "successfully". Returns false with `error` set otherwise. Never throws.
bool inspectCompressedImage(const std::uint8_t* data, std::size_t size, CompressedImageInfo& info, std::string& error);

/// A raw image's layout: step >= width * channels, data holds step * height bytes, and width *
/// height <= max_pixels (all in 64 bits). Returns false with `error` set otherwise. Never throws.
bool checkRawImageLayout(std::uint64_t width, std::uint64_t height, std::uint64_t step, std::uint64_t channels,
                         std::uint64_t data_size, std::uint64_t max_pixels, std::string& error);

}  // namespace core
}  // namespace sterling
