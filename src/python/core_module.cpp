// sterling._core: Python bindings of the ROS-free core (the same library the nodelets link), one file
// per area (bindings.hpp). Arrays in and out are numpy; errors raise ValueError (std::invalid_argument)
// or IndexError (std::out_of_range) with the core's message.
#include "bindings.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "sterling's ROS-free featurization core (BEV homography, viewpoint patches, IPT spectra)";
  using namespace sterling::python;
  bindIpt(m);
  bindBev(m);  // BevSpec first: the costmap's classes name it
  bindCostmap(m);
  bindPlanner(m);
  bindNavigator(m);
}
