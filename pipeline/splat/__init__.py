"""3D Gaussian Splatting: the INRIA PLY format (and, to come, the rasteriser backends and fitting)."""
