"""APO c-space core: c-obstacle features, selection, segmentation and the path model. No ROS import."""
