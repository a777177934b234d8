"""APO geometry core: scenes, features, contacts. Pure numpy/shapely, no ROS import."""
