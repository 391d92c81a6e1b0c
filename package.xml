<?xml version="1.0"?>
<package format="3">
  <name>sterling</name>
  <version>0.1.0</version>
  <description>
    STERLING (Karnan et al., CoRL 2023): self-supervised terrain representation learning from
    unconstrained robot experience, and preference-aligned navigation with it. A ROS-free C++
    featurization core (BEV homography, viewpoint patches, IPT spectra) shared by the nodelets and
    by the Python training package through pybind11.
  </description>
  <maintainer email="sterling@example.com">sterling developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>tf2_msgs</depend>
  <depend>rosbag</depend>
  <depend>std_srvs</depend>
  <depend>visualization_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>image_transport</depend>
  <depend>cv_bridge</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>tf2_geometry_msgs</depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>  <!-- the simulator node's /clock -->
  <exec_depend>roslaunch</exec_depend>      <!-- launch/, and `sterling drive` starts sim.launch -->

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>libopencv-dev</depend>
  <depend>eigen</depend>
  <build_depend>pybind11-dev</build_depend>
  <!-- Debian package names (scripts/setup.sh installs them): find_package(Torch), find_package(nlohmann_json) -->
  <depend>libtorch-dev</depend>
  <build_depend>nlohmann-json3-dev</build_depend>
  <depend>log4cxx</depend>  <!-- liblog4cxx-dev: the nodelets' safe ~get_loggers -->

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-sklearn</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-skimage</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>

  <test_depend>rosunit</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-selenium</test_depend>  <!-- the ranking page's end-to-end test -->

  <export>
    <nodelet plugin="${prefix}/nodelets.xml"/>
  </export>
</package>
