#version 330 core
// Two-light Lambert shading with a rim, and an alpha for the ghost of the target pose.
in vec3 v_normal;
in vec3 v_position;

uniform vec3 u_colour;
uniform float u_alpha;
uniform vec3 u_eye;

out vec4 o_colour;

void main() {
  vec3 n = normalize(v_normal);
  vec3 to_eye = normalize(u_eye - v_position);
  if (dot(n, to_eye) < 0.0) n = -n;
  float key = max(dot(n, normalize(vec3(0.4, -0.6, 0.9))), 0.0);
  float fill = max(dot(n, normalize(vec3(-0.7, 0.5, 0.3))), 0.0);
  float rim = pow(1.0 - max(dot(n, to_eye), 0.0), 3.0);
  vec3 c = u_colour * (0.30 + 0.65 * key + 0.25 * fill) + vec3(0.25) * rim;
  o_colour = vec4(c, u_alpha);
}
