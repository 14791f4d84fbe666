"""The 1-DOF balancing beam of paper 000: rig parameters, nonlinear plant, linear models."""
