<!-- sterling/CostmapNodelet alone, into a manager (started here unless manager:=NAME names a running one).
       roslaunch sterling costmap.launch robot:=spot model:=/path/to/sterling.pt [manager:=sterling_manager] -->
<launch>
  <arg name="robot" default="spot" doc="spot or jackal: config/ROBOT.yaml"/>
  <arg name="config" default="$(find sterling)/config/$(arg robot).yaml"/>
  <arg name="manager" default="" doc="a running manager to join; empty: start sterling_costmap_manager"/>
  <arg name="model" default="" doc="exported TorchScript cost model (python3 -m sterling export)"/>
  <arg name="own_manager" value="$(eval arg('manager') == '')"/>
  <arg name="manager_name" value="$(eval 'sterling_costmap_manager' if arg('manager') == '' else arg('manager'))"/>
  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="$(arg manager_name)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="costmap" args="load sterling/CostmapNodelet $(arg manager_name) --no-bond" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="model" value="$(arg model)"/>
  </node>
</launch>
