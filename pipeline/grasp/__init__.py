"""Grasp synthesis for any mesh with any MANO-topology hand, written as GraspXL sequences."""
