#pragma once
// Plain values of an evaluation case and of the project's JSON files (Docs/Formats.md).
// Readers and writers live in IO/CaseIO.h; nothing here touches a file.
#include "Case/RegistrationMethod.h"
#include "Case/RegistrationStatus.h"
#include "Geometry/CArmCamera.h"

#include <algorithm>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mtfn {

/// carm.json: the C-arm for one image.
struct CArmSpec {
  int width = 0, height = 0;          ///< image_size, px
  Vec2 pixelSpacing{1, 1};            ///< mm per image pixel at the detector plane
  double sid = 0;                     ///< mm
  std::optional<Vec2> principalPoint; ///< px; default the image centre
  std::optional<double> sod;          ///< source-isocentre distance, mm
  struct Angles {
    double primary = 0, secondary = 0;
  }; ///< degrees, LAO/CRA > 0
  std::optional<Angles> angles;
  enum class Intensity { LineIntegral, Display } intensity = Intensity::LineIntegral;
  enum class Polarity { AttenuatingDark, AttenuatingBright } polarity = Polarity::AttenuatingDark;
  std::optional<double> i0; ///< display only; absent means "max" (the image maximum)
  enum class Flip { None, U, V, Rot180 } flip = Flip::None;

  CArmCamera camera() const {
    return principalPoint ? CArmCamera(width, height, sid, pixelSpacing, *principalPoint)
                          : CArmCamera(width, height, sid, pixelSpacing);
  }
};

/// One aluminium fiducial of the mounting frame (FG frame, mm).
struct Fiducial {
  int id = 0;
  enum class Layer { Top, Bottom } layer = Layer::Bottom;
  Vec3 center{0, 0, 0};
  double diameter = 4.0;
};

/// frame.json: the mounting frame definition (a case's copy, or Resources/Frames/).
struct FrameDefinition {
  std::string name;
  std::vector<Fiducial> fiducials;
  /// Geometry of the frame's bodies, used by the phantom generator and simulator (mm, FG).
  /// Absent in a minimal frame.json (only fiducials are required there).
  struct Plate {
    Vec3 center{0, 0, 0};
    Vec3 size{0, 0, 0};
    double hu = 0;
    std::string material;
  };
  std::vector<Plate> plates;
  double layerGap = 0;      ///< mm between the fiducial-centre planes of the two layers
  double fiducialHU = 2200; ///< CT number of the aluminium spheres
};

/// Half-sizes (mm) of the square coil loops modelled in an FG slab (material "fg"), centred
/// on the slab in its mid-plane: a stand-in for the FG's windings, shared by the phantom
/// generator and the simulator so both draw the same shadow.
inline std::vector<double> coilLoopHalfSizes(const FrameDefinition::Plate& fgSlab) {
  std::vector<double> h;
  for (double half : {20.0, 32.0, 44.0})
    if (half <= 0.5 * std::min(fgSlab.size.x(), fgSlab.size.y()) - 2) h.push_back(half);
  return h;
}

/// The pyramid phantom used for tracker-to-frame calibration (FG frame, mm).
struct PyramidDefinition {
  std::string name;
  struct Sphere {
    int id = 0;
    int tier = 0;
    Vec3 center{0, 0, 0};
    double diameter = 0;
  };
  std::vector<Sphere> spheres;
  double sphereHU = 0;
  struct Step {
    Vec3 center{0, 0, 0};
    Vec3 size{0, 0, 0};
  };
  std::vector<Step> steps; ///< the pyramid body, one box per tier
  double bodyHU = 0;
};

/// truth.json
struct CaseTruth {
  Mat4 FGToSource = Mat4::Identity();
  Mat4 PatientToSource = Mat4::Identity();
};

/// result.json (fields a command cannot produce are left empty and not written).
struct RegistrationResult {
  RegistrationMethod method = RegistrationMethod::Ours;
  RegistrationStatus status = RegistrationStatus::Ok; ///< never Cancelled in a file
  std::vector<std::string> flags;
  std::optional<Mat4> FGToSource;
  std::optional<Mat34> P;
  std::vector<int> fiducialsUsed;
  std::optional<double> reprojectionRmsPx;
  std::optional<Mat4> PatientToSource;
  std::optional<double> similarityCost;
  std::optional<int> evaluations;
  std::map<std::string, double> seconds; ///< per stage and "total"
};

} // namespace mtfn
