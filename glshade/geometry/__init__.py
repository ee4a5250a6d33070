"""Geometry in float64 numpy, no OpenGL.

normals -> keypoints -> control values -> per-triangle data (:mod:`.prepare`).
"""
