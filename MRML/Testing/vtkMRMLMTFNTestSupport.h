#pragma once
// Shared steps of the node tests: a scene that knows the MTFluoroNav node classes, and a
// scene written to a .mrml file and read back into a fresh scene.
#include "vtkMRMLMTFNCalibrationNode.h"
#include "vtkMRMLMTFNNavigationNode.h"
#include "vtkMRMLMTFNRegistrationNode.h"

#include <vtkMRMLScene.h>
#include <vtkSmartPointer.h>

#include <string>

inline vtkSmartPointer<vtkMRMLScene> mtfnNewScene() {
  auto scene = vtkSmartPointer<vtkMRMLScene>::New();
  scene->RegisterNodeClass(vtkSmartPointer<vtkMRMLMTFNCalibrationNode>::New());
  scene->RegisterNodeClass(vtkSmartPointer<vtkMRMLMTFNRegistrationNode>::New());
  scene->RegisterNodeClass(vtkSmartPointer<vtkMRMLMTFNNavigationNode>::New());
  return scene;
}

/// Write `scene` to `path` (a .mrml file) and import it into a new scene; null on failure.
inline vtkSmartPointer<vtkMRMLScene> mtfnWriteAndReadBack(vtkMRMLScene* scene, const std::string& path) {
  scene->SetURL(path.c_str());
  if (!scene->Commit()) return nullptr;
  auto read = mtfnNewScene();
  read->SetURL(path.c_str());
  if (!read->Import()) return nullptr;
  return read;
}

/// The test's output folder: argv[1] when given, else the working directory.
inline std::string mtfnTestDir(int argc, char* argv[]) {
  return argc > 1 ? std::string(argv[1]) + "/" : std::string("./");
}
