"""Controllers for the yaw plane."""
