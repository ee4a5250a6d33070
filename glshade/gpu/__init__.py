"""The OpenGL side: contexts, GLSL preprocessing and the program cache, the renderer."""
