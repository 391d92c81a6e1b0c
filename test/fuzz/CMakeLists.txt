# The sanitizer build (scripts/sanitize.sh): the ROS-free core, the TorchScript model loader, every
# core gtest and the libFuzzer targets, compiled with clang-14 and AddressSanitizer +
# UndefinedBehaviorSanitizer. A standalone project (no catkin), configured into _build/sanitize:
#
#   cmake -S test/fuzz -B _build/sanitize -DCMAKE_CXX_COMPILER=clang++-14 && cmake --build _build/sanitize
#
# One instrumented core library serves the gtests and the fuzz targets: it is compiled with
# -fsanitize=fuzzer-no-link too (coverage counters; inert outside a fuzzer). OpenCV, libtorch,
# rosbag and gtest come from Debian and are not instrumented. src/core/CMakeLists.txt is added as
# is, so its ROS-header poison check runs here as well.
cmake_minimum_required(VERSION 3.16)
project(sterling_sanitize LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the sanitizer build needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()
get_filename_component(STERLING_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_BUILD_TYPE "" CACHE STRING "flags are set below" FORCE)

set(sanitize "-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer")
string(APPEND CMAKE_CXX_FLAGS " ${sanitize} -fsanitize=fuzzer-no-link -O1 -gline-tables-only")
string(APPEND CMAKE_EXE_LINKER_FLAGS " ${sanitize}")
string(APPEND CMAKE_SHARED_LINKER_FLAGS " ${sanitize}")

# The core, from its own CMakeLists (sources, Eigen + OpenCV, the ROS-header poison). Its file gets
# its own name: with _build/devel/setup.bash sourced (scripts/test.sh), LD_LIBRARY_PATH would otherwise
# load the Release libsterling_core.so into these binaries instead of the instrumented one.
add_subdirectory(${STERLING_ROOT}/src/core ${CMAKE_BINARY_DIR}/core)
set_target_properties(sterling_core PROPERTIES OUTPUT_NAME sterling_core_sanitize)

# The model loader (as in the top-level CMakeLists, ROS-free too).
find_package(Torch REQUIRED)
find_package(nlohmann_json REQUIRED)
add_library(sterling_model SHARED ${STERLING_ROOT}/src/model/torch_cost_model.cpp ${STERLING_ROOT}/src/model/costmapper.cpp)
set_target_properties(sterling_model PROPERTIES OUTPUT_NAME sterling_model_sanitize)
target_include_directories(sterling_model BEFORE PRIVATE ${poison_dir})
target_include_directories(sterling_model PUBLIC ${STERLING_ROOT}/include)
target_link_libraries(sterling_model PUBLIC sterling_core ${TORCH_LIBRARIES} PRIVATE nlohmann_json::nlohmann_json)

# Every core gtest (test/core/test_*.cpp), named as in the catkin build.
find_package(GTest REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
file(GLOB core_gtests CONFIGURE_DEPENDS ${STERLING_ROOT}/test/core/test_*.cpp)
set(gtest_names "")
foreach(src ${core_gtests})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} sterling_core opencv_imgcodecs GTest::gtest_main)
  target_compile_options(${name} PRIVATE -O0)  # the test code itself: compiles 30 % faster, runs as fast
  list(APPEND gtest_names ${name})
endforeach()
# The model loader's test (a tiny TorchScript model from the model_reader corpus).
set(test_model "${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_model_reader/valid_model.pt")
add_executable(test_torch_cost_model test_torch_cost_model.cpp)
target_link_libraries(test_torch_cost_model sterling_model GTest::gtest_main)
target_compile_definitions(test_torch_cost_model PRIVATE STERLING_TEST_MODEL="${test_model}")
list(APPEND gtest_names test_torch_cost_model)

# libFuzzer targets: one per input surface (fuzz_*.cpp).
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(fuzz_names "")
foreach(src ${fuzz_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} sterling_core)
  list(APPEND fuzz_names ${name})
endforeach()
target_link_libraries(fuzz_model_reader sterling_model)
target_compile_definitions(fuzz_model_reader PRIVATE STERLING_TEST_MODEL="${test_model}")

# The bag reader: src/tools/bag_check.cpp itself, against Debian's rosbag (C++ API) and message
# headers. Its three sterling messages are generated here with gencpp (no catkin in this build).
set(msg_out ${CMAKE_BINARY_DIR}/msg_include/sterling)
set(msg_headers "")
foreach(m FootStates TerrainLabel TerrainMap)
  add_custom_command(OUTPUT ${msg_out}/${m}.h
    COMMAND /usr/bin/python3 /usr/lib/gencpp/gen_cpp.py ${STERLING_ROOT}/msg/${m}.msg -p sterling -o ${msg_out}
            -e /usr/share/gencpp -Isterling:${STERLING_ROOT}/msg -Istd_msgs:/usr/share/std_msgs/msg
            -Igeometry_msgs:/usr/share/geometry_msgs/msg -Isensor_msgs:/usr/share/sensor_msgs/msg
    DEPENDS ${STERLING_ROOT}/msg/${m}.msg VERBATIM)
  list(APPEND msg_headers ${msg_out}/${m}.h)
endforeach()
add_custom_target(sterling_msg_headers DEPENDS ${msg_headers})
add_dependencies(fuzz_bag_reader sterling_msg_headers)
# (rosbag/bag.h includes pluginlib, whose Debian headers live one directory down, as catkin adds them.)
target_include_directories(fuzz_bag_reader SYSTEM PRIVATE /usr/include/pluginlib /usr/include/class_loader
  /usr/include/rcpputils /usr/include/rcutils /usr/include/ament_index_cpp)
target_include_directories(fuzz_bag_reader PRIVATE ${CMAKE_BINARY_DIR}/msg_include ${STERLING_ROOT}/src/tools)
target_link_libraries(fuzz_bag_reader rosbag rosbag_storage topic_tools roscpp_serialization rostime cpp_common
  console_bridge class_loader)

# scripts/sanitize.sh reads what was built.
string(REPLACE ";" "\n" gtest_lines "${gtest_names}")
string(REPLACE ";" "\n" fuzz_lines "${fuzz_names}")
file(WRITE ${CMAKE_BINARY_DIR}/gtests.txt "${gtest_lines}\n")
file(WRITE ${CMAKE_BINARY_DIR}/fuzz_targets.txt "${fuzz_lines}\n")
