# The engine's layering as CMake targets (the graph is written in Logic/CMakeLists.txt).
#
# mtfn_area(<Area> [<Below>...]): the object library mtfn_<Area> of Logic/<Area>/*.cxx
# (less the *ITK.cxx units, returned in MTFN_<Area>_ITK_SOURCES), whose include root
# MTFN_AREA_ROOT_<Area> holds Logic/<Area> alone (a symbolic link), linking the areas it
# depends on: their roots come with them, transitively, and nothing else. An area may
# only name areas declared before it, so the graph has no cycle. Appends <Area> to
# MTFN_AREAS.
function(mtfn_area area)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${area})
  if(NOT IS_DIRECTORY ${src})
    message(FATAL_ERROR "mtfn_area(${area}): there is no folder ${src}")
  endif()
  set(below)
  foreach(dep ${ARGN})
    if(NOT TARGET mtfn_${dep})
      message(FATAL_ERROR "mtfn_area(${area}): '${dep}' is not an area declared above it "
                          "(an area links only the areas below it)")
    endif()
    list(APPEND below mtfn_${dep})
  endforeach()
  set(root ${CMAKE_CURRENT_BINARY_DIR}/AreaRoots/${area})
  file(MAKE_DIRECTORY ${root})
  file(CREATE_LINK ${src} ${root}/${area} SYMBOLIC)
  file(GLOB sources CONFIGURE_DEPENDS ${src}/*.cxx)
  set(itk ${sources})
  list(FILTER itk INCLUDE REGEX "ITK\\.cxx$")
  list(FILTER sources EXCLUDE REGEX "ITK\\.cxx$")
  if(NOT sources)
    message(FATAL_ERROR "mtfn_area(${area}): ${src} has no .cxx file")
  endif()
  add_library(mtfn_${area} OBJECT ${sources})
  target_include_directories(mtfn_${area} PUBLIC ${root})
  target_link_libraries(mtfn_${area} PUBLIC ${below})
  set_target_properties(mtfn_${area} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set(MTFN_AREAS ${MTFN_AREAS} ${area} PARENT_SCOPE)
  set(MTFN_AREA_ROOT_${area} ${root} PARENT_SCOPE)
  set(MTFN_${area}_ITK_SOURCES ${itk} PARENT_SCOPE)
endfunction()

# mtfn_check_area_folders(<dir> <Area>...): a fatal error naming every entry of <dir> that
# is neither a listed area nor CMakeLists.txt, so a new folder cannot be built unlayered.
# In a project, a folder added later re-runs the configuration (and fails it).
function(mtfn_check_area_folders dir)
  if(CMAKE_SCRIPT_MODE_FILE)
    file(GLOB entries LIST_DIRECTORIES true RELATIVE ${dir} ${dir}/*)
  else()
    file(GLOB entries LIST_DIRECTORIES true CONFIGURE_DEPENDS RELATIVE ${dir} ${dir}/*)
  endif()
  set(unlisted)
  foreach(e ${entries})
    list(FIND ARGN "${e}" listed)
    if(NOT e STREQUAL "CMakeLists.txt" AND listed EQUAL -1)
      list(APPEND unlisted ${e})
    endif()
  endforeach()
  if(unlisted)
    list(JOIN unlisted ", " names)
    message(FATAL_ERROR "${dir}: ${names} not listed in the layering: add each folder with "
                        "mtfn_area(<Area> <areas it links>) in Logic/CMakeLists.txt")
  endif()
endfunction()
