// The bag reader: src/tools/bag_check.cpp itself (compiled in here with its main() renamed), through
// Debian's C++ rosbag API. Contract: it prints the topics or exits 1 with "cannot read the bag"; it
// never crashes. Its output is discarded (STERLING_FUZZ_VERBOSE=1 keeps it).
//
// Input: a structured list of messages that this target writes as a well-formed bag with rosbag's
// own writer (compression and chunk size from the first byte), so that what bag_check does with the
// contents (connection types, message deserialisation of every type it reads, header stamps and
// frames) is fuzzed:
//   u8 flags (compression: flags % 8 == 1 bz2, == 2 lz4, else none; chunk threshold 64 << (flags >> 3) % 8 bytes)
//   repeated: u8 type (index into kTypes), u8 topic, u32 sec, u32 nsec, u16 length, length bytes (the
//             serialised message, any bytes)
// With STERLING_FUZZ_RAW_BAGS=1 the input is the bag file itself. Not in CI: rosbag's own parser
// crashes on damaged files within seconds (heap-buffer-overflow in ros::Header::parse, cpp_common),
// which no caller can prevent; see test/fuzz/raw_bags/ and README.md "Sanitizers and fuzzing".
//
// The headers bag_check.cpp includes come first, so that renaming `main` touches only its main().
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2_msgs/TFMessage.h>
#include <console_bridge/console.h>
#include <topic_tools/shape_shifter.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <new>
#include <optional>
#include <set>
#include <string>
#include <unistd.h>

#include "fuzz_common.hpp"
#include "sterling/FootStates.h"
#include "sterling/TerrainLabel.h"
#include "sterling/TerrainMap.h"

#define main bag_check_main
#include "bag_check.cpp"
#undef main

// operator new with a cap, in this target only. ROS's generated deserialisers resize a vector to the
// length a message claims before checking that the message holds that many bytes: up to 2^32 elements.
// On a robot such a request fails with std::bad_alloc, which bag_check reports as an unreadable bag;
// under ASan a failed operator new is reported as an error instead (and a 16 GB zero-filled vector
// would take the machine's memory). So here new/delete are malloc/free, which ASan still checks
// (overflows, use after free, leaks; only new-vs-malloc mismatches go unseen), and a request above
// 64 MiB throws std::bad_alloc. ASan's own operators are weak symbols: these replace them.
namespace {
constexpr std::size_t kNewCap = std::size_t{64} << 20;
void* cappedNew(std::size_t n) {
  if (n > kNewCap) throw std::bad_alloc();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
}  // namespace
void* operator new(std::size_t n) { return cappedNew(n); }
void* operator new[](std::size_t n) { return cappedNew(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return n > kNewCap ? nullptr : std::malloc(n ? n : 1); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return n > kNewCap ? nullptr : std::malloc(n ? n : 1); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace {

struct Type {
  std::string datatype, md5, definition;
};

template <class M>
Type typeOf() {
  return {ros::message_traits::datatype<M>(), ros::message_traits::md5sum<M>(), ros::message_traits::definition<M>()};
}

// Every type bag_check reads (make_corpus.py uses the same order), and one it does not know.
const std::vector<Type>& types() {
  static const std::vector<Type> t{typeOf<sensor_msgs::Imu>(),
                                   typeOf<sensor_msgs::JointState>(),
                                   typeOf<sensor_msgs::CompressedImage>(),
                                   typeOf<sensor_msgs::Image>(),
                                   typeOf<sensor_msgs::CameraInfo>(),
                                   typeOf<sensor_msgs::LaserScan>(),
                                   typeOf<nav_msgs::Odometry>(),
                                   typeOf<geometry_msgs::PoseStamped>(),
                                   typeOf<tf2_msgs::TFMessage>(),
                                   typeOf<sterling::FootStates>(),
                                   typeOf<sterling::TerrainLabel>(),
                                   typeOf<sterling::TerrainMap>(),
                                   {"sterling_fuzz/Unknown", "0123456789abcdef0123456789abcdef", "uint8 x\n"}};
  return t;
}

const char* const kTopics[] = {"/imu/data", "/camera/image_raw/compressed", "/odom", "/tf"};

std::string g_path;
bool g_raw = false;
void removeFile() { std::remove(g_path.c_str()); }

// Writes the input's messages as a bag; false when rosbag refuses them (e.g. a time before TIME_MIN).
bool writeBag(const std::uint8_t* data, std::size_t size) {
  sterling::fuzz::Input in(data, size);
  const std::uint8_t flags = in.u8();
  try {
    rosbag::Bag bag;
    bag.open(g_path, rosbag::bagmode::Write);
    // (Mostly uncompressed: bz2 sets up 7 MB of state per chunk, which would dominate the run time.)
    bag.setCompression(flags % 8 == 1   ? rosbag::compression::BZ2
                       : flags % 8 == 2 ? rosbag::compression::LZ4
                                        : rosbag::compression::Uncompressed);
    bag.setChunkThreshold(64u << ((flags >> 3) % 8));
    for (int n = 0; !in.empty() && n < 32; ++n) {
      const Type& t = types()[in.u8() % types().size()];
      const char* topic = kTopics[in.u8() % 4];
      const std::uint32_t sec = in.u32(), nsec = in.u32() % 1000000000u;
      std::vector<std::uint8_t> bytes = in.bytes(in.u16());
      if (bytes.empty()) continue;  // ShapeShifter::read memcpy()s from a null pointer then (UB in topic_tools)
      topic_tools::ShapeShifter msg;
      msg.morph(t.md5, t.datatype, t.definition, "");
      ros::serialization::IStream stream(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
      msg.read(stream);
      bag.write(topic, ros::Time(sec, nsec), msg);
    }
    bag.close();
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* tmp = std::getenv("TMPDIR");
  g_path = std::string(tmp && *tmp ? tmp : "/tmp") + "/sterling_fuzz_bag_" + std::to_string(getpid()) + ".bag";
  std::atexit(removeFile);
  g_raw = std::getenv("STERLING_FUZZ_RAW_BAGS") != nullptr;
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);  // rosbag's own messages
  if (!std::getenv("STERLING_FUZZ_VERBOSE")) {
    std::cerr.rdbuf(nullptr);  // bag_check's "cannot read the bag" (sanitizer reports bypass iostreams)
    if (!std::freopen("/dev/null", "w", stdout)) return 0;
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (g_raw) {
    std::ofstream(g_path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), size);
  } else if (!writeBag(data, size)) {
    return 0;
  }
  char arg0[] = "bag_check";
  std::string arg1 = g_path;
  char* argv[] = {arg0, arg1.data(), nullptr};
  const int rc = bag_check_main(2, argv);
  // 1 is a refusal (a message that does not deserialise as its type makes the bag unreadable).
  FUZZ_CHECK(rc == 0 || rc == 1, "bag_check returned %d", rc);
  return 0;
}
