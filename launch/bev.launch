<!-- sterling/BevNodelet alone, into a manager (started here unless manager:=NAME names a running one).
       roslaunch sterling bev.launch robot:=spot [manager:=sterling_manager] [camera:=/my/image transport:=raw]
     Camera arguments as in sterling.launch, so the same robot's camera reaches it. -->
<launch>
  <arg name="robot" default="spot" doc="spot or jackal: config/ROBOT.yaml"/>
  <arg name="config" default="$(find sterling)/config/$(arg robot).yaml"/>
  <arg name="manager" default="" doc="a running manager to join; empty: start sterling_bev_manager"/>
  <arg name="camera" default="/camera/image_raw" doc="camera image topic (raw, or its /compressed with transport:=compressed)"/>
  <arg name="camera_info" default="/camera/camera_info"/>
  <arg name="transport" default="compressed" doc="raw or compressed"/>
  <arg name="view" default="near" doc="near: the BEV of the robot config; full: config/views/full.yaml on top"/>
  <arg name="own_manager" value="$(eval arg('manager') == '')"/>
  <arg name="manager_name" value="$(eval 'sterling_bev_manager' if arg('manager') == '' else arg('manager'))"/>
  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="$(arg manager_name)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="bev" args="load sterling/BevNodelet $(arg manager_name) --no-bond" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval arg('view') == 'full')" command="load" file="$(find sterling)/config/views/full.yaml"/>
    <param name="image_transport" value="$(arg transport)"/>
    <remap from="camera/image" to="$(arg camera)"/>
    <remap from="camera/camera_info" to="$(arg camera_info)"/>
  </node>
</launch>
