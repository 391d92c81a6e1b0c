<!-- The closed-loop simulator: cmd_vel in, the robot's sensor topics out. The STERLING pipeline
     (BEV, IPT, costmap, planner nodelets) joins this launch file with the runtime issue.
       roslaunch sterling sim.launch world:=env1 robot:=spot speed:=1.0 -->
<launch>
  <arg name="world" default="campus" doc="world name in config/worlds or a YAML path"/>
  <arg name="robot" default="spot" doc="spot or jackal (config/ROBOT.yaml)"/>
  <arg name="seed" default="0"/>
  <arg name="speed" default="1.0" doc="simulated seconds per wall-clock second"/>
  <arg name="duration" default="0" doc="s of simulated time, 0 = until shutdown"/>
  <param name="/use_sim_time" value="$(eval float(arg('speed')) != 1.0)"/>
  <node pkg="sterling" type="sim_node" name="sim" output="screen" required="true">
    <param name="world" value="$(arg world)"/>
    <param name="robot" value="$(arg robot)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="speed" value="$(arg speed)"/>
    <param name="duration" value="$(arg duration)"/>
  </node>
</launch>
