// The gyroscope model and the turn integrator (see gyro_model.hpp).
#include "core/model/gyro_model.hpp"

#include <algorithm>

#include <Eigen/Geometry>

namespace icocal {

GyroParams GyroCalibration::toParams() const {
  GyroParams p;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) p(3 * r + c) = T(r, c);
  p.tail<3>() = b;
  return p;
}

GyroCalibration GyroCalibration::fromParams(const GyroParams& p, const GyroCalibration& rest) {
  GyroCalibration g = rest;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) g.T(r, c) = p(3 * r + c);
  g.b = p.tail<3>();
  return g;
}

GyroCalibration GyroCalibration::fromParams(const GyroParams& p) {
  return fromParams(p, GyroCalibration{});
}

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Mat3 rotationFromVector(const Vec3& phi) {
  const double angle = phi.norm();
  if (angle < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
}

Vec3 rotationVector(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

double angleDeg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDegToRad;
}

namespace {

// Right Jacobian of SO(3): exp(φ + δ) ≈ exp(φ) exp(J_r(φ) δ).
Mat3 rightJacobian(const Vec3& phi) {
  const double a = phi.norm();
  const Mat3 K = skew(phi);
  if (a < 1e-6) return Mat3::Identity() - 0.5 * K + K * K / 6.0;
  return Mat3::Identity() - (1.0 - std::cos(a)) / (a * a) * K +
         (a - std::sin(a)) / (a * a * a) * K * K;
}

// dω/dp of ω = T (w + b) (°/s per term): T row-major, then b.
Mat3x12 rateJacobian(const Mat3& T, const Vec3& wb) {
  Mat3x12 d = Mat3x12::Zero();
  for (int r = 0; r < 3; ++r) d.block<1, 3>(r, 3 * r) = wb.transpose();
  d.block<3, 3>(0, 9) = T;
  return d;
}

}  // namespace

namespace {

// The increment of one interval: φ = ½(ωᵢ + ωᵢ₊₁)Δt + (Δt²/12) ωᵢ × ωᵢ₊₁ (rad), ω = T(w + bias).
Vec3 incrementOf(const RateSample& a, const RateSample& b, const Mat3& T, const Vec3& bias) {
  const double dt = b.t - a.t;
  const Vec3 wa = T * (a.w + bias) * kDegToRad, wb = T * (b.w + bias) * kDegToRad;
  return 0.5 * (wa + wb) * dt + (dt * dt / 12.0) * wa.cross(wb);
}

Eigen::Quaterniond quaternionOf(const Vec3& phi) {
  const double angle = phi.norm();
  return angle < 1e-300 ? Eigen::Quaterniond::Identity()
                        : Eigen::Quaterniond(Eigen::AngleAxisd(angle, phi / angle));
}

}  // namespace

Mat3 windowAverage(std::span<const RateSample> window, const GyroCalibration& c,
                   double temperature_c) {
  if (window.size() < 2) return Mat3::Identity();
  const Vec3 bias = c.bias(temperature_c);
  const std::size_t m = window.size() / 2;
  Mat3 sum = Mat3::Identity();  // the middle sample itself
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (std::size_t j = m + 1; j < window.size(); ++j) {  // R(mid → tⱼ) = E_m ⋯ E_{j−1}
    q = (q * quaternionOf(incrementOf(window[j - 1], window[j], c.T, bias))).normalized();
    sum += q.toRotationMatrix().transpose();
  }
  q = Eigen::Quaterniond::Identity();
  for (std::size_t j = m; j-- > 0;) {  // R(mid → tⱼ)ᵀ = E_j ⋯ E_{m−1}
    q = (quaternionOf(incrementOf(window[j], window[j + 1], c.T, bias)) * q).normalized();
    sum += q.toRotationMatrix();
  }
  return sum / double(window.size());
}

TurnRotation integrateTurn(std::span<const RateSample> samples, const GyroCalibration& c,
                           double temperature_c, bool with_jacobian) {
  TurnRotation out;
  if (samples.size() < 2) return out;
  const Vec3 bias = c.bias(temperature_c);
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Vec3 w_prev = samples[0].w + bias;
  Vec3 omega_prev = c.T * w_prev;  // °/s
  for (std::size_t i = 1; i < samples.size(); ++i) {
    const double dt = samples[i].t - samples[i - 1].t;
    const Vec3 w_next = samples[i].w + bias;
    const Vec3 omega_next = c.T * w_next;
    const Vec3 mean = 0.5 * (omega_prev + omega_next) * kDegToRad;
    const Vec3 a = omega_prev * kDegToRad, b = omega_next * kDegToRad;
    const Vec3 phi = mean * dt + (dt * dt / 12.0) * a.cross(b);
    const double angle = phi.norm();
    const Eigen::Quaterniond step =
        angle < 1e-300 ? Eigen::Quaterniond::Identity()
                       : Eigen::Quaterniond(Eigen::AngleAxisd(angle, phi / angle));
    q = q * step;
    if ((i & 63) == 0) q.normalize();
    if (with_jacobian) {
      const Mat3x12 d_prev = rateJacobian(c.T, w_prev) * kDegToRad;
      const Mat3x12 d_next = rateJacobian(c.T, w_next) * kDegToRad;
      const Mat3x12 d_phi = 0.5 * dt * (d_prev + d_next) +
                            (dt * dt / 12.0) * (skew(a) * d_next - skew(b) * d_prev);
      out.G += q.normalized().toRotationMatrix() * rightJacobian(phi) * d_phi;
    }
    w_prev = w_next;
    omega_prev = omega_next;
  }
  out.R = q.normalized().toRotationMatrix();
  return out;
}

}  // namespace icocal
