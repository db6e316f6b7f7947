# The vtkMTFN classes: thin VTK-facing classes over the engine (Logic/, target mtfn), for
# Python (wrapped by Python/CMakeLists.txt as the package mtfluoronav) and, in Slicer mode,
# compiled into the MTFluoroNavEngine module's logic library. Engine types stay in the
# .cxx files and the private headers, so the wrapped headers hold VTK types only.
set(classes
  vtkMTFNObject
  vtkMTFNCArmCamera
  vtkMTFNDRRFilter
  vtkMTFNImageIO
  vtkMTFNFrameDefinition
  vtkMTFNCaseReader
  vtkMTFNCArmPoseEstimator
  vtkMTFNTrackerCalibration
  vtkMTFNPivotCalibration
  vtkMTFNMetrics
  vtkMTFNRegistration
  vtkMTFNFluoroSimulator
  vtkMTFNFluoroImage
  vtkMTFNToolProjection
  vtkMTFNNavigationSession
  )
# The OpenIGTLink feed needs the standalone client (mtfn_igtl); in Slicer mode
# SlicerOpenIGTLink owns the connection and this class is not built.
if(TARGET mtfn_igtl)
  list(APPEND classes vtkMTFNOpenIGTLinkFeed)
endif()
set(private_headers vtkMTFNConvert.h vtkMTFNErrorGuard.h)
set(private_sources vtkMTFNConvert.cxx)

vtk_module_add_module(MTFN::vtkMTFN
  CLASSES ${classes}
  PRIVATE_HEADERS ${private_headers}
  SOURCES ${private_sources})
vtk_module_link(MTFN::vtkMTFN PRIVATE mtfn)
if(TARGET mtfn_igtl)
  vtk_module_link(MTFN::vtkMTFN PRIVATE mtfn_igtl)
endif()
# Debian's VTK puts no version on the library name; ours follows the project.
set_target_properties(vtkMTFN PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
