"""3D Gaussians bound to the hand mesh's faces: binding, fitting and hand + object rendering."""
