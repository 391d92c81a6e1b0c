<!-- The STERLING pipeline in one nodelet manager (messages pass as shared pointers):
     camera -> BevNodelet -> bev/bev -> CostmapNodelet -> costmap -> PlannerNodelet -> cmd_vel.
       roslaunch sterling sterling.launch robot:=spot model:=/path/to/sterling.pt
     Nodelets are loaded with no bond (nodelet 1.10 aborts at shutdown with bonds; see README). -->
<launch>
  <arg name="robot" default="spot" doc="spot or jackal: config/ROBOT.yaml"/>
  <arg name="model" default="" doc="exported TorchScript cost model (python3 -m sterling export)"/>
  <arg name="camera" default="/camera/image_raw" doc="camera image topic (raw, or its /compressed with transport:=compressed)"/>
  <arg name="camera_info" default="/camera/camera_info"/>
  <arg name="transport" default="compressed" doc="raw or compressed"/>
  <arg name="use_terrain" default="" doc="true or false overrides planner/use_terrain of the robot YAML (false: geometric planner only); empty: the YAML's (spot.yaml, jackal.yaml: true)"/>
  <arg name="manager" default="sterling_manager"/>
  <arg name="config" default="$(find sterling)/config/$(arg robot).yaml"/>
  <arg name="view" default="near" doc="near: the BEV of the robot config (Spot: 5 m x +-2.5 m); full: config/views/full.yaml on top (8 m x +-4 m)"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen">
    <env name="OMP_NUM_THREADS" value="2"/>
  </node>
  <node pkg="nodelet" type="nodelet" name="bev" args="load sterling/BevNodelet $(arg manager) --no-bond" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval arg('view') == 'full')" command="load" file="$(find sterling)/config/views/full.yaml"/>
    <param name="image_transport" value="$(arg transport)"/>
    <remap from="camera/image" to="$(arg camera)"/>
    <remap from="camera/camera_info" to="$(arg camera_info)"/>
  </node>
  <node pkg="nodelet" type="nodelet" name="costmap" args="load sterling/CostmapNodelet $(arg manager) --no-bond" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="model" value="$(arg model)"/>
  </node>
  <node pkg="nodelet" type="nodelet" name="ipt" args="load sterling/IptNodelet $(arg manager) --no-bond" output="screen">
    <rosparam command="load" file="$(arg config)"/>
  </node>
  <node pkg="nodelet" type="nodelet" name="planner" args="load sterling/PlannerNodelet $(arg manager) --no-bond" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <!-- Only when given: written unconditionally (default true) it silently replaced the YAML's value. -->
    <param if="$(eval arg('use_terrain') != '')" name="planner/use_terrain" value="$(arg use_terrain)"/>
  </node>
</launch>
