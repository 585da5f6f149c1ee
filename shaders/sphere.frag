#version 330 core
// Heat map on the sphere of gravity directions.
//   u_mode 0: scaled prediction variance d(x, xi) = f(x)^T M^-1 f(x)  (Ye & Su 2015, eq. 7),
//             f(x) = [x1, x2, x3, x1^2, x2^2, x3^2, x1 x2, x1 x3, x2 x3] (eq. 16-18),
//             shown on a log scale from u_scale_min (9 = G-optimal) to u_scale_max.
//   u_mode 1: angular coverage before 9 poses: angle (deg) to the nearest captured direction,
//             on a linear scale from u_scale_min to u_scale_max.
//   u_mode 2: no data yet: plain sphere.
in vec3 v_direction;

uniform int u_mode;
uniform float u_moment_inverse[81];
uniform int u_pose_count;
uniform vec3 u_poses[64];
uniform float u_scale_min;
uniform float u_scale_max;
uniform int u_stop_count;
uniform vec3 u_stops[8];
uniform vec3 u_plain_colour;

out vec4 o_colour;

vec3 colourScale(float t) {
  float s = clamp(t, 0.0, 1.0) * float(u_stop_count - 1);
  int i = min(int(floor(s)), u_stop_count - 2);
  return mix(u_stops[i], u_stops[i + 1], s - float(i));
}

float predictionVariance(vec3 x) {
  float f[9] = float[9](x.x, x.y, x.z, x.x * x.x, x.y * x.y, x.z * x.z, x.x * x.y, x.x * x.z,
                        x.y * x.z);
  float d = 0.0;
  for (int i = 0; i < 9; ++i) {
    float row = 0.0;
    for (int j = 0; j < 9; ++j) row += u_moment_inverse[i * 9 + j] * f[j];
    d += f[i] * row;
  }
  return d;
}

void main() {
  vec3 x = normalize(v_direction);
  if (u_mode == 0) {
    float d = max(predictionVariance(x), u_scale_min);
    float t = log(d / u_scale_min) / log(u_scale_max / u_scale_min);
    o_colour = vec4(colourScale(t), 1.0);
  } else if (u_mode == 1) {
    float nearest = 180.0;
    for (int i = 0; i < u_pose_count; ++i)
      nearest = min(nearest, degrees(acos(clamp(dot(x, u_poses[i]), -1.0, 1.0))));
    float t = (nearest - u_scale_min) / (u_scale_max - u_scale_min);
    o_colour = vec4(colourScale(t), 1.0);
  } else {
    o_colour = vec4(u_plain_colour, 1.0);
  }
}
