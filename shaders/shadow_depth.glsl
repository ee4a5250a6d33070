#version 330 core
// The shadow pass (glshade/gpu/shadows.py): every mesh's positions, in the shader's frame,
// through one face's view-projection into a depth-only target. Nothing is shaded.
#if defined VERTEX_SHADER
in vec3 in_position;
uniform mat4 u_light_mvp;
void main() { gl_Position = u_light_mvp * vec4(in_position, 1.0); }
#elif defined FRAGMENT_SHADER
void main() {}
#endif
