<!-- sterling/PlannerNodelet alone, into a manager (started here unless manager:=NAME names a running one).
       roslaunch sterling planner.launch robot:=spot [manager:=sterling_manager] [use_terrain:=false] -->
<launch>
  <arg name="robot" default="spot" doc="spot or jackal: config/ROBOT.yaml"/>
  <arg name="config" default="$(find sterling)/config/$(arg robot).yaml"/>
  <arg name="manager" default="" doc="a running manager to join; empty: start sterling_planner_manager"/>
  <arg name="use_terrain" default="" doc="true or false overrides planner/use_terrain of the robot YAML (false: geometric planner only); empty: the YAML's (spot.yaml, jackal.yaml: true)"/>
  <arg name="own_manager" value="$(eval arg('manager') == '')"/>
  <arg name="manager_name" value="$(eval 'sterling_planner_manager' if arg('manager') == '' else arg('manager'))"/>
  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="$(arg manager_name)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="planner" args="load sterling/PlannerNodelet $(arg manager_name) --no-bond" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <!-- Only when given: written unconditionally (default true) it silently replaced the YAML's value. -->
    <param if="$(eval arg('use_terrain') != '')" name="planner/use_terrain" value="$(arg use_terrain)"/>
  </node>
</launch>
