"""APO messages: topic registry, converters, bag IO and the graph tools (ROS imports allowed)."""
