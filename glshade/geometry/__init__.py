"""Geometry in float64 numpy, no OpenGL.

orient -> normals -> keypoints -> control values -> per-triangle data (:mod:`.setup`).
"""
