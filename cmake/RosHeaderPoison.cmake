# A directory of "poison" headers: one file for every header of the ROS packages we know, each an
# #error. Put first on a target's include path, it turns any ROS include into a build error, which
# proves a library ROS-free even though Debian installs ROS headers in /usr/include.
#   sterling_ros_header_poison(OUT_VAR)  -> OUT_VAR = the directory
function(sterling_ros_header_poison out_var)
  set(STERLING_ROS_HEADER_DIRS
    ros roscpp nodelet pluginlib class_loader bond bondcpp rosconsole xmlrpcpp message_filters
    std_msgs std_srvs sensor_msgs nav_msgs geometry_msgs visualization_msgs diagnostic_msgs
    rosgraph_msgs tf tf2 tf2_ros tf2_msgs tf2_eigen tf2_geometry_msgs cv_bridge image_transport
    rosbag dynamic_reconfigure actionlib topic_tools)
  set(poison_dir ${CMAKE_BINARY_DIR}/ros_poison_include)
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
    file(WRITE ${CMAKE_BINARY_DIR}/poison_check.cpp "#include <ros/ros.h>\nint main() {}\n")
    try_compile(poison_compiles ${CMAKE_BINARY_DIR}/poison_check
      SOURCES ${CMAKE_BINARY_DIR}/poison_check.cpp
      CMAKE_FLAGS "-DINCLUDE_DIRECTORIES=${poison_dir}")
    if(poison_compiles)
      message(FATAL_ERROR "The ROS-header poison for the core does not work: <ros/ros.h> compiled.")
    endif()
    set(STERLING_POISON_WORKS TRUE CACHE INTERNAL "")
  endif()
  set(${out_var} ${poison_dir} PARENT_SCOPE)
endfunction()
