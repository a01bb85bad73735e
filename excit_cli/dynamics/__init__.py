"""The robot model: URDF checks and loading, regressor (H_b), base set, payload, drives."""
