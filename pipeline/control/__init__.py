"""Control: the learned model and a Cartesian baseline in a closed loop in the simulator."""
