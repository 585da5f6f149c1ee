#version 330 core
// Unit sphere of gravity directions. Each vertex carries its direction x and the heat-map
// value at x, already placed on the colour scale (0…1) by the CPU (ui/scene/heat_map.cpp): the
// scaled prediction variance d(x, xi) (Ye & Su 2015, eq. 7) or the angle to the nearest pose.
layout(location = 0) in vec3 a_direction;
layout(location = 1) in float a_value;

uniform mat4 u_view_projection;

out float v_value;

void main() {
  v_value = a_value;
  gl_Position = u_view_projection * vec4(a_direction, 1.0);
}
