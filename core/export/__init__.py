"""What leaves the engine: the URDF, HRDF, ROS files, motion tables and plots, and the
package that gathers them with the design and its report."""
