#version 330 core
// Heat map on the sphere: the interpolated scale position through the colour stops of
// ui/scene/colour_scale.cpp (piecewise linear, the same formula as ColourScale::at), or a plain
// colour before any pose (u_mode 0).
in float v_value;

uniform int u_mode;
uniform int u_stop_count;
uniform vec3 u_stops[8];
uniform vec3 u_plain_colour;

out vec4 o_colour;

vec3 colourScale(float t) {
  float s = clamp(t, 0.0, 1.0) * float(u_stop_count - 1);
  int i = min(int(floor(s)), u_stop_count - 2);
  return mix(u_stops[i], u_stops[i + 1], s - float(i));
}

void main() {
  o_colour = vec4(u_mode == 0 ? u_plain_colour : colourScale(v_value), 1.0);
}
