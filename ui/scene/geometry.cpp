#include "ui/scene/geometry.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <utility>

#include <Eigen/Geometry>

namespace icocal::ui {

TriangleMesh icosphere(int levels) {
  const double a = 0.5257311121191336, b = 0.8506508083520400;
  std::vector<Vec3> v = {{-a, b, 0},  {a, b, 0},  {-a, -b, 0}, {a, -b, 0}, {0, -a, b},  {0, a, b},
                         {0, -a, -b}, {0, a, -b}, {b, 0, -a},  {b, 0, a},  {-b, 0, -a}, {-b, 0, a}};
  std::vector<std::uint32_t> f = {0, 11, 5, 0, 5,  1,  0,  1,  7,  0,  7, 10, 0, 10, 11,
                                  1, 5,  9, 5, 11, 4,  11, 10, 2,  10, 7, 6,  7, 1,  8,
                                  3, 9,  4, 3, 4,  2,  3,  2,  6,  3,  6, 8,  3, 8,  9,
                                  4, 9,  5, 2, 4,  11, 6,  2,  10, 8,  6, 7,  9, 8,  1};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoints;
    auto midpoint = [&](std::uint32_t i, std::uint32_t j) {
      const auto key = std::minmax(i, j);
      auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      v.push_back((v[i] + v[j]).normalized());
      const auto index = static_cast<std::uint32_t>(v.size() - 1);
      midpoints.emplace(key, index);
      return index;
    };
    std::vector<std::uint32_t> next;
    next.reserve(f.size() * 4);
    for (std::size_t t = 0; t < f.size(); t += 3) {
      const std::uint32_t i = f[t], j = f[t + 1], k = f[t + 2];
      const std::uint32_t ij = midpoint(i, j), jk = midpoint(j, k), ki = midpoint(k, i);
      next.insert(next.end(), {i, ij, ki, j, jk, ij, k, ki, jk, ij, jk, ki});
    }
    f = std::move(next);
  }
  TriangleMesh m;
  for (const Vec3& p : v) {
    const Vec3 n = p.normalized();
    for (int c = 0; c < 3; ++c) {
      m.positions.push_back(static_cast<float>(n[c]));
      m.normals.push_back(static_cast<float>(n[c]));
    }
  }
  m.indices = std::move(f);
  return m;
}

namespace {

bool parseFloat(std::string_view s, float& out) {
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && ptr == end && std::isfinite(out);
}

std::vector<std::string_view> splitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

/// Parses a 1-based OBJ index (negative = relative to the end) into 0-based.
bool parseIndex(std::string_view s, std::size_t count, std::size_t& out) {
  long value = 0;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, value);
  if (ec != std::errc() || ptr != end || value == 0) return false;
  const long resolved = value > 0 ? value - 1 : static_cast<long>(count) + value;
  if (resolved < 0 || static_cast<std::size_t>(resolved) >= count) return false;
  out = static_cast<std::size_t>(resolved);
  return true;
}

}  // namespace

Result<TriangleMesh> parseObj(std::string_view text) {
  std::vector<Vec3> positions, normals;
  std::vector<std::pair<std::size_t, long>> corners;  // position index, normal index or −1
  std::vector<std::uint32_t> triangles;               // indices into corners
  std::size_t line_number = 0;
  auto fail = [&](const std::string& why) {
    return Error{"OBJ line " + std::to_string(line_number) + ": " + why};
  };
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    const auto words = splitWords(line);
    if (words.empty() || words[0][0] == '#') {
      if (end == text.size()) break;
      continue;
    }
    if (words[0] == "v" || words[0] == "vn") {
      if (words.size() < 4) return fail("expected three coordinates");
      Vec3 p;
      for (int c = 0; c < 3; ++c) {
        float value = 0.0f;
        if (!parseFloat(words[c + 1], value))
          return fail("not a number: " + std::string(words[c + 1]));
        p[c] = value;
      }
      (words[0] == "v" ? positions : normals).push_back(p);
    } else if (words[0] == "f") {
      if (words.size() < 4) return fail("a face needs at least three corners");
      std::vector<std::uint32_t> face;
      for (std::size_t w = 1; w < words.size(); ++w) {
        const std::string_view corner = words[w];
        const std::size_t slash = corner.find('/');
        std::size_t position = 0;
        if (!parseIndex(corner.substr(0, slash), positions.size(), position))
          return fail("bad vertex index in '" + std::string(corner) + "'");
        long normal = -1;
        if (slash != std::string_view::npos) {
          const std::size_t slash2 = corner.find('/', slash + 1);
          if (slash2 != std::string_view::npos && slash2 + 1 < corner.size()) {
            std::size_t n = 0;
            if (!parseIndex(corner.substr(slash2 + 1), normals.size(), n))
              return fail("bad normal index in '" + std::string(corner) + "'");
            normal = static_cast<long>(n);
          }
        }
        corners.emplace_back(position, normal);
        face.push_back(static_cast<std::uint32_t>(corners.size() - 1));
      }
      for (std::size_t k = 1; k + 1 < face.size(); ++k)
        triangles.insert(triangles.end(), {face[0], face[k], face[k + 1]});
    }
    if (end == text.size()) break;
  }
  if (triangles.empty()) return Error{"OBJ has no faces"};
  TriangleMesh m;
  bool all_normals =
      std::all_of(corners.begin(), corners.end(), [](const auto& c) { return c.second >= 0; });
  for (const auto& [position, normal] : corners) {
    for (int c = 0; c < 3; ++c) m.positions.push_back(static_cast<float>(positions[position][c]));
    if (all_normals)
      for (int c = 0; c < 3; ++c) m.normals.push_back(static_cast<float>(normals[normal][c]));
  }
  if (!all_normals) {  // flat normals from the faces
    m.normals.assign(m.positions.size(), 0.0f);
    for (std::size_t t = 0; t < triangles.size(); t += 3) {
      auto p = [&](std::uint32_t i) {
        return Vec3(m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]);
      };
      const Vec3 n =
          (p(triangles[t + 1]) - p(triangles[t])).cross(p(triangles[t + 2]) - p(triangles[t]));
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) m.normals[3 * triangles[t + k] + c] += static_cast<float>(n[c]);
    }
  }
  m.indices = std::move(triangles);
  return m;
}

Mat3 bodyToWorldFromGravity(const Vec3& a) {
  const double n = a.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return Mat3::Identity();
  const Vec3 up = a / n;
  if (up.z() < -1.0 + 1e-9) return Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  return Eigen::Quaterniond::FromTwoVectors(up, Vec3::UnitZ()).toRotationMatrix();
}

std::vector<Vec3> greatCircleArc(const Vec3& a, const Vec3& b, int steps) {
  const Vec3 u = a.normalized(), w = b.normalized();
  std::vector<Vec3> points;
  const double angle = std::acos(std::clamp(u.dot(w), -1.0, 1.0));
  for (int i = 0; i <= steps; ++i) {
    const double t = static_cast<double>(i) / steps;
    if (angle < 1e-6) {
      points.push_back(u);
    } else if (M_PI - angle < 1e-6) {  // antipodal: any great circle; go through a normal
      Vec3 normal = u.unitOrthogonal();
      points.push_back(Eigen::AngleAxisd(M_PI * t, normal) * u);
    } else {
      points.push_back((std::sin((1 - t) * angle) * u + std::sin(t * angle) * w) / std::sin(angle));
    }
  }
  return points;
}

double angleBetweenDeg(const Vec3& a, const Vec3& b) {
  const double n = a.norm() * b.norm();
  if (!(n > 0.0)) return NAN;
  return std::acos(std::clamp(a.dot(b) / n, -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace icocal::ui
