"""The kinematic centipede simulator: job models -> Trajectory. Imports numpy only."""
