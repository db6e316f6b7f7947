# cmake -DBUILD_DIR= -DTARGET= -DEXPECT=pass|fail -DHEADER= -P BuildProbe.cmake
# Builds one layering probe; with EXPECT=fail, passes only when the build fails because
# HEADER is not found (not for another reason).
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} --target ${TARGET}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(EXPECT STREQUAL "fail")
  if(rc EQUAL 0)
    message(FATAL_ERROR "${TARGET} compiled: the include of ${HEADER} was allowed across the layering")
  endif()
  string(FIND "${out}" "${HEADER}" at)
  if(at EQUAL -1 OR NOT out MATCHES "No such file|file not found")
    message(FATAL_ERROR "${TARGET} failed, but not for want of ${HEADER}:\n${out}")
  endif()
  message(STATUS "${TARGET}: ${HEADER} is out of reach, as the layering says")
else()
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${TARGET} did not compile:\n${out}")
  endif()
  message(STATUS "${TARGET} compiled")
endif()
