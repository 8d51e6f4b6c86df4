"""Trajectory + frame index -> vertex arrays of every part (trimesh templates, numpy posing)."""
