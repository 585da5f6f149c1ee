#include <cmath>
#include <random>

#include <Eigen/LU>

#include <gtest/gtest.h>

#include "core/model/design.hpp"
#include "ui/desktop/layout.hpp"
#include "ui/render/embedded.hpp"
#include "ui/scene/camera.hpp"
#include "ui/scene/colour_scale.hpp"
#include "ui/scene/geometry.hpp"

namespace icocal::ui {
namespace {

TEST(OrbitCamera, OriginProjectsToTheCentre) {
  OrbitCamera c;
  const ScreenPoint s = c.project(Vec3::Zero(), 640, 480);
  EXPECT_NEAR(s.x, 320, 1e-3);
  EXPECT_NEAR(s.y, 240, 1e-3);
}

TEST(OrbitCamera, WorldUpIsUpOnScreenAndTheNearSideFacesTheCamera) {
  OrbitCamera c;
  const ScreenPoint top = c.project(Vec3::UnitZ(), 640, 480);
  const ScreenPoint bottom = c.project(-Vec3::UnitZ(), 640, 480);
  EXPECT_LT(top.y, bottom.y);
  const glm::vec3 e = c.eye();
  const Vec3 towards = Vec3(e.x, e.y, e.z).normalized();
  EXPECT_TRUE(c.facesCamera(towards));
  EXPECT_FALSE(c.facesCamera(-towards));
  EXPECT_TRUE(c.project(towards, 640, 480).in_front);
  EXPECT_LT(c.project(towards, 640, 480).depth, c.project(-towards, 640, 480).depth);
}

TEST(OrbitCamera, OrbitClampsPitchZoomClampsDistanceResetRestores) {
  OrbitCamera c;
  EXPECT_FALSE(c.moved());
  c.orbit(0, 10000);
  EXPECT_FLOAT_EQ(c.pitch_deg, 89.0f);
  c.orbit(0, -100000);
  EXPECT_FLOAT_EQ(c.pitch_deg, -89.0f);
  c.zoom(1000);
  EXPECT_FLOAT_EQ(c.distance, OrbitCamera::kMinDistance);
  c.zoom(-1000);
  EXPECT_FLOAT_EQ(c.distance, OrbitCamera::kMaxDistance);
  EXPECT_TRUE(c.moved());
  c.reset();
  EXPECT_FALSE(c.moved());
}

TEST(OrbitCamera, DefaultViewSeparatesAllTwelveMarkers) {
  // The GUI test checks every marker's colour in the default view, so no two may overlap.
  OrbitCamera c;
  const auto& t = icosahedronTargets();
  for (int i = 0; i < kTargetCount; ++i)
    for (int j = i + 1; j < kTargetCount; ++j) {
      const ScreenPoint a = c.project(t[i], 546, 475), b = c.project(t[j], 546, 475);
      EXPECT_GT(std::hypot(a.x - b.x, a.y - b.y), 26.0) << "targets " << i + 1 << " and " << j + 1;
    }
}

TEST(Icosphere, VerticesOnTheUnitSphere) {
  for (int level = 0; level < 4; ++level) {
    const TriangleMesh m = icosphere(level);
    EXPECT_EQ(m.vertexCount(), 10u * (1u << (2 * level)) + 2u);
    EXPECT_EQ(m.triangleCount(), 20u * (1u << (2 * level)));
    for (std::size_t v = 0; v < m.vertexCount(); ++v)
      EXPECT_NEAR(std::hypot(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]),
                  1.0, 1e-6);
  }
}

TEST(ParseObj, ReadsFacesWithNormalsAndFansPolygons) {
  const auto m =
      parseObj("# a quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n");
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->triangleCount(), 2u);
  EXPECT_EQ(m->normals.size(), m->positions.size());
  EXPECT_FLOAT_EQ(m->normals[2], 1.0f);
}

TEST(ParseObj, RefusesBadInputNamingTheLine) {
  const auto bad_index = parseObj("v 0 0 0\nv 1 0 0\nf 1 2 3\n");
  ASSERT_FALSE(bad_index.ok());
  EXPECT_NE(bad_index.error().message.find("line 3"), std::string::npos);
  const auto bad_number = parseObj("v 0 zero 0\n");
  ASSERT_FALSE(bad_number.ok());
  EXPECT_NE(bad_number.error().message.find("line 1"), std::string::npos);
  EXPECT_FALSE(parseObj("v 0 0 0\n").ok());  // no faces
  EXPECT_FALSE(parseObj("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").ok());
}

TEST(Embedded, ShadersAndTheBodyMeshAreEmbedded) {
  for (const char* name : {"shaders/sphere.vert", "shaders/sphere.frag", "shaders/line.vert",
                           "shaders/line.frag", "shaders/body.vert", "shaders/body.frag"}) {
    const auto text = embeddedFile(name);
    ASSERT_TRUE(text) << name;
    EXPECT_EQ(text->rfind("#version 330 core", 0), 0u) << name;
  }
  const auto obj = embeddedFile("assets/meshes/wearable.obj");
  ASSERT_TRUE(obj);
  const auto mesh = parseObj(*obj);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_GT(mesh->triangleCount(), 1000u);
  EXPECT_FALSE(embeddedFile("shaders/missing.frag"));
}

TEST(BodyPose, MeasuredGravityMapsToWorldUp) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n;
  for (int i = 0; i < 200; ++i) {
    const Vec3 a(n(rng), n(rng), n(rng));
    const Mat3 r = bodyToWorldFromGravity(a * 0.98);
    EXPECT_NEAR((r * a.normalized() - Vec3::UnitZ()).norm(), 0.0, 1e-9);
    EXPECT_NEAR((r.transpose() * r - Mat3::Identity()).norm(), 0.0, 1e-9);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-9);
  }
  EXPECT_NEAR((bodyToWorldFromGravity(-Vec3::UnitZ()) * -Vec3::UnitZ() - Vec3::UnitZ()).norm(), 0,
              1e-9);
  EXPECT_TRUE(bodyToWorldFromGravity(Vec3(NAN, 0, 0)).isIdentity());
}

TEST(GreatCircleArc, RunsFromStartToEndOnTheSphere) {
  const auto arc = greatCircleArc(Vec3::UnitX(), Vec3::UnitY(), 10);
  ASSERT_EQ(arc.size(), 11u);
  EXPECT_NEAR((arc.front() - Vec3::UnitX()).norm(), 0, 1e-12);
  EXPECT_NEAR((arc.back() - Vec3::UnitY()).norm(), 0, 1e-12);
  for (const Vec3& p : arc) EXPECT_NEAR(p.norm(), 1.0, 1e-12);
  const auto antipodal = greatCircleArc(Vec3::UnitZ(), -Vec3::UnitZ(), 8);
  EXPECT_NEAR((antipodal.back() + Vec3::UnitZ()).norm(), 0, 1e-9);
  EXPECT_NEAR(angleBetweenDeg(Vec3::UnitX(), Vec3::UnitY()), 90.0, 1e-12);
}

TEST(ColourScale, EndsAtItsStopsAndPacksForImGui) {
  const Rgb lo = ColourScale::at(-1.0f), hi = ColourScale::at(2.0f);
  EXPECT_FLOAT_EQ(lo.b, ColourScale::stops().front().b);
  EXPECT_FLOAT_EQ(hi.r, ColourScale::stops().back().r);
  const Rgb mid = ColourScale::at(0.5f);
  EXPECT_GT(mid.r, lo.r);
  EXPECT_EQ(packColour({1, 0, 0}), 0xff0000ffu);
  EXPECT_EQ(packColour({0, 0, 1}, 0.0f), 0x00ff0000u);
  EXPECT_NE(packColour(targetColour(TargetState::kCaptured)),
            packColour(targetColour(TargetState::kPending)));
}

double area(const Rect& r) {
  return static_cast<double>(r.w) * r.h;
}

double overlap(const Rect& a, const Rect& b) {
  const double w = std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x);
  const double h = std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y);
  return w > 0 && h > 0 ? w * h : 0.0;
}

TEST(UncoveredRects, AHoleInTheMiddleLeavesFourRectanglesAroundIt) {
  const std::vector<Rect> gaps = uncoveredRects({0, 0, 100, 50}, {{20, 10, 60, 30}});
  ASSERT_EQ(gaps.size(), 4u);  // the top row, left and right of the hole, the bottom row
  double total = 0;
  for (const Rect& g : gaps) {
    total += area(g);
    EXPECT_EQ(overlap(g, {20, 10, 60, 30}), 0.0);
  }
  EXPECT_DOUBLE_EQ(total, 100.0 * 50.0 - 60.0 * 30.0);
  EXPECT_TRUE(uncoveredRects({0, 0, 10, 10}, {{-5, -5, 20, 20}}).empty());
}

TEST(UncoveredRects, TheGapsAndThePanelsTileTheWindowAtEachSize) {
  // The frame paints only the gaps in the window's colour: a panel missed or a gap painted
  // twice would show as a wrong background.
  for (const auto& [w, h] :
       {std::pair{1024.0f, 700.0f}, {1280.0f, 800.0f}, {1920.0f, 1080.0f}, {3840.0f, 2160.0f}}) {
    const Layout l = computeLayout(w, h, 24.0f, w / 1280.0f, Settings{});
    const std::vector<Rect> panels = {l.device_panel, l.capture_panel, l.sphere_view,
                                      l.device_view,  l.results_panel, l.export_panel};
    const std::vector<Rect> gaps = uncoveredRects({0, 0, w, h}, panels);
    double total = 0;
    for (const Rect& p : panels) total += area(p);
    for (std::size_t i = 0; i < gaps.size(); ++i) {
      total += area(gaps[i]);
      for (const Rect& p : panels) EXPECT_EQ(overlap(gaps[i], p), 0.0) << w << "x" << h;
      for (std::size_t j = i + 1; j < gaps.size(); ++j) EXPECT_EQ(overlap(gaps[i], gaps[j]), 0.0);
    }
    EXPECT_NEAR(total, static_cast<double>(w) * h, 1e-3 * w * h * 1e-3) << w << "x" << h;
    EXPECT_LE(gaps.size(), 40u);  // strips of the edges' grid, not one per pixel row
  }
}

}  // namespace
}  // namespace icocal::ui
