// inspectCompressedImage on arbitrary bytes (as a CompressedImage's data) and checkRawImageLayout
// on arbitrary 64-bit fields. Contract: both never throw and never read outside the data; an
// accepted compressed image is a JPEG or PNG with a positive size; an accepted raw layout really
// fits: width * height <= max_pixels, step >= width * channels, data >= step * height (checked
// here in 128 bits, so a product that wraps around 64 bits is caught).
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "sterling/core/image_check.hpp"

using namespace sterling;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The whole input as an image, in a buffer of exactly its size (ASan sees any over-read).
  {
    const std::vector<std::uint8_t> copy(data, data + size);
    core::CompressedImageInfo info;
    std::string error;
    const bool ok = core::inspectCompressedImage(copy.empty() ? nullptr : copy.data(), copy.size(), info, error);
    if (ok) {
      FUZZ_CHECK(info.format == "jpeg" || info.format == "png", "format '%s'", info.format.c_str());
      FUZZ_CHECK(info.width > 0 && info.height > 0, "%d x %d px accepted", info.width, info.height);
    } else {
      FUZZ_CHECK(!error.empty(), "refused without a reason");
    }
  }
  // The first 48 bytes as raw image fields.
  fuzz::Input in(data, size);
  using u128 = unsigned __int128;
  const std::uint8_t how = in.u8();
  // Mostly message-sized fields (32-bit width, height, step; a few bytes per pixel), sometimes any 64 bits.
  const bool wide = how >= 0xe0;
  const std::uint64_t w = wide ? in.u64() : in.u32(), h = wide ? in.u64() : in.u32(),
                      step = wide ? in.u64() : in.u32(), ch = wide ? in.u64() : in.u8() % 9,
                      data_size = in.u64(), max_pixels = wide ? in.u64() : in.u32();
  std::string error;
  if (core::checkRawImageLayout(w, h, step, ch, data_size, max_pixels, error)) {
    FUZZ_CHECK(w > 0 && h > 0 && ch > 0, "empty image accepted");
    FUZZ_CHECK(static_cast<u128>(w) * h <= max_pixels, "%llu x %llu px accepted with max_pixels %llu",
               static_cast<unsigned long long>(w), static_cast<unsigned long long>(h),
               static_cast<unsigned long long>(max_pixels));
    FUZZ_CHECK(static_cast<u128>(step) >= static_cast<u128>(w) * ch, "step %llu < %llu px x %llu channels",
               static_cast<unsigned long long>(step), static_cast<unsigned long long>(w),
               static_cast<unsigned long long>(ch));
    FUZZ_CHECK(static_cast<u128>(data_size) >= static_cast<u128>(step) * h, "%llu bytes < %llu rows of %llu",
               static_cast<unsigned long long>(data_size), static_cast<unsigned long long>(h),
               static_cast<unsigned long long>(step));
  } else {
    FUZZ_CHECK(!error.empty(), "refused without a reason");
  }
  return 0;
}
