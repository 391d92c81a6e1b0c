#include "sterling/core/image_check.hpp"

#include <cstring>

namespace sterling {
namespace core {
namespace {

std::uint32_t be16(const std::uint8_t* p) { return (static_cast<std::uint32_t>(p[0]) << 8) | p[1]; }
std::uint32_t be32(const std::uint8_t* p) { return (be16(p) << 16) | be16(p + 2); }

bool inspectJpeg(const std::uint8_t* d, std::size_t n, CompressedImageInfo& info, std::string& error) {
  info.format = "jpeg";
  // Completeness: the last marker is EOI (FF D9); some encoders pad with zero bytes after it.
  std::size_t end = n;
  while (end > 2 && d[end - 1] == 0x00) --end;
  if (end < 4 || d[end - 2] != 0xFF || d[end - 1] != 0xD9) {
    error = "JPEG data is truncated (no end-of-image marker)";
    return false;
  }
  std::size_t pos = 2;
  while (pos + 4 <= n) {
    if (d[pos] != 0xFF) {
      error = "JPEG header is corrupt (expected a marker at byte " + std::to_string(pos) + ")";
      return false;
    }
    std::uint8_t m = d[pos + 1];
    if (m == 0xFF) {  // fill byte
      ++pos;
      continue;
    }
    if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {  // markers without a length
      pos += 2;
      continue;
    }
    const std::size_t len = be16(d + pos + 2);
    if (len < 2 || pos + 2 + len > n) {
      error = "JPEG header is corrupt (a segment runs past the data)";
      return false;
    }
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (len < 8) {
        error = "JPEG frame header is too short";
        return false;
      }
      info.height = static_cast<int>(be16(d + pos + 5));
      info.width = static_cast<int>(be16(d + pos + 7));
      if (info.width == 0 || info.height == 0) {
        error = "JPEG frame header gives a zero size";
        return false;
      }
      return true;
    }
    if (m == 0xDA || m == 0xD9) break;  // scan data or end before any frame header
    pos += 2 + len;
  }
  error = "JPEG has no frame header (SOF marker)";
  return false;
}

bool inspectPng(const std::uint8_t* d, std::size_t n, CompressedImageInfo& info, std::string& error) {
  info.format = "png";
  if (n < 8 + 25 + 12 || std::memcmp(d + 12, "IHDR", 4) != 0 || be32(d + 8) != 13) {
    error = "PNG has no IHDR chunk";
    return false;
  }
  if (std::memcmp(d + n - 8, "IEND", 4) != 0) {
    error = "PNG data is truncated (no IEND chunk)";
    return false;
  }
  const std::uint32_t w = be32(d + 16), h = be32(d + 20);
  if (w == 0 || h == 0 || w > 0x7FFFFFFFu || h > 0x7FFFFFFFu) {
    error = "PNG header gives an invalid size";
    return false;
  }
  info.width = static_cast<int>(w);
  info.height = static_cast<int>(h);
  return true;
}

}  // namespace

bool inspectCompressedImage(const std::uint8_t* data, std::size_t size, CompressedImageInfo& info, std::string& error) {
  info = CompressedImageInfo{};
  static const std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (data == nullptr || size < 8) {
    error = "compressed image of " + std::to_string(size) + " bytes is too short";
    return false;
  }
  if (data[0] == 0xFF && data[1] == 0xD8) return inspectJpeg(data, size, info, error);
  if (std::memcmp(data, kPng, 8) == 0) return inspectPng(data, size, info, error);
  error = "compressed image is neither JPEG nor PNG";
  return false;
}

int cameraEncodingChannels(const std::string& encoding) {
  if (encoding == "bgr8" || encoding == "rgb8") return 3;
  if (encoding == "bgra8" || encoding == "rgba8") return 4;
  if (encoding == "mono8") return 1;
  return 0;
}

const char* acceptedCameraEncodings() { return "bgr8, rgb8, mono8, bgra8, rgba8"; }

bool checkRawImageLayout(std::uint64_t width, std::uint64_t height, std::uint64_t step, std::uint64_t channels,
                         std::uint64_t data_size, std::uint64_t max_pixels, std::string& error) {
  if (width == 0 || height == 0 || channels == 0) {
    error = "image of " + std::to_string(width) + " x " + std::to_string(height) + " px is empty";
    return false;
  }
  // Message fields (width, height, step < 2^32, a few channels) give products that fit in 64 bits; any other
  // values must not wrap around to a small product either (found by fuzzing): a product that overflows is refused.
  std::uint64_t pixels = 0, row = 0, bytes = 0;
  const bool pixels_wrap = __builtin_mul_overflow(width, height, &pixels);
  const bool row_wraps = __builtin_mul_overflow(width, channels, &row);
  const bool bytes_wrap = __builtin_mul_overflow(step, height, &bytes);
  if (pixels_wrap || pixels > max_pixels) {
    error = "image of " + std::to_string(width) + " x " + std::to_string(height) + " px is larger than the limit of " +
            std::to_string(max_pixels) + " px";
    return false;
  }
  if (row_wraps || step < row) {
    error = "row step " + std::to_string(step) + " bytes is shorter than " + std::to_string(width) + " px x " +
            std::to_string(channels) + " channels";
    return false;
  }
  if (bytes_wrap || data_size < bytes) {
    error = "image data (" + std::to_string(data_size) + " bytes) is shorter than " + std::to_string(height) +
            " rows of " + std::to_string(step) + " bytes";
    return false;
  }
  return true;
}

}  // namespace core
}  // namespace sterling
