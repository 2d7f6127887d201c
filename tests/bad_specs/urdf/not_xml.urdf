This is the robot's description, to be written.
