// Meshes and orientations the renderer draws, computed without GL so they are testable.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/model/model.hpp"
#include "core/model/result.hpp"

namespace icocal::ui {

/// An indexed triangle mesh (positions and, when present, per-vertex normals).
struct TriangleMesh {
  std::vector<float> positions;        ///< x y z per vertex
  std::vector<float> normals;          ///< x y z per vertex, or empty
  std::vector<std::uint32_t> indices;  ///< three per triangle

  std::size_t vertexCount() const { return positions.size() / 3; }
  std::size_t triangleCount() const { return indices.size() / 3; }
};

/// Unit sphere as a subdivided icosahedron: 20·4^levels triangles, vertices on |x| = 1.
TriangleMesh icosphere(int levels);

/// Parses a Wavefront OBJ (v, vn, f with v, v//vn or v/vt/vn; polygons fanned into triangles).
/// Rejects missing or out-of-range indices and non-numeric fields, naming the line.
Result<TriangleMesh> parseObj(std::string_view text);

/// Rotation R of the body into the world (Z up) such that the measured specific force a
/// (body frame; it points up when the device is still) maps to +Z: the smallest such rotation,
/// so nearby readings give nearby poses. a = −Z gives a half turn about X.
Mat3 bodyToWorldFromGravity(const Vec3& a);

/// Points of the great-circle arc from a to b (both normalised), `steps` + 1 of them.
std::vector<Vec3> greatCircleArc(const Vec3& a, const Vec3& b, int steps);

/// Angle in degrees between two directions.
double angleBetweenDeg(const Vec3& a, const Vec3& b);

}  // namespace icocal::ui
