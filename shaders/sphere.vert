#version 330 core
// Unit sphere of gravity directions: each vertex is a direction x (and its own normal).
layout(location = 0) in vec3 a_direction;

uniform mat4 u_view_projection;

out vec3 v_direction;

void main() {
  v_direction = a_direction;
  gl_Position = u_view_projection * vec4(a_direction, 1.0);
}
