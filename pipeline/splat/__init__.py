"""3D Gaussian Splatting: the rasteriser backends behind one call, the INRIA PLY format (and its compressed form),
and fitting Gaussians to an object's views."""
