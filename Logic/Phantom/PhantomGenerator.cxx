#include "Phantom/PhantomGenerator.h"

#include "Core/Error.h"
#include "Phantom/Voxelizer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <vector>

namespace mtfn {

using namespace phantom;

namespace {

constexpr float kAirHU = -1000.0f;

/// An empty (air) grid whose centre lies at `centre` (mm).
VolumeF makeGrid(const PhantomGrid& g, const Vec3& centre) {
  std::ostringstream err;
  if (g.size[0] <= 0 || g.size[1] <= 0 || g.size[2] <= 0)
    err << "phantom grid size " << g.size[0] << "x" << g.size[1] << "x" << g.size[2] << " has no voxels";
  else if (!g.spacing.allFinite() || g.spacing.minCoeff() <= 0)
    err << "phantom grid spacing (" << g.spacing.transpose() << ") mm is not positive";
  else if ((g.direction.transpose() * g.direction - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
           g.direction.determinant() < 0)
    err << "phantom grid direction is not a rotation";
  else if (g.supersampling < 1 || g.supersampling > 16)
    err << "phantom supersampling " << g.supersampling << " is outside 1..16";
  if (!err.str().empty()) throw InputError(err.str());
  VolumeF v(g.size, g.spacing, Vec3::Zero(), g.direction, kAirHU);
  v.origin = centre - (v.center() - v.origin);
  return v;
}

/// Growing bounding box of the bodies a phantom holds (mm).
struct Bounds {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  void add(const Vec3& centre, const Vec3& halfSize) {
    lo = lo.cwiseMin(centre - halfSize);
    hi = hi.cwiseMax(centre + halfSize);
  }
  Vec3 centre() const { return (lo + hi) / 2; }
};

Vec3 extent(const PhantomGrid& g) {
  return Vec3(g.size[0] * g.spacing.x(), g.size[1] * g.spacing.y(), g.size[2] * g.spacing.z());
}

/// Rectangular coil loops in the FG slab: a faint, regular shadow like the FG's windings.
void paintCoils(Voxelizer& vox, const FrameDefinition::Plate& slab) {
  const double z = slab.center.z();
  const double wire = 0.4; // mm radius of a trace
  const float hu = 1200.0f;
  for (double half : coilLoopHalfSizes(slab)) {
    const Vec3 c = slab.center;
    const Vec3 corners[4] = {c + Vec3(-half, -half, 0), c + Vec3(half, -half, 0), c + Vec3(half, half, 0),
                             c + Vec3(-half, half, 0)};
    for (int s = 0; s < 4; ++s) {
      Vec3 a = corners[s], b = corners[(s + 1) % 4];
      a.z() = b.z() = z;
      vox.paint(Capsule(a, b, wire), hu);
    }
  }
}

void paintFrame(Voxelizer& vox, const FrameDefinition& frame) {
  for (const auto& p : frame.plates) {
    vox.paint(Block(p.center, p.size), static_cast<float>(p.hu));
    if (p.material == "fg") paintCoils(vox, p);
  }
  for (const Fiducial& f : frame.fiducials)
    vox.paint(Sphere(f.center, f.diameter / 2), static_cast<float>(frame.fiducialHU));
}

} // namespace

VolumeF generateFramePhantom(const FrameDefinition& frame, const PhantomGrid& grid) {
  if (frame.fiducials.empty()) throw InputError("frame definition has no fiducials");
  // Centre the grid on the frame's bodies (plates and spheres).
  Bounds bounds;
  for (const auto& f : frame.fiducials) bounds.add(f.center, Vec3::Constant(f.diameter / 2));
  for (const auto& p : frame.plates) bounds.add(p.center, p.size / 2);
  VolumeF v = makeGrid(grid, bounds.centre());
  Voxelizer vox(v, grid.supersampling, grid.threads);
  paintFrame(vox, frame);
  return v;
}

VolumeF generatePyramidPhantom(const PyramidDefinition& pyramid, const FrameDefinition* frame,
                               const PhantomGrid& grid) {
  if (pyramid.spheres.empty()) throw InputError("pyramid definition has no spheres");
  Bounds bounds;
  for (const auto& s : pyramid.steps) bounds.add(s.center, s.size / 2);
  for (const auto& s : pyramid.spheres) bounds.add(s.center, Vec3::Constant(s.diameter / 2));
  if (frame)
    for (const auto& p : frame->plates) bounds.add(p.center, p.size / 2);
  VolumeF v = makeGrid(grid, bounds.centre());
  Voxelizer vox(v, grid.supersampling, grid.threads);
  if (frame) paintFrame(vox, *frame);
  for (const auto& s : pyramid.steps) vox.paint(Block(s.center, s.size), static_cast<float>(pyramid.bodyHU));
  for (const auto& s : pyramid.spheres)
    vox.paint(Sphere(s.center, s.diameter / 2), static_cast<float>(pyramid.sphereHU));
  return v;
}

VolumeF generateTorsoPhantom(const PhantomGrid& grid, TorsoPhantomInfo* info) {
  // Dimensions are those of an adult abdomen on the paper's grid (292 x 224 x 398 mm);
  // a smaller grid scales the whole anatomy by s so it always fits.
  const Vec3 ext = extent(grid);
  const double s = std::min(ext.x() / 292.0, ext.y() / 224.0);
  VolumeF v = makeGrid(grid, Vec3::Zero());
  Voxelizer vox(v, grid.supersampling, grid.threads);
  const double z0 = -ext.z() / 2 - 5, z1 = ext.z() / 2 + 5; // beyond the grid: no end caps

  // Body: subcutaneous fat, then muscle/organs.
  vox.paint(EllipticCylinder(0, 0, 134 * s, 98 * s, z0, z1), -90.0f);
  vox.paint(EllipticCylinder(0, 2 * s, 120 * s, 86 * s, z0, z1), 45.0f);

  // Spine: vertebral bodies (cortical shell, cancellous core) separated by discs, plus
  // posterior elements. Centre line at y = +45 mm (posterior), x = 0. Identical vertebrae
  // would make the spine exactly periodic, and a registration one vertebra (32 mm) off
  // would cost as little as the right one. So, as in a real spine, the vertebrae grow
  // caudally (size factor 1 - 0.025 n for vertebra n above the centre, linear, at least
  // 0.5), and each one's body height, disc, spinous process and
  // transverse processes vary irregularly (a fixed hash of its index: the same phantom on
  // every machine). The growth alone is not enough: a vertebra 2.5 % larger looks like
  // its neighbour moved 2.5 % nearer the source.
  const double spineY = 45 * s, period = 32 * s, bodyH = 24 * s, growth = 0.025;
  const auto irregular = [](int n, int k) { // in [-1, 1), splitmix64 of (vertebra, property)
    std::uint64_t z = static_cast<std::uint64_t>(n + 1000) * 16 + static_cast<std::uint64_t>(k) + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) / 4503599627370496.0 - 1; // 2^52
  };
  struct Vertebra {
    double z, g, height, spinousX, transverse;
  };
  const auto vertebra = [&](int id) {                // id 0 at z = 0, > 0 cranial
    const double g = std::max(0.5, 1 - growth * id); // a grid metres long must not shrink them to nothing
    return Vertebra{0, g, bodyH * g * (1 + 0.08 * irregular(id, 0)), 2.5 * s * irregular(id, 2),
                    30 * g * s * (1 + 0.12 * irregular(id, 3))};
  };
  std::vector<Vertebra> vertebrae{vertebra(0)};
  for (int dir : {1, -1}) { // outwards until a vertebra, processes included, lies wholly beyond the grid
    Vertebra previous = vertebrae.front();
    for (int n = 1; std::abs(previous.z) - previous.height / 2 - 15 * s <= ext.z() / 2; ++n) {
      Vertebra v = vertebra(dir * n);
      const double disc = (period - bodyH) * v.g * (1 + 0.3 * irregular(dir * n, 1)); // towards the centre
      v.z = previous.z + dir * (previous.height / 2 + disc + v.height / 2);
      vertebrae.push_back(v);
      previous = v;
    }
  }
  std::sort(vertebrae.begin(), vertebrae.end(), [](const Vertebra& a, const Vertebra& b) { return a.z < b.z; });
  for (size_t k = 0; k + 1 < vertebrae.size(); ++k) { // discs between neighbours, then the bones over them
    const Vertebra &lo = vertebrae[k], &hi = vertebrae[k + 1];
    const double gd = 0.5 * (lo.g + hi.g) * s;
    vox.paint(EllipticCylinder(0, spineY, 20 * gd, 15 * gd, lo.z + lo.height / 2, hi.z - hi.height / 2), 80.0f);
  }
  for (const Vertebra& v : vertebrae) {
    const double gs = v.g * s, zc = v.z, h = v.height;
    vox.paint(EllipticCylinder(0, spineY, 21 * gs, 16 * gs, zc - h / 2, zc + h / 2), 700.0f);
    vox.paint(EllipticCylinder(0, spineY, 18.5 * gs, 13.5 * gs, zc - h / 2 + 1.5 * s, zc + h / 2 - 1.5 * s), 220.0f);
    // Pedicles, laminae (with the transverse processes) and the spinous process.
    for (double side : {-1.0, 1.0})
      vox.paint(Block(Vec3(side * 12 * gs, spineY + 20 * s, zc), Vec3(7 * gs, 14 * s, 12 * gs)), 650.0f);
    vox.paint(Block(Vec3(0, spineY + 30 * s, zc), Vec3(v.transverse, 7 * s, 14 * gs)), 650.0f);
    vox.paint(Block(Vec3(v.spinousX, spineY + 42 * s, zc - 3 * gs), Vec3(7 * s, 20 * s, 10 * gs)), 650.0f);
    if (info && std::abs(zc) < ext.z() / 2 - period / 2) info->boneTargets.push_back(Vec3(0, spineY, zc));
  }

  // Aorta with contrast, anterior-left of the spine, an aneurysm sac around it, an
  // endoleak, two feeding (lumbar) vessels and a stent in the lumen.
  const double ax = 15 * s, ay = 14 * s, ar = 11 * s;
  const double sacH = std::min(50 * s, ext.z() / 2 - 5 * s);
  vox.paint(Ellipsoid(Vec3(ax, ay - 8 * s, 0), Vec3(30 * s, 27 * s, sacH)), 60.0f);
  vox.paint(EllipticCylinder(ax, ay, ar, ar, z0, z1), 330.0f);
  vox.paint(Ellipsoid(Vec3(ax + 16 * s, ay - 14 * s, 8 * s), Vec3(7 * s, 6 * s, 12 * s)), 260.0f);
  for (double side : {-1.0, 1.0}) {
    const Vec3 a(ax + side * 14 * s, ay + 4 * s, 8 * s), b(ax + side * 40 * s, spineY + 10 * s, -4 * s);
    vox.paint(Capsule(a, b, 1.6 * s), 300.0f);
  }
  // Stent: two families of 4 helical wires on the lumen wall; they cross at known points
  // (registration targets, as the paper uses stent intersections).
  const double stentR = 10.2 * s, pitch = 80 * s, halfLen = std::min(45 * s, sacH - 4 * s);
  const int wires = 4;
  const double wireR = std::max(0.25, 0.25 * s);
  const int segPerTurn = 72;
  for (int family : {+1, -1}) {
    for (int w = 0; w < wires; ++w) {
      const double phase = 2 * M_PI * w / wires;
      const int nseg = static_cast<int>(std::ceil(2 * halfLen / pitch * segPerTurn));
      auto at = [&](double z) {
        const double th = phase + family * 2 * M_PI * z / pitch;
        return Vec3(ax + stentR * std::cos(th), ay + stentR * std::sin(th), z);
      };
      for (int k = 0; k < nseg; ++k) {
        const double za = -halfLen + 2 * halfLen * k / nseg, zb = -halfLen + 2 * halfLen * (k + 1) / nseg;
        vox.paint(Capsule(at(za), at(zb), wireR), 3000.0f);
      }
    }
  }
  if (info) {
    // Wire i of family +1 is at angle 2 pi i / n + 2 pi z / pitch, wire j of family -1 at
    // 2 pi j / n - 2 pi z / pitch: they meet wherever z is a multiple of pitch / (2 n),
    // where each +1 wire crosses one -1 wire.
    const double dz = pitch / (2 * wires);
    for (int m = static_cast<int>(std::ceil(-halfLen / dz)); m * dz <= halfLen; ++m) {
      const double z = m * dz;
      for (int i = 0; i < wires; ++i) {
        const double th = 2 * M_PI * i / wires + 2 * M_PI * z / pitch;
        info->stentCrossings.push_back(Vec3(ax + stentR * std::cos(th), ay + stentR * std::sin(th), z));
      }
    }
  }
  return v;
}

} // namespace mtfn
