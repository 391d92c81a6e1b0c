// Decoding fuzz bytes into arguments, shared by the libFuzzer targets in this folder.
//
// Values are read from the front of the input; past its end every read returns 0 (so a short
// input still decodes to something). Reals and integers carry a tag byte that says how the value
// is encoded, so the fuzzer reaches in-range values easily, special values (NaN, +-inf, extremes)
// often, and any bit pattern at all:
//   tag < 0xc0           in [lo, hi]: lo + (hi - lo) * u16 / 65535 (integers: lo + u32 % span)
//   0xc0 <= tag < 0xf0   a special value from kSpecials (integers: kIntSpecials)
//   tag >= 0xf0          raw little-endian bits (8 bytes for a double, 4 for an int)
// make_corpus.py writes the seeds with raw tags (exact values) in the same layout.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

namespace sterling {
namespace fuzz {

/// Fails the run (libFuzzer records the input as a crash) when an invariant does not hold.
#define FUZZ_CHECK(cond, ...)                                                         \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      std::fprintf(stderr, "%s:%d: invariant violated: %s\n  ", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                              \
      std::fprintf(stderr, "\n");                                                     \
      std::abort();                                                                   \
    }                                                                                 \
  } while (0)

class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : d_(data), n_(size) {}

  bool empty() const { return pos_ >= n_; }
  std::size_t remaining() const { return pos_ < n_ ? n_ - pos_ : 0; }

  std::uint8_t u8() { return pos_ < n_ ? d_[pos_++] : 0; }
  bool flag() { return (u8() & 1) != 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(u16()) | (static_cast<std::uint32_t>(u16()) << 16); }
  std::uint64_t u64() { return static_cast<std::uint64_t>(u32()) | (static_cast<std::uint64_t>(u32()) << 32); }
  double f64() {
    const std::uint64_t b = u64();
    double v;
    std::memcpy(&v, &b, sizeof v);
    return v;
  }
  float f32() {
    const std::uint32_t b = u32();
    float v;
    std::memcpy(&v, &b, sizeof v);
    return v;
  }

  /// A double mostly in [lo, hi], sometimes special, sometimes any bit pattern (see the top).
  double real(double lo, double hi) {
    const std::uint8_t tag = u8();
    if (tag < 0xc0) return lo + (hi - lo) * (u16() / 65535.0);
    if (tag < 0xf0) return kSpecials()[u8() % kSpecialCount];
    return f64();
  }
  /// A float for cost values etc., same encoding (raw: 4 bytes).
  float real32(float lo, float hi) {
    const std::uint8_t tag = u8();
    if (tag < 0xc0) return lo + (hi - lo) * static_cast<float>(u16() / 65535.0);
    if (tag < 0xf0) return static_cast<float>(kSpecials()[u8() % kSpecialCount]);  // inf for the huge ones
    return f32();
  }
  /// An int mostly in [lo, hi], sometimes extreme, sometimes any 32 bits.
  int integer(int lo, int hi) {
    const std::uint8_t tag = u8();
    if (tag < 0xc0) {
      const std::uint64_t span = static_cast<std::uint64_t>(static_cast<std::int64_t>(hi) - lo) + 1;
      return static_cast<int>(lo + static_cast<std::int64_t>(u32() % span));
    }
    if (tag < 0xf0) {
      static const int kInts[] = {0, -1, 1, 2, std::numeric_limits<int>::max(), std::numeric_limits<int>::min(),
                                  65536, 1 << 20, -(1 << 20), 46341};
      return kInts[u8() % (sizeof kInts / sizeof kInts[0])];
    }
    return static_cast<int>(u32());
  }
  /// Up to n bytes (fewer when the input ends).
  std::vector<std::uint8_t> bytes(std::size_t n) {
    const std::size_t k = n < remaining() ? n : remaining();
    std::vector<std::uint8_t> out(d_ + pos_, d_ + pos_ + k);
    pos_ += k;
    return out;
  }

 private:
  static constexpr int kSpecialCount = 18;
  static const double* kSpecials() {
    static const double v[kSpecialCount] = {std::numeric_limits<double>::quiet_NaN(),
                                            std::numeric_limits<double>::infinity(),
                                            -std::numeric_limits<double>::infinity(),
                                            0.0,
                                            -0.0,
                                            std::numeric_limits<double>::max(),
                                            -std::numeric_limits<double>::max(),
                                            std::numeric_limits<double>::min(),
                                            std::numeric_limits<double>::denorm_min(),
                                            1e-300,
                                            1e300,
                                            -1.0,
                                            1.0,
                                            2147483648.0,
                                            9.3e18,
                                            1e9,
                                            -1e9,
                                            1e-9};
    return v;
  }
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

}  // namespace fuzz
}  // namespace sterling
