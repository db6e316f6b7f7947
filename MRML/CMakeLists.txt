# MRML nodes of MTFluoroNav: the calibration, registration and navigation nodes stored in
# the scene. Slicer mode: the MRML library of the hidden loadable module MTFluoroNavEngine.
# Standalone mode: the same library built against MRMLCoreStandalone (Slicer 5.2.2's
# MRMLCore without Slicer; Utilities/MRMLCoreStandalone/build.sh makes it) and tested for
# real with Slicer's test macros; without it the tests are reported as skipped, with why.
set(KIT vtkSlicerMTFluoroNavEngineModuleMRML)
set(${KIT}_SRCS
  vtkMRMLMTFNCalibrationNode.cxx
  vtkMRMLMTFNCalibrationNode.h
  vtkMRMLMTFNNavigationNode.cxx
  vtkMRMLMTFNNavigationNode.h
  vtkMRMLMTFNRegistrationNode.cxx
  vtkMRMLMTFNRegistrationNode.h
  )
# vtkMRMLMTFNMatrixXML.h (private, no class) stays out of the list: Slicer would try to wrap it.
set(${KIT}_TESTS
  vtkMRMLMTFNCalibrationNodeTest1.cxx
  vtkMRMLMTFNRegistrationNodeTest1.cxx
  vtkMRMLMTFNNavigationNodeTest1.cxx
  )

if(MTFN_SLICER_MODE)
  set(MODULE_NAME MTFluoroNavEngine)
  string(TOUPPER ${MODULE_NAME} MODULE_NAME_UPPER)
  SlicerMacroBuildModuleMRML(
    NAME ${KIT}
    EXPORT_DIRECTIVE VTK_SLICER_${MODULE_NAME_UPPER}_MODULE_MRML_EXPORT
    INCLUDE_DIRECTORIES ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}
    SRCS ${${KIT}_SRCS}
    )
  return()
endif()

# ---------------------------------------------------------------- standalone
# find_package(MRMLCoreStandalone) is in the top-level CMakeLists.txt (why: there).
set(_why)
if(NOT MRMLCoreStandalone_FOUND)
  set(_why "MRMLCoreStandalone not found (set MRMLCoreStandalone_DIR; Utilities/MRMLCoreStandalone/build.sh builds it)")
elseif(NOT EXISTS "${MRMLCoreStandalone_LIBRARY_DIR}/libMRMLCore.so")
  # A build still running, or one that failed, leaves the config without the library.
  set(_why "MRMLCoreStandalone at ${MRMLCoreStandalone_DIR} is not built (no libMRMLCore.so yet)")
  # Configure again once it appears.
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${MRMLCoreStandalone_LIBRARY_DIR}/libMRMLCore.so")
endif()
if(_why)
  message(STATUS "MRML nodes: not built: ${_why}")
  if(MTFN_BUILD_TESTING)
    add_test(NAME MRML.Nodes COMMAND ${CMAKE_COMMAND} -E echo "skipped: ${_why}")
    set_tests_properties(MRML.Nodes PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
  endif()
  return()
endif()
message(STATUS "MRML nodes: against ${MRMLCoreStandalone_DIR}")

add_library(${KIT} SHARED ${${KIT}_SRCS})
target_include_directories(${KIT} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/Standalone
  ${MRMLCore_INCLUDE_DIRS})
target_link_libraries(${KIT} PUBLIC MRMLCore)
# MRMLCore is built outside this tree: the build RUNPATH finds it.
set_target_properties(${KIT} PROPERTIES BUILD_RPATH "${MRMLCoreStandalone_LIBRARY_DIR}")

if(MTFN_BUILD_TESTING)
  # A test driver as Slicer makes one (create_test_sourcelist); any VTK error or warning
  # not expected by the test fails it.
  set(EXTRA_INCLUDE "vtkMRMLDebugLeaksMacro.h\"\n\#include \"vtkTestingOutputWindow.h")
  set(CMAKE_TESTDRIVER_BEFORE_TESTMAIN "DEBUG_LEAKS_ENABLE_EXIT_ERROR();\nTESTING_OUTPUT_ASSERT_WARNINGS_ERRORS(0);")
  set(CMAKE_TESTDRIVER_AFTER_TESTMAIN "TESTING_OUTPUT_ASSERT_WARNINGS_ERRORS(0);")
  create_test_sourcelist(Tests ${KIT}CxxTests.cxx ${${KIT}_TESTS} EXTRA_INCLUDE ${EXTRA_INCLUDE})
  list(TRANSFORM Tests REPLACE "^(vtkMRMLMTFN[A-Za-z]*Test1\\.cxx)$" "${CMAKE_CURRENT_SOURCE_DIR}/Testing/\\1")
  add_executable(${KIT}CxxTests ${Tests})
  target_include_directories(${KIT}CxxTests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/Testing)
  target_link_libraries(${KIT}CxxTests PRIVATE ${KIT})
  set_target_properties(${KIT}CxxTests PROPERTIES BUILD_RPATH "${MRMLCoreStandalone_LIBRARY_DIR}")
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/Testing/Temporary)
  file(MAKE_DIRECTORY ${_out})
  foreach(t ${${KIT}_TESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME MRML.${name} COMMAND $<TARGET_FILE:${KIT}CxxTests> ${name} ${_out})
  endforeach()
endif()
