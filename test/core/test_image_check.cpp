// core::inspectCompressedImage / checkRawImageLayout: refused before anything is allocated or decoded.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "sterling/core/image_check.hpp"

using namespace sterling::core;

namespace {
std::vector<uint8_t> encode(const char* ext, int w, int h) {
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(10, 120, 200));
  std::vector<uint8_t> out;
  cv::imencode(ext, img, out);
  return out;
}
}  // namespace

TEST(ImageCheck, ReadsJpegAndPngSizesWithoutDecoding) {
  CompressedImageInfo info;
  std::string error;
  auto jpg = encode(".jpg", 64, 48);
  ASSERT_TRUE(inspectCompressedImage(jpg.data(), jpg.size(), info, error)) << error;
  EXPECT_EQ(info.format, "jpeg");
  EXPECT_EQ(info.width, 64);
  EXPECT_EQ(info.height, 48);
  auto png = encode(".png", 33, 17);
  ASSERT_TRUE(inspectCompressedImage(png.data(), png.size(), info, error)) << error;
  EXPECT_EQ(info.format, "png");
  EXPECT_EQ(info.width, 33);
  EXPECT_EQ(info.height, 17);
}

TEST(ImageCheck, RefusesTruncatedAndForeignData) {
  CompressedImageInfo info;
  std::string error;
  auto jpg = encode(".jpg", 64, 48);
  std::vector<uint8_t> cut(jpg.begin(), jpg.begin() + jpg.size() / 2);
  EXPECT_FALSE(inspectCompressedImage(cut.data(), cut.size(), info, error));
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
  auto png = encode(".png", 33, 17);
  std::vector<uint8_t> pcut(png.begin(), png.end() - 20);
  EXPECT_FALSE(inspectCompressedImage(pcut.data(), pcut.size(), info, error));
  const std::vector<uint8_t> text{'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'};
  EXPECT_FALSE(inspectCompressedImage(text.data(), text.size(), info, error));
  EXPECT_FALSE(inspectCompressedImage(nullptr, 0, info, error));
}

TEST(ImageCheck, AJpegClaimingAHugeSizeIsReportedAsSuch) {
  auto jpg = encode(".jpg", 64, 48);
  // Patch the SOF0 marker's height and width to 12000 x 12000.
  for (std::size_t i = 2; i + 9 < jpg.size(); ++i)
    if (jpg[i] == 0xFF && jpg[i + 1] == 0xC0) {
      jpg[i + 5] = 12000 >> 8, jpg[i + 6] = 12000 & 0xFF, jpg[i + 7] = 12000 >> 8, jpg[i + 8] = 12000 & 0xFF;
      break;
    }
  CompressedImageInfo info;
  std::string error;
  ASSERT_TRUE(inspectCompressedImage(jpg.data(), jpg.size(), info, error)) << error;
  EXPECT_EQ(info.width, 12000);
  EXPECT_EQ(info.height, 12000);
}

TEST(ImageCheck, RawLayoutIsCheckedIn64Bits) {
  std::string error;
  // width * 3 = 4294967298 wraps to 2 in 32 bits: the manager-killing image of the safety issue.
  EXPECT_FALSE(checkRawImageLayout(1431655766u, 1, 2, 3, 2, 1u << 30, error));
  EXPECT_FALSE(checkRawImageLayout(1431655766u, 1, 2, 3, 2, ~0ull, error));
  EXPECT_NE(error.find("step"), std::string::npos) << error;
  EXPECT_FALSE(checkRawImageLayout(640, 480, 1920, 3, 1920 * 479, 1u << 30, error));  // one row short
  EXPECT_FALSE(checkRawImageLayout(12000, 12000, 36000, 3, 36000ull * 12000, 16777216, error));  // too many pixels
  EXPECT_FALSE(checkRawImageLayout(0, 480, 0, 3, 0, 1u << 30, error));
  EXPECT_TRUE(checkRawImageLayout(640, 480, 1920, 3, 1920 * 480, 1u << 30, error)) << error;
}

TEST(ImageCheck, RawLayoutProductsThatWrapAround64BitsAreRefused) {
  // Found by fuzzing: 2^32 x 2^32 px wrapped to 0 px, 3 x 2^64 bytes to 0 bytes, and the layout passed.
  std::string error;
  const std::uint64_t big = 1ull << 32;
  EXPECT_FALSE(checkRawImageLayout(big, big, 3 * big, 3, 0, ~0ull, error));
  EXPECT_NE(error.find("larger than the limit"), std::string::npos) << error;
  EXPECT_FALSE(checkRawImageLayout(1ull << 62, 1, 1ull << 62, 4, ~0ull, ~0ull, error));  // width * channels wraps
  EXPECT_NE(error.find("step"), std::string::npos) << error;
  EXPECT_FALSE(checkRawImageLayout(2, 1ull << 62, 1ull << 3, 1, 0, ~0ull, error));  // step * height wraps
  EXPECT_NE(error.find("shorter than"), std::string::npos) << error;
}

TEST(ImageCheck, CameraEncodingsAreTheAcceptedListOnly) {
  EXPECT_EQ(cameraEncodingChannels("bgr8"), 3);
  EXPECT_EQ(cameraEncodingChannels("rgb8"), 3);
  EXPECT_EQ(cameraEncodingChannels("mono8"), 1);
  EXPECT_EQ(cameraEncodingChannels("bgra8"), 4);
  EXPECT_EQ(cameraEncodingChannels("rgba8"), 4);
  for (const char* e : {"16UC1", "32FC1", "bayer_rggb8", "rgb16", "mono16", "BGR8", ""}) EXPECT_EQ(cameraEncodingChannels(e), 0) << e;
  EXPECT_STREQ(acceptedCameraEncodings(), "bgr8, rgb8, mono8, bgra8, rgba8");
  EXPECT_EQ(kDefaultMaxImagePixels, 4096u * 4096u);
}
