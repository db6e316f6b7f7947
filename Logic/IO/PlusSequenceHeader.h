#pragma once
// The text of a Plus sequence header as this project writes it (Docs/Formats.md), shared by
// the writers of PlusSequence.h and PlusSequenceImages.h and by PlusSequenceRecorder.h, so
// that every file the project writes has one layout.
#include "Geometry/RigidTransform.h"

#include <map>
#include <ostream>
#include <string>
#include <utility>

namespace mtfn {

/// The fields before the frames: DimSize = width height frames (0 0 frames: tracker only),
/// the OpenCV `type` as ElementType and ElementNumberOfChannels, spacing in mm, and
/// CompressedDataSize when `compressedBytes` > 0 (CompressedData = True). The stream's
/// precision is set to 17 digits.
void writePlusHeaderTop(std::ostream& s, int width, int height, long long frames, int type, const Vec3& spacing,
                        bool compressed, unsigned long long compressedBytes);

/// One frame's fields, Seq_FrameNNNN_...: each transform (name without "Transform", matrix in
/// mm, status) then Timestamp (s) and ImageStatus.
void writePlusFrameFields(std::ostream& s, long long frame,
                          const std::map<std::string, std::pair<Mat4, std::string>>& transforms, double timestamp,
                          bool imageValid);

/// MetaIO's name of an OpenCV depth (MET_UCHAR, ...); nullptr for one it lacks.
const char* metaElementType(int depth);

} // namespace mtfn
