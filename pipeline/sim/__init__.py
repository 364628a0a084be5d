"""Grasp trials in MuJoCo: hand models placed from MANO grasps, object collision parts, the trial protocol."""
