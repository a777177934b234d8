"""APO perception: stereo demonstrations (recorder) and the stereo/ICP tracker."""
