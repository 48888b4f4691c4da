"""Flight-test harness: JSBSim stepping loop, mission computer, sensors, inner loops, logs."""
