# The ROS-free core: Eigen + OpenCV only. Added by the top-level CMakeLists before anything of
# catkin's is used, and built with its own include paths only.
#
# Proof that it stays ROS-free: ROS 1 headers live in /usr/include on Debian, so they would be
# found whatever the include path says. We therefore put a directory of "poison" headers first on
# the core's include path: one file for every header of the ROS packages we use, each an #error.
# Including any of them from src/core or include/sterling/core stops the build with a message.

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

set(STERLING_ROS_HEADER_DIRS
  ros roscpp nodelet pluginlib class_loader bond bondcpp rosconsole xmlrpcpp message_filters
  std_msgs std_srvs sensor_msgs nav_msgs geometry_msgs visualization_msgs diagnostic_msgs
  rosgraph_msgs tf tf2 tf2_ros tf2_msgs tf2_eigen tf2_geometry_msgs cv_bridge image_transport
  rosbag dynamic_reconfigure actionlib topic_tools)
set(poison_dir ${CMAKE_CURRENT_BINARY_DIR}/ros_poison_include)
foreach(dir ${STERLING_ROS_HEADER_DIRS})
  file(GLOB_RECURSE headers RELATIVE /usr/include /usr/include/${dir}/*)
  foreach(h ${headers})
    if(NOT EXISTS ${poison_dir}/${h})
      file(WRITE ${poison_dir}/${h}
        "#error \"sterling core must stay ROS-free: it includes the ROS header <${h}>\"\n")
    endif()
  endforeach()
endforeach()

# Check once that the poison works (a core file including ros/ros.h must fail to compile).
if(NOT DEFINED STERLING_POISON_WORKS)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/poison_check.cpp "#include <ros/ros.h>\nint main() {}\n")
  try_compile(poison_compiles ${CMAKE_CURRENT_BINARY_DIR}/poison_check
    SOURCES ${CMAKE_CURRENT_BINARY_DIR}/poison_check.cpp
    CMAKE_FLAGS "-DINCLUDE_DIRECTORIES=${poison_dir}")
  if(poison_compiles)
    message(FATAL_ERROR "The ROS-header poison for the core does not work: <ros/ros.h> compiled.")
  endif()
  set(STERLING_POISON_WORKS TRUE CACHE INTERNAL "")
endif()

add_library(sterling_core SHARED
  se2.cpp
  camera_model.cpp
  bev_projector.cpp
  ground_renderer.cpp
  viewpoint_buffer.cpp
  spectral_window.cpp
  costmap_tiler.cpp
  arc_planner.cpp)
target_include_directories(sterling_core BEFORE PRIVATE ${poison_dir})
target_include_directories(sterling_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(sterling_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS})
target_include_directories(sterling_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_features(sterling_core PUBLIC cxx_std_17)
target_compile_options(sterling_core PRIVATE -Wall -Wextra -Wpedantic)
set_target_properties(sterling_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
