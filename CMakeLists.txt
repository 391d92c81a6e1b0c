cmake_minimum_required(VERSION 3.16)
project(sterling LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# Debian's /usr/bin/python3 is the interpreter with rospy, torch and numpy; never the one first on
# PATH. scripts/setup.sh passes these too; the defaults here protect a hand-run cmake.
set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python used by catkin")
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python used for the pybind11 module")

# 1. The ROS-free core, before anything of catkin's (see src/core/CMakeLists.txt).
add_subdirectory(src/core)

# 1b. The TorchScript cost model loader: ROS-free too (libtorch + nlohmann-json), shared by the
#     costmap nodelet and the tools.
find_package(Torch REQUIRED)
find_package(nlohmann_json REQUIRED)
add_library(sterling_model SHARED src/model/torch_cost_model.cpp src/model/costmapper.cpp)
sterling_ros_header_poison(poison_dir)  # cmake/RosHeaderPoison.cmake: proves it ROS-free too
target_include_directories(sterling_model BEFORE PRIVATE ${poison_dir})
target_include_directories(sterling_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(sterling_model PUBLIC sterling_core ${TORCH_LIBRARIES} PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(sterling_model PRIVATE -Wall -Wextra)

# 2. catkin glue: messages of this package, Python package, exported core.
#    catkin makes the install space overlay every workspace on CMAKE_PREFIX_PATH at configure time;
#    a shell that sourced this build's own devel space (scripts/test.sh, or a rebuild after
#    `source _build/devel/setup.bash`) would chain the install to the source tree. Leave it out.
if(NOT "$ENV{CMAKE_PREFIX_PATH}" STREQUAL "")
  if(DEFINED CATKIN_DEVEL_PREFIX)
    set(_sterling_devel "${CATKIN_DEVEL_PREFIX}")
  else()
    set(_sterling_devel "${CMAKE_BINARY_DIR}/devel")  # catkin's default
  endif()
  string(REPLACE ":" ";" _sterling_prefixes "$ENV{CMAKE_PREFIX_PATH}")
  list(REMOVE_ITEM _sterling_prefixes "${_sterling_devel}" "${_sterling_devel}/")
  string(REPLACE ";" ":" _sterling_prefixes "${_sterling_prefixes}")
  set(ENV{CMAKE_PREFIX_PATH} "${_sterling_prefixes}")
endif()
find_package(catkin REQUIRED COMPONENTS
  message_generation std_msgs geometry_msgs sensor_msgs nav_msgs tf2_msgs std_srvs rosbag roscpp
  nodelet pluginlib image_transport cv_bridge tf2 tf2_ros tf2_eigen tf2_geometry_msgs visualization_msgs
  dynamic_reconfigure diagnostic_msgs diagnostic_updater)
catkin_python_setup()
add_message_files(FILES Bev.msg FootStates.msg IptFeatures.msg TerrainLabel.msg TerrainMap.msg)
add_service_files(FILES SetPreferenceOrder.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs sensor_msgs)
generate_dynamic_reconfigure_options(cfg/Planner.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES sterling_core sterling_model
  CATKIN_DEPENDS message_runtime std_msgs geometry_msgs sensor_msgs nav_msgs tf2_msgs)

# The ROS glue the nodelets share (include/sterling/ros/): message <-> core conversions and the
# zero-copy record. Static, so that its gtest links it without loading the nodelet plugin library
# (and libtorch); linked into sterling_nodelets only, so the zero-copy record stays one per process.
add_library(sterling_ros STATIC src/ros/conversions.cpp src/ros/diagnostics.cpp src/ros/logger_service.cpp src/ros/zero_copy.cpp)
target_include_directories(sterling_ros SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
# log4cxx: the safe ~get_loggers (src/ros/logger_service.cpp) reads Debian's log4cxx directly.
target_link_libraries(sterling_ros PUBLIC sterling_core ${catkin_LIBRARIES} log4cxx)
target_compile_options(sterling_ros PRIVATE -Wall -Wextra)
set_target_properties(sterling_ros PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_dependencies(sterling_ros ${PROJECT_NAME}_generate_messages_cpp)

# The nodelets: thin ROS glue over the core (one library, one class per .cpp).
add_library(sterling_nodelets src/nodelets/bev_nodelet.cpp src/nodelets/costmap_nodelet.cpp
  src/nodelets/planner_nodelet.cpp src/nodelets/ipt_nodelet.cpp src/nodelets/zero_copy_probe.cpp)
target_include_directories(sterling_nodelets SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(sterling_nodelets sterling_ros sterling_core sterling_model ${catkin_LIBRARIES})
add_dependencies(sterling_nodelets ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
set_target_properties(sterling_nodelets PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_LIB_DESTINATION})

# ROS-side tools (not part of the core).
catkin_install_python(PROGRAMS scripts/sim_node DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
add_executable(bag_check src/tools/bag_check.cpp)
target_include_directories(bag_check SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(bag_check ${catkin_LIBRARIES})
add_dependencies(bag_check ${PROJECT_NAME}_generate_messages_cpp)
add_executable(runtime_bench bench/runtime_bench.cpp)
target_link_libraries(runtime_bench sterling_core sterling_model)
add_executable(model_check src/tools/model_check.cpp)
target_link_libraries(model_check sterling_model)
set_target_properties(sterling_core sterling_model PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_LIB_DESTINATION})

# 3. The pybind11 module sterling._core, from the same core library. pluginlib's CMake (once the
#    nodelets are built) asks for Python3's Interpreter only; ask for Development first.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
find_package(pybind11 REQUIRED)
pybind11_add_module(sterling_core_python MODULE src/python/core_module.cpp src/python/ipt_bindings.cpp
  src/python/bev_bindings.cpp src/python/costmap_bindings.cpp src/python/planner_bindings.cpp
  src/python/navigator_bindings.cpp)
target_link_libraries(sterling_core_python PRIVATE sterling_core)
set_target_properties(sterling_core_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION}/sterling)
# sterling._model: the costmap nodelet's model step (TorchCostModel, Costmapper) for the benchmark and
# the hike, in its own module so that importing sterling._core does not load libtorch.
pybind11_add_module(sterling_model_python MODULE src/python/model_module.cpp)
target_link_libraries(sterling_model_python PRIVATE sterling_model)
set_target_properties(sterling_model_python PROPERTIES
  OUTPUT_NAME _model
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION}/sterling)

# 4. Install rules: `cmake --build _build --target install` gives a working install space (the Python
#    package and its subpackages come from setup.py through catkin_python_setup(); config/ and
#    launch/ go to share/sterling, where sterling/config.py looks). training/tests/test_install_space.py.
install(TARGETS sterling_core LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS bag_check model_check RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS sterling_model sterling_nodelets LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS sterling_core_python sterling_model_python LIBRARY DESTINATION ${CATKIN_GLOBAL_PYTHON_DESTINATION}/sterling)
install(DIRECTORY include/sterling/ DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION}/sterling)
install(FILES nodelets.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# 5. Tests: one gtest per core class and per ROS glue unit (no roscore needed).
if(CATKIN_ENABLE_TESTING)
  set(STERLING_CORE_GTESTS
    test_se2 test_camera_model test_bev_projector test_ground_renderer test_viewpoint_buffer
    test_spectral_window test_periodogram test_costmap_tiler test_arc_planner test_terrain_history test_navigator test_image_check
    test_preference_order test_costmap_overlay test_novelty test_obstacle_grid test_laser_scan test_ipt_channels)
  foreach(t ${STERLING_CORE_GTESTS})
    catkin_add_gtest(${t} test/core/${t}.cpp)
    target_link_libraries(${t} sterling_core gtest_main)
  endforeach()
  find_package(OpenCV REQUIRED COMPONENTS imgcodecs)
  target_link_libraries(test_image_check opencv_imgcodecs)  # encodes the JPEG/PNG fixtures

  # gtests of the ROS glue: ROS message types and tf2's conversions, but no roscore.
  set(STERLING_ROS_GTESTS test_conversions)
  foreach(t ${STERLING_ROS_GTESTS})
    catkin_add_gtest(${t} test/ros/${t}.cpp)
    target_link_libraries(${t} sterling_ros gtest_main)
  endforeach()

  # gtests of the model library (libtorch, no ROS).
  set(STERLING_MODEL_GTESTS test_allocator_tuning)
  foreach(t ${STERLING_MODEL_GTESTS})
    catkin_add_gtest(${t} test/model/${t}.cpp)
    target_link_libraries(${t} sterling_model gtest_main)
  endforeach()

  # rostests: each .test starts its own master (loopback) and the nodes it tests.
  find_package(rostest REQUIRED)
  set(STERLING_ROSTESTS test/rostest/sim_node.test test/rostest/bev_costmap.test test/rostest/closed_loop.test test/rostest/pipeline.test
    test/rostest/zero_copy.test test/rostest/ipt_planner.test test/rostest/planner_params.test
    test/rostest/hostile_inputs.test)
  foreach(t ${STERLING_ROSTESTS})
    add_rostest(${t})
  endforeach()

  # scripts/test.sh reads how many result files each suite must produce, so that a suite that
  # silently did not run counts as a failure.
  list(LENGTH STERLING_CORE_GTESTS n_core_gtests)
  list(LENGTH STERLING_ROS_GTESTS n_ros_gtests)
  list(LENGTH STERLING_MODEL_GTESTS n_model_gtests)
  math(EXPR n_gtests "${n_core_gtests} + ${n_ros_gtests} + ${n_model_gtests}")
  list(LENGTH STERLING_ROSTESTS n_rostests)
  file(WRITE ${CMAKE_BINARY_DIR}/expected_tests.txt "gtest=${n_gtests}\nrostest=${n_rostests}\n")
endif()
