# The module's logic library: vtkSlicerMTFluoroNavEngineLogic plus the vtkMTFN classes of VTK/
# (the same sources as the standalone Python bindings), wrapped by Slicer for its console.
project(vtkSlicer${MODULE_NAME}ModuleLogic)
set(KIT ${PROJECT_NAME})
set(${KIT}_EXPORT_DIRECTIVE "VTK_SLICER_${MODULE_NAME_UPPER}_MODULE_LOGIC_EXPORT")

set(_vtk_dir ${PROJECT_SOURCE_DIR}/VTK)
file(GLOB _vtk_classes RELATIVE ${_vtk_dir} ${_vtk_dir}/vtkMTFN*.cxx)
# The standalone OpenIGTLink feed: in Slicer, SlicerOpenIGTLink owns the connection and the
# scripted module feeds vtkMTFNNavigationSession from the OpenIGTLinkIF nodes.
list(REMOVE_ITEM _vtk_classes vtkMTFNOpenIGTLinkFeed.cxx)
set(_vtk_srcs)
foreach(f ${_vtk_classes})
  list(APPEND _vtk_srcs ${_vtk_dir}/${f})
endforeach()
# The private conversion and error helpers hold engine types: not for the wrapper.
set_source_files_properties(${_vtk_dir}/vtkMTFNConvert.cxx PROPERTIES WRAP_EXCLUDE_PYTHON 1)

set(${KIT}_INCLUDE_DIRECTORIES
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${_vtk_dir}
  ${PROJECT_SOURCE_DIR}/Logic
  ${PROJECT_SOURCE_DIR}/MRML
  ${PROJECT_BINARY_DIR}/MRML
  )
set(${KIT}_SRCS
  vtkSlicer${MODULE_NAME}Logic.cxx
  vtkSlicer${MODULE_NAME}Logic.h
  vtkMTFNModule.h
  ${_vtk_srcs}
  )
set(${KIT}_TARGET_LIBRARIES
  mtfn
  vtkSlicer${MODULE_NAME}ModuleMRML
  )
SlicerMacroBuildModuleLogic(
  NAME ${KIT}
  EXPORT_DIRECTIVE ${${KIT}_EXPORT_DIRECTIVE}
  INCLUDE_DIRECTORIES ${${KIT}_INCLUDE_DIRECTORIES}
  SRCS ${${KIT}_SRCS}
  TARGET_LIBRARIES ${${KIT}_TARGET_LIBRARIES}
  )
