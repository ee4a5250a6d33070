"""Images in and out (sRGB, PNG, heat maps, grids) and the shading error metrics; no OpenGL."""
