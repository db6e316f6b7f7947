# The layering (Logic/CMakeLists.txt) is enforced by the compiler: probes compiled as if
# they were part of one area, with that area's include roots. Built only by their tests.
function(mtfn_layering_probe name area source)
  add_library(${name} OBJECT EXCLUDE_FROM_ALL ${source})
  target_link_libraries(${name} PRIVATE mtfn_${area})
endfunction()
mtfn_layering_probe(mtfnLayeringUpward Detection UpwardInclude.cxx)
mtfn_layering_probe(mtfnLayeringSideways Similarity SidewaysInclude.cxx)
mtfn_layering_probe(mtfnLayeringDownward Detection DownwardInclude.cxx)

function(mtfn_layering_test name target expect header)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DTARGET=${target}
    -DEXPECT=${expect} -DHEADER=${header} -P ${CMAKE_CURRENT_SOURCE_DIR}/BuildProbe.cmake)
  # Each runs the build tool on this tree: one at a time.
  set_tests_properties(${name} PROPERTIES RESOURCE_LOCK mtfn_layering_build TIMEOUT 300)
endfunction()
mtfn_layering_test(Layering.UpwardIncludeFailsToCompile mtfnLayeringUpward fail Registration/FluoroCTRegistration.h)
mtfn_layering_test(Layering.IncludeOfAnUnlinkedAreaFailsToCompile mtfnLayeringSideways fail Optimization/CmaEs.h)
mtfn_layering_test(Layering.DownwardIncludeCompiles mtfnLayeringDownward pass Geometry/CArmCamera.h)

add_test(NAME Layering.UnlistedFolderFailsTheConfiguration
  COMMAND ${CMAKE_COMMAND} -DMODULE_DIR=${PROJECT_SOURCE_DIR}/CMake -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/folders
    -P ${CMAKE_CURRENT_SOURCE_DIR}/CheckFolders.cmake)
