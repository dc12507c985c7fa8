"""IMU triads: three gyros and three accelerometers, calibrated together from real recordings."""
