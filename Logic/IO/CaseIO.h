#pragma once
// The project's JSON and CSV files (Docs/Formats.md). Readers validate every field and throw
// InputError naming the file and the field; writers add "format": "<name>/<version>" and
// write atomically (temporary name, then rename). Each reader also takes the file's content as
// a stream (`name` stands for the file in messages): the path version opens it and calls that.
#include "Case/CaseData.h"

#include <istream>
#include <string>
#include <vector>

namespace mtfn {

CArmSpec readCArm(const std::string& path);
CArmSpec readCArm(std::istream& in, const std::string& name);
void writeCArm(const CArmSpec& carm, const std::string& path);

FrameDefinition readFrame(const std::string& path);
FrameDefinition readFrame(std::istream& in, const std::string& name);
void writeFrame(const FrameDefinition& frame, const std::string& path);

PyramidDefinition readPyramid(const std::string& path);
PyramidDefinition readPyramid(std::istream& in, const std::string& name);
void writePyramid(const PyramidDefinition& pyramid, const std::string& path);

/// init.json: {"PatientToFG": 4x4}
Mat4 readInitPose(const std::string& path);
Mat4 readInitPose(std::istream& in, const std::string& name);
void writeInitPose(const Mat4& patientToFG, const std::string& path);

/// correction.json for the pose-only method: {"PatientToFG": 4x4, "reference": the case and
/// result it was estimated from}. Read with readInitPose (the same key).
void writeCorrection(const Mat4& patientToFG, const std::string& reference, const std::string& path);

CaseTruth readTruth(const std::string& path);
CaseTruth readTruth(std::istream& in, const std::string& name);
void writeTruth(const CaseTruth& truth, const std::string& path);

/// pose.json for `mtfn drr`: {"PatientToSource": 4x4} (truth.json also qualifies).
Mat4 readPatientToSource(const std::string& path);
Mat4 readPatientToSource(std::istream& in, const std::string& name);
/// The "FGToSource" (T_FG^Source) of any JSON that has one (truth.json, result.json).
Mat4 readFGToSource(const std::string& path);
Mat4 readFGToSource(std::istream& in, const std::string& name);

RegistrationResult readResult(const std::string& path);
RegistrationResult readResult(std::istream& in, const std::string& name);
void writeResult(const RegistrationResult& result, const std::string& path);

/// targets.csv: header "x,y,z", one point (mm, Patient) per line.
std::vector<Vec3> readTargets(const std::string& path);
std::vector<Vec3> readTargets(std::istream& in, const std::string& name);
void writeTargets(const std::vector<Vec3>& targets, const std::string& path);

} // namespace mtfn
