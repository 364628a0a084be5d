"""Reading GraspXL- and YCB-layout inputs into the project's Parquet tables."""
