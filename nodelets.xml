<class_libraries>
  <library path="lib/libsterling_nodelets">
    <class name="sterling/BevNodelet" type="sterling::BevNodelet" base_class_type="nodelet::Nodelet">
      <description>Camera image + camera_info + tf -> bird's-eye view (bev/bev, bev/image) via the core's ground-plane homography.</description>
    </class>
    <class name="sterling/CostmapNodelet" type="sterling::CostmapNodelet" base_class_type="nodelet::Nodelet">
      <description>BEV -> model-sized tiles -> one batched TorchScript forward -> costmap (OccupancyGrid) and a cost image.</description>
    </class>
  </library>
</class_libraries>
