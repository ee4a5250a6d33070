"""The GLSL files, installed as the package ``glshade.glsl`` (read with importlib.resources)."""
