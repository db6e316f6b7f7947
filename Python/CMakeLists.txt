# The Python package mtfluoronav: the vtkMTFN classes (VTK/) wrapped with Debian's VTK 9.1
# tooling (vtkWrapPython from python3-vtk9), plus the pure-Python part of the package
# (mtfluoronav/*.py: errors raised as exceptions, numpy helpers).
#
# Layout, the same in the build tree and under the install prefix:
#   <lib>/libvtkMTFN.so, <lib>/libmtfn.so
#   ${MTFN_PYTHON_DESTINATION}/mtfluoronav/{__init__.py, ..., vtkMTFN.cpython-*.so}
# Build tree: PYTHONPATH=<build>/${MTFN_PYTHON_DESTINATION} (the wrapped module finds the
# libraries by its build RUNPATH). Installed: the wrapped module finds them by an
# $ORIGIN-relative RUNPATH (LIBRARY_DESTINATION below), since installed trees lose the build one.
set(MTFN_PYTHON_DESTINATION "lib/python3/dist-packages" CACHE STRING
    "Where the mtfluoronav package goes, relative to the build tree and the install prefix (Debian's layout for prefix /usr)")

# vtkMTFN is a shared library beside the shared engine (the wrapping needs it so).
set(BUILD_SHARED_LIBS ON)

vtk_module_scan(
  MODULE_FILES ${PROJECT_SOURCE_DIR}/VTK/vtk.module
  REQUEST_MODULES MTFN::vtkMTFN
  PROVIDES_MODULES mtfn_vtk_modules
  ENABLE_TESTS OFF)
vtk_module_build(
  MODULES ${mtfn_vtk_modules}
  INSTALL_HEADERS OFF
  LIBRARY_DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME_DESTINATION ${CMAKE_INSTALL_BINDIR}
  ARCHIVE_DESTINATION ${CMAKE_INSTALL_LIBDIR})

vtk_module_wrap_python(
  MODULES ${mtfn_vtk_modules}
  TARGET MTFN::mtfluoronav_python
  WRAPPED_MODULES mtfn_wrapped
  PYTHON_PACKAGE mtfluoronav
  MODULE_DESTINATION ${MTFN_PYTHON_DESTINATION}
  LIBRARY_DESTINATION ${CMAKE_INSTALL_LIBDIR}
  BUILD_STATIC OFF
  INSTALL_HEADERS OFF)

# VTK generates no __init__.py: the package's Python files are copied beside the module.
set(package_files __init__.py _errors.py _numpy.py)
set(package_outputs)
foreach(f ${package_files})
  set(out ${CMAKE_BINARY_DIR}/${MTFN_PYTHON_DESTINATION}/mtfluoronav/${f})
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/mtfluoronav/${f} ${out}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mtfluoronav/${f}
    COMMENT "mtfluoronav/${f}")
  list(APPEND package_outputs ${out})
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/mtfluoronav/${f} DESTINATION ${MTFN_PYTHON_DESTINATION}/mtfluoronav)
endforeach()
add_custom_target(mtfluoronav_package ALL DEPENDS ${package_outputs})

# Where tests find the package in the build tree.
set(MTFN_PYTHONPATH ${CMAKE_BINARY_DIR}/${MTFN_PYTHON_DESTINATION} PARENT_SCOPE)
set(MTFN_PYTHON_DESTINATION ${MTFN_PYTHON_DESTINATION} PARENT_SCOPE)
