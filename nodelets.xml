<!-- The package's nodelets (sterling/BevNodelet, IptNodelet, CostmapNodelet, PlannerNodelet)
     are declared here as they are built; see README.md. -->
<class_libraries>
</class_libraries>
