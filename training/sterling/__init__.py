"""sterling: self-supervised terrain representations (STERLING, Karnan et al., CoRL 2023).

The featurization (BEV homography, viewpoint patches, IPT spectra) is the C++ core, imported here
as ``sterling._core``; the Python side never re-implements it.
"""

__version__ = "0.1.0"
