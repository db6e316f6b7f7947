// The export header Slicer's SlicerMacroBuildModuleMRML generates in an extension build,
// written by hand for the standalone build against MRMLCoreStandalone (Linux: default
// visibility; the library is built with it anyway).
#ifndef __vtkSlicerMTFluoroNavEngineModuleMRMLExport_h
#define __vtkSlicerMTFluoroNavEngineModuleMRMLExport_h
#define VTK_SLICER_MTFLUORONAVENGINE_MODULE_MRML_EXPORT __attribute__((visibility("default")))
#endif
