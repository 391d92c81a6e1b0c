<!-- The closed-loop simulator, optionally with the STERLING pipeline driving it.
       roslaunch sterling sim.launch world:=env1 model:=sterling.pt        (simulator + pipeline)
       roslaunch sterling sim.launch world:=env1 pipeline:=false          (simulator only)
     Set a goal with rviz's "2D Nav Goal" (move_base_simple/goal) or rostopic. -->
<launch>
  <arg name="world" default="campus" doc="world name in config/worlds or a YAML path"/>
  <arg name="robot" default="spot" doc="spot or jackal (config/ROBOT.yaml)"/>
  <arg name="config" default="$(find sterling)/config/$(arg robot).yaml" doc="the robot YAML (a path); default: robot's file in config/"/>
  <arg name="seed" default="0"/>
  <arg name="speed" default="1.0" doc="simulated seconds per wall-clock second"/>
  <arg name="duration" default="0" doc="s of simulated time, 0 = until shutdown"/>
  <arg name="pipeline" default="true" doc="start the nodelet pipeline"/>
  <arg name="model" default=""/>
  <arg name="use_terrain" default="" doc="true or false overrides planner/use_terrain of the robot YAML (false: geometric planner only); empty: the YAML's (spot.yaml, jackal.yaml: true)"/>
  <arg name="sim_clock" default="$(eval float(arg('speed')) != 1.0)"
       doc="true: the simulator publishes /clock (a slow machine then slows time instead of starving the planner)"/>
  <param name="/use_sim_time" value="$(arg sim_clock)"/>
  <node pkg="sterling" type="sim_node" name="sim" output="screen" required="true">
    <param name="world" value="$(arg world)"/>
    <param name="robot" value="$(arg config)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="speed" value="$(arg speed)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="publish_clock" value="$(arg sim_clock)"/>
  </node>
  <include if="$(arg pipeline)" file="$(find sterling)/launch/sterling.launch">
    <arg name="robot" value="$(arg robot)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="use_terrain" value="$(arg use_terrain)"/>
  </include>
</launch>
