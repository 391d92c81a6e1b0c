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

/// The BEV nodelet's ~max_image_pixels default, and `extract`'s limit: 4096 x 4096 px.
constexpr std::uint64_t kDefaultMaxImagePixels = 16777216;

/// Channels of a raw camera-image encoding that the BEV nodelet and `extract` take (bgr8, rgb8,
/// mono8, bgra8, rgba8: 8 bits per channel; mono8 is used as grey in three channels, alpha is
/// dropped); 0 for any other (16UC1 depth, Bayer, 16-bit colour, ...).
int cameraEncodingChannels(const std::string& encoding);
/// The list of those encodings, for error messages: "bgr8, rgb8, mono8, bgra8, rgba8".
const char* acceptedCameraEncodings();

/// A raw image's layout: step >= width * channels, data holds step * height bytes, and width *
/// height <= max_pixels (all in 64 bits). Returns false with `error` set otherwise. Never throws.
bool checkRawImageLayout(std::uint64_t width, std::uint64_t height, std::uint64_t step, std::uint64_t channels,
                         std::uint64_t data_size, std::uint64_t max_pixels, std::string& error);

}  // namespace core
}  // namespace sterling
