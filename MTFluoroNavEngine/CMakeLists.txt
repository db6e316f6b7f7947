# The hidden loadable module MTFluoroNavEngine (Slicer mode only): its logic owns the engine's
# objects, registers the MRML nodes (MRML/) and carries the vtkMTFN classes (VTK/), so that
# slicer.vtkMTFN... and the scripted module MTFluoroNav use the engine. No panel of its own.
set(MODULE_NAME MTFluoroNavEngine)
set(MODULE_TITLE "MTFluoroNav Engine")
string(TOUPPER ${MODULE_NAME} MODULE_NAME_UPPER)

add_subdirectory(Logic)

set(MODULE_EXPORT_DIRECTIVE "Q_SLICER_QTMODULES_${MODULE_NAME_UPPER}_EXPORT")
set(MODULE_INCLUDE_DIRECTORIES
  ${CMAKE_CURRENT_SOURCE_DIR}/Logic
  ${CMAKE_CURRENT_BINARY_DIR}/Logic
  ${PROJECT_SOURCE_DIR}/MRML
  ${PROJECT_BINARY_DIR}/MRML
  )
set(MODULE_SRCS
  qSlicer${MODULE_NAME}Module.cxx
  qSlicer${MODULE_NAME}Module.h
  )
set(MODULE_TARGET_LIBRARIES
  vtkSlicer${MODULE_NAME}ModuleLogic
  vtkSlicer${MODULE_NAME}ModuleMRML
  )
slicerMacroBuildLoadableModule(
  NAME ${MODULE_NAME}
  TITLE ${MODULE_TITLE}
  EXPORT_DIRECTIVE ${MODULE_EXPORT_DIRECTIVE}
  INCLUDE_DIRECTORIES ${MODULE_INCLUDE_DIRECTORIES}
  SRCS ${MODULE_SRCS}
  TARGET_LIBRARIES ${MODULE_TARGET_LIBRARIES}
  WITH_GENERIC_TESTS
  )
