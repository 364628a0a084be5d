"""The grasp regressor: the frozen image backbone (DINOv2 or a small trainable stand-in) and its head."""
