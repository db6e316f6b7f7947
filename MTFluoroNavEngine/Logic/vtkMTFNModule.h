// Slicer mode: the vtkMTFN classes (VTK/) are part of the module's logic library, whose export
// header Slicer generates; in the standalone build VTK's vtk_module_add_module generates a
// vtkMTFNModule.h of its own instead.
#ifndef vtkMTFNModule_h
#define vtkMTFNModule_h
#include "vtkSlicerMTFluoroNavEngineModuleLogicExport.h"
#define VTKMTFN_EXPORT VTK_SLICER_MTFLUORONAVENGINE_MODULE_LOGIC_EXPORT
#endif
