# Tests of the Python bindings (package mtfluoronav), run by ctest with the interpreter the
# bindings are built for, against the build tree's package (PYTHONPATH). A script exits 77
# (ctest: skipped) when the data it needs is absent.
get_filename_component(MTFN_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)

function(mtfn_add_python_test name script)
  add_test(NAME ${name} COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${ARGN})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${MTFN_PYTHONPATH}:${CMAKE_CURRENT_SOURCE_DIR};MTFN_CLI=$<TARGET_FILE:mtfn_cli>;MTFN_SHARED_DATA=${MTFN_SHARED_DATA};MTFN_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    SKIP_RETURN_CODE 77
    TIMEOUT 300)
endfunction()

mtfn_add_python_test(Python.DRRFilter TestDRRFilter.py)
mtfn_add_python_test(Python.DRRRealCT TestDRRRealCT.py)
mtfn_add_python_test(Python.Errors TestErrors.py)
mtfn_add_python_test(Python.PoseEstimator TestPoseEstimator.py)
mtfn_add_python_test(Python.Calibration TestCalibration.py)
mtfn_add_python_test(Python.Install TestInstall.py)
set_property(TEST Python.Install APPEND PROPERTY ENVIRONMENT
  "MTFN_CMAKE=${CMAKE_COMMAND};MTFN_BUILD_DIR=${CMAKE_BINARY_DIR};MTFN_PYTHON_DESTINATION=${MTFN_PYTHON_DESTINATION}")
mtfn_add_python_test(Python.Registration TestRegistration.py)
mtfn_add_python_test(Python.Guide TestPythonGuide.py)
mtfn_add_python_test(Python.ModuleLogic TestModuleLogic.py)
# A session fed by `mtfn serve` over loopback (the feed is the standalone OpenIGTLink client's).
mtfn_add_python_test(Python.NavigationSession TestNavigationSession.py)

# The scripted module's .ui parses for Qt's uic (qtbase5-dev-tools); ../shared/tools/slicer-syntax
# compiles the generated header against Slicer's and CTK's headers (Docs/Slicer.md).
find_program(MTFN_UIC NAMES uic uic-qt5 PATHS /usr/lib/qt5/bin /usr/lib/x86_64-linux-gnu/qt5/bin)
if(MTFN_UIC)
  add_test(NAME Slicer.UiFile COMMAND ${MTFN_UIC} ${PROJECT_SOURCE_DIR}/MTFluoroNav/Resources/UI/MTFluoroNav.ui
    -o ${CMAKE_CURRENT_BINARY_DIR}/ui_MTFluoroNav.h)
else()
  add_test(NAME Slicer.UiFile COMMAND ${CMAKE_COMMAND} -E echo "skipped: uic not found (Debian: qtbase5-dev-tools)")
  set_tests_properties(Slicer.UiFile PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
endif()

# The extension's superbuild configured (never built) with Slicer 5.2.2's own superbuild
# machinery (SuperBuild/Check/check.cmake): alone, with a SlicerOpenCV that has every module
# (this build's OpenCV stands in) and with one that lacks freetype. Slicer's CMake/ folder
# comes with MRMLCoreStandalone's sources.
set(_slicer_cmake "")
if(MRMLCoreStandalone_FOUND AND MRMLCoreStandalone_TESTING_MACROS_DIR)
  get_filename_component(_slicer_cmake "${MRMLCoreStandalone_TESTING_MACROS_DIR}/../../../CMake" ABSOLUTE)
endif()
if(EXISTS "${_slicer_cmake}/ExternalProjectDependency.cmake")
  add_test(NAME Slicer.SuperBuildConfigure COMMAND ${CMAKE_COMMAND}
    -DSLICER_CMAKE_DIR=${_slicer_cmake} -DMTFN_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/superbuild-check -DOPENCV_CONFIG_DIR=${OpenCV_DIR}
    -P ${PROJECT_SOURCE_DIR}/SuperBuild/Check/check.cmake)
  set_tests_properties(Slicer.SuperBuildConfigure PROPERTIES TIMEOUT 300)
else()
  add_test(NAME Slicer.SuperBuildConfigure COMMAND ${CMAKE_COMMAND} -E echo
    "skipped: no Slicer 5.2.2 CMake folder (it comes with MRMLCoreStandalone's sources: Utilities/MRMLCoreStandalone/build.sh)")
  set_tests_properties(Slicer.SuperBuildConfigure PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
endif()
