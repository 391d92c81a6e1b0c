<class_libraries>
  <library path="lib/libsterling_nodelets">
    <class name="sterling/BevNodelet" type="sterling::BevNodelet" base_class_type="nodelet::Nodelet">
      <description>Camera image + camera_info + tf -> bird's-eye view (bev/bev, bev/image) via the core's ground-plane homography.</description>
    </class>
    <class name="sterling/CostmapNodelet" type="sterling::CostmapNodelet" base_class_type="nodelet::Nodelet">
      <description>BEV -> model-sized tiles -> one batched TorchScript forward -> costmap (OccupancyGrid) and a cost image.</description>
    </class>
    <class name="sterling/IptNodelet" type="sterling::IptNodelet" base_class_type="nodelet::Nodelet">
      <description>IMU, joint and foot states -> ipt/features: the training's spectral window (PSD per stream) at a fixed rate.</description>
    </class>
    <class name="sterling/PlannerNodelet" type="sterling::PlannerNodelet" base_class_type="nodelet::Nodelet">
      <description>Goal + odometry + terrain costmap (+ laser) -> cmd_vel over 31 constant-curvature arcs, J = alpha J_geom + (1 - alpha) J_terrain.</description>
    </class>
    <class name="sterling/ZeroCopyProbe" type="sterling::ZeroCopyProbe" base_class_type="nodelet::Nodelet">
      <description>Diagnostic: reports whether subscribers in this manager receive the published sterling/Bev object itself.</description>
    </class>
  </library>
</class_libraries>
