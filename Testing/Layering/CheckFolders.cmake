# cmake -DMODULE_DIR= -DWORK_DIR= -P CheckFolders.cmake
# A Logic/-like folder with the listed areas passes the check; one more folder fails it,
# naming the folder. Runs the check in a child cmake, as the configuration would.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR}/tree/Core ${WORK_DIR}/tree/Geometry)
file(WRITE ${WORK_DIR}/tree/CMakeLists.txt "")
file(WRITE ${WORK_DIR}/check.cmake
  "cmake_minimum_required(VERSION 3.16)\ninclude(${MODULE_DIR}/MTFNLayers.cmake)\nmtfn_check_area_folders(${WORK_DIR}/tree Core Geometry)\n")
execute_process(COMMAND ${CMAKE_COMMAND} -P ${WORK_DIR}/check.cmake RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the listed areas alone failed the check:\n${out}")
endif()
file(MAKE_DIRECTORY ${WORK_DIR}/tree/Gadgets)
execute_process(COMMAND ${CMAKE_COMMAND} -P ${WORK_DIR}/check.cmake RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(rc EQUAL 0 OR NOT out MATCHES "Gadgets not listed")
  message(FATAL_ERROR "an unlisted folder passed the check (rc ${rc}):\n${out}")
endif()
message(STATUS "an unlisted folder fails the configuration:\n${out}")
