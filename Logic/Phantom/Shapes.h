#pragma once
// Analytic solids for the digital phantoms. Each gives a signed bound: negative inside,
// positive outside, and |bound(p)| <= distance from p to the surface (1-Lipschitz). That
// is all the voxeliser needs to tell voxels fully inside or outside from edge voxels,
// which it supersamples. Coordinates are physical (mm); shapes are axis-aligned in it.
#include "Geometry/RigidTransform.h"

#include <algorithm>
#include <cmath>
#include <memory>

namespace mtfn::phantom {

struct Box3 {
  Vec3 lo, hi; ///< mm
};

class Shape {
public:
  virtual ~Shape() = default;
  virtual double bound(const Vec3& p) const = 0;
  virtual Box3 box() const = 0; ///< axis-aligned bounding box (mm)
};

class Sphere final : public Shape {
public:
  Sphere(const Vec3& c, double r) : c_(c), r_(r) {}
  double bound(const Vec3& p) const override { return (p - c_).norm() - r_; }
  Box3 box() const override { return {c_.array() - r_, c_.array() + r_}; }

private:
  Vec3 c_;
  double r_;
};

/// Axis-aligned ellipsoid with semi-axes r. Bound (|q| - 1) * min(r), q = (p - c) / r.
class Ellipsoid final : public Shape {
public:
  Ellipsoid(const Vec3& c, const Vec3& r) : c_(c), r_(r) {}
  double bound(const Vec3& p) const override { return ((p - c_).cwiseQuotient(r_).norm() - 1.0) * r_.minCoeff(); }
  Box3 box() const override { return {c_ - r_, c_ + r_}; }

private:
  Vec3 c_, r_;
};

class Block final : public Shape {
public:
  Block(const Vec3& centre, const Vec3& size) : c_(centre), h_(size / 2) {}
  double bound(const Vec3& p) const override { return ((p - c_).cwiseAbs() - h_).maxCoeff(); }
  Box3 box() const override { return {c_ - h_, c_ + h_}; }

private:
  Vec3 c_, h_;
};

/// Elliptic cylinder along z: semi-axes (rx, ry), from z0 to z1.
class EllipticCylinder final : public Shape {
public:
  EllipticCylinder(double cx, double cy, double rx, double ry, double z0, double z1)
      : c_(cx, cy), r_(rx, ry), zc_((z0 + z1) / 2), hz_((z1 - z0) / 2) {}
  double bound(const Vec3& p) const override {
    const double radial = ((Vec2(p.x(), p.y()) - c_).cwiseQuotient(r_).norm() - 1.0) * r_.minCoeff();
    return std::max(radial, std::abs(p.z() - zc_) - hz_);
  }
  Box3 box() const override {
    return {Vec3(c_.x() - r_.x(), c_.y() - r_.y(), zc_ - hz_), Vec3(c_.x() + r_.x(), c_.y() + r_.y(), zc_ + hz_)};
  }

private:
  Vec2 c_, r_;
  double zc_, hz_;
};

/// A wire: the points within radius r of the segment [a, b] (exact distance).
class Capsule final : public Shape {
public:
  Capsule(const Vec3& a, const Vec3& b, double r) : a_(a), b_(b), r_(r) {}
  double bound(const Vec3& p) const override {
    const Vec3 ab = b_ - a_;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a_).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return (p - (a_ + t * ab)).norm() - r_;
  }
  Box3 box() const override { return {a_.cwiseMin(b_).array() - r_, a_.cwiseMax(b_).array() + r_}; }

private:
  Vec3 a_, b_;
  double r_;
};

} // namespace mtfn::phantom
