# The ROS-free core: Eigen + OpenCV only. Added by the top-level CMakeLists before anything of
# catkin's is used, and built with its own include paths only.
#
# Proof that it stays ROS-free: ROS 1 headers live in /usr/include on Debian, so they would be
# found whatever the include path says. We therefore put a directory of "poison" headers first on
# the core's include path: one file for every header of the ROS packages we use, each an #error.
# Including any of them from src/core or include/sterling/core stops the build with a message.

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

# Paths from this file, not PROJECT_SOURCE_DIR: test/fuzz/CMakeLists.txt (the sanitizer build) adds it too.
get_filename_component(sterling_root ${CMAKE_CURRENT_LIST_DIR}/../.. ABSOLUTE)
include(${sterling_root}/cmake/RosHeaderPoison.cmake)
sterling_ros_header_poison(poison_dir)

add_library(sterling_core SHARED
  se2.cpp
  camera_model.cpp
  bev_projector.cpp
  ground_renderer.cpp
  viewpoint_buffer.cpp
  spectral_window.cpp
  costmap_tiler.cpp
  arc_planner.cpp
  obstacle_grid.cpp
  laser_scan.cpp
  ipt_channels.cpp
  terrain_history.cpp
  navigator.cpp
  image_check.cpp
  preference_order.cpp
  novelty.cpp
  costmap_overlay.cpp)
target_include_directories(sterling_core BEFORE PRIVATE ${poison_dir})
target_include_directories(sterling_core PUBLIC
  $<BUILD_INTERFACE:${sterling_root}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(sterling_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS})
target_include_directories(sterling_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_features(sterling_core PUBLIC cxx_std_17)
target_compile_options(sterling_core PRIVATE -Wall -Wextra -Wpedantic)
set_target_properties(sterling_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
