#pragma once
// The project's JSON and CSV files (Docs/Formats.md). Readers validate every field and throw
// InputError naming the file and the field; writers add "format": "<name>/<version>" and
// write atomically (temporary name, then rename).
#include "Case/CaseData.h"

#include <string>
#include <vector>

namespace mtfn {

CArmSpec readCArm(const std::string& path);
void writeCArm(const CArmSpec& carm, const std::string& path);

FrameDefinition readFrame(const std::string& path);
void writeFrame(const FrameDefinition& frame, const std::string& path);

PyramidDefinition readPyramid(const std::string& path);
void writePyramid(const PyramidDefinition& pyramid, const std::string& path);

/// init.json: {"PatientToFG": 4x4}
Mat4 readInitPose(const std::string& path);
void writeInitPose(const Mat4& patientToFG, const std::string& path);

/// correction.json for the pose-only method: {"PatientToFG": 4x4, "reference": the case and
/// result it was estimated from}. Read with readInitPose (the same key).
void writeCorrection(const Mat4& patientToFG, const std::string& reference, const std::string& path);

CaseTruth readTruth(const std::string& path);
void writeTruth(const CaseTruth& truth, const std::string& path);

/// pose.json for `mtfn drr`: {"PatientToSource": 4x4} (truth.json also qualifies).
Mat4 readPatientToSource(const std::string& path);
/// The "FGToSource" (T_FG^Source) of any JSON that has one (truth.json, result.json).
Mat4 readFGToSource(const std::string& path);

RegistrationResult readResult(const std::string& path);
void writeResult(const RegistrationResult& result, const std::string& path);

/// targets.csv: header "x,y,z", one point (mm, Patient) per line.
std::vector<Vec3> readTargets(const std::string& path);
void writeTargets(const std::vector<Vec3>& targets, const std::string& path);

} // namespace mtfn
