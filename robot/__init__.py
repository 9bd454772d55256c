"""The robot link: ROS 2-compatible topics over DDS, the camera/fuser nodes, ROS 2 bags."""
