"""sterling: self-supervised terrain representations (STERLING, Karnan et al., CoRL 2023).

The featurization (BEV homography, viewpoint patches, IPT spectra) is the C++ core, imported here
as ``sterling._core``; the Python side never re-implements it.
"""

__version__ = "0.1.0"

# The compiled `_core` lives in the build's python folder (catkin devel or install), this source in
# training/: let either copy of the package find the other's modules (also in spawned workers,
# which may import this source first).
from pkgutil import extend_path

__path__ = extend_path(__path__, __name__)
