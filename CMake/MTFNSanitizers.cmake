# Sanitizer and fuzzing builds (Docs/Reliability.md). Long-run builds of their own, never
# part of .ci/run:
#
#   -DMTFN_SANITIZE=address,undefined   ASan + LSan + UBSan over the whole C++ suite
#   -DMTFN_SANITIZE=thread              TSan, for the threaded test executables
#   -DMTFN_FUZZ=ON                      the parsers' libFuzzer targets (clang only)
#
# Accepted MTFN_SANITIZE values: "" (off), address, undefined, "address,undefined", thread.
# UBSan never recovers (-fno-sanitize-recover=all): a finding aborts the test, so the suite
# cannot pass with one. The runtime options and the suppression files
# (Testing/Sanitizers/, policy in their README) reach every test through ctest's
# ENVIRONMENT property: MTFN_SANITIZER_TEST_ENVIRONMENT, which the test helpers attach.
set(MTFN_SANITIZE "" CACHE STRING "Sanitizers for a checking build: address,undefined | address | undefined | thread")
set_property(CACHE MTFN_SANITIZE PROPERTY STRINGS "" "address,undefined" "address" "undefined" "thread")
option(MTFN_FUZZ "Build the parsers' libFuzzer targets (clang; Testing/Fuzz)" OFF)

set(MTFN_SANITIZER_TEST_ENVIRONMENT "")
set(_mtfn_supp "${PROJECT_SOURCE_DIR}/Testing/Sanitizers")

if(MTFN_SANITIZE)
  string(REPLACE "," ";" _mtfn_san_list "${MTFN_SANITIZE}")
  list(SORT _mtfn_san_list)
  list(REMOVE_DUPLICATES _mtfn_san_list)
  string(REPLACE ";" "," _mtfn_san_norm "${_mtfn_san_list}")
  if(NOT _mtfn_san_norm MATCHES "^(address|undefined|address,undefined|thread)$")
    message(FATAL_ERROR "MTFN_SANITIZE='${MTFN_SANITIZE}' is not supported: use address,undefined "
                        "(ASan+UBSan), address, undefined or thread (TSan cannot be combined with ASan)")
  endif()
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "MTFN_SANITIZE needs GCC or Clang (found ${CMAKE_CXX_COMPILER_ID})")
  endif()
  # Line tables are enough for the reports' stack traces, and cheaper to build than -g.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    set(_mtfn_san_debug -gline-tables-only)
  else()
    set(_mtfn_san_debug -g1)
  endif()
  set(_mtfn_san_flags -fsanitize=${_mtfn_san_norm} -fno-omit-frame-pointer ${_mtfn_san_debug})
  if("undefined" IN_LIST _mtfn_san_list)
    list(APPEND _mtfn_san_flags -fno-sanitize-recover=all)
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      # Part of clang's "undefined" group but not GCC's: an out-of-range double -> int.
      list(APPEND _mtfn_san_flags -fsanitize=float-cast-overflow)
    endif()
  endif()
  add_compile_options(${_mtfn_san_flags})
  add_link_options(${_mtfn_san_flags})

  if("thread" IN_LIST _mtfn_san_list)
    list(APPEND MTFN_SANITIZER_TEST_ENVIRONMENT
      "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:history_size=4:suppressions=${_mtfn_supp}/tsan.supp"
      # OpenCV's TBB pool and Tesseract's OpenMP (libgomp) are not instrumented: TSan cannot
      # see their synchronisation and would report every hand-over. They run single-threaded
      # here; the engine's own threads (std::thread) are what this build checks.
      "OPENCV_FOR_THREADS_NUM=1" "OMP_NUM_THREADS=1")
  endif()
  if("address" IN_LIST _mtfn_san_list)
    list(APPEND MTFN_SANITIZER_TEST_ENVIRONMENT
      "ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1"
      "LSAN_OPTIONS=print_suppressions=0:suppressions=${_mtfn_supp}/lsan.supp")
  endif()
  if("undefined" IN_LIST _mtfn_san_list)
    list(APPEND MTFN_SANITIZER_TEST_ENVIRONMENT
      "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:suppressions=${_mtfn_supp}/ubsan.supp")
  endif()
  message(STATUS "Sanitizers: ${_mtfn_san_norm} (tests run with ${MTFN_SANITIZER_TEST_ENVIRONMENT})")
endif()

if(MTFN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MTFN_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_C_COMPILER=clang "
                        "-DCMAKE_CXX_COMPILER=clang++ (Debian: clang, libclang-rt-14-dev)")
  endif()
  if(NOT _mtfn_san_norm STREQUAL "address,undefined")
    # The fuzz targets link the engine: it must carry the same checks as the targets.
    message(FATAL_ERROR "MTFN_FUZZ=ON needs -DMTFN_SANITIZE=address,undefined (the engine instrumented like the targets)")
  endif()
endif()

# mtfn_sanitizer_environment(<test>...): the sanitizer runtime options on tests made by add_test.
function(mtfn_sanitizer_environment)
  if(MTFN_SANITIZER_TEST_ENVIRONMENT AND ARGN)
    set_tests_properties(${ARGN} PROPERTIES ENVIRONMENT "${MTFN_SANITIZER_TEST_ENVIRONMENT}")
  endif()
endfunction()

# mtfn_sanitizer_environment_discovered(<target>): the same on the tests gtest_discover_tests
# finds in <target> (call it after that). They exist only when ctest runs, and a list passed
# through its PROPERTIES loses its separators, so a ctest include file that runs after the
# discovered ones sets the property on the list they define (<target>_TESTS).
function(mtfn_sanitizer_environment_discovered target)
  if(NOT MTFN_SANITIZER_TEST_ENVIRONMENT)
    return()
  endif()
  set(_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_sanitizer_environment.cmake")
  file(WRITE "${_file}" "if(${target}_TESTS)\n  set_tests_properties(\${${target}_TESTS} PROPERTIES ENVIRONMENT [==[${MTFN_SANITIZER_TEST_ENVIRONMENT}]==])\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${_file}")
endfunction()

# mtfn_itk_clang_compat(<target>...): lets clang (the fuzzing build's compiler) compile the
# targets that include ITK headers (CMake/ITKClangCompat.h.in says why). Nothing for GCC.
function(mtfn_itk_clang_compat)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    return()
  endif()
  find_file(MTFN_ITK_COMPILER_DETECTION itk_compiler_detection.h PATHS ${ITK_INCLUDE_DIRS} NO_DEFAULT_PATH)
  if(NOT MTFN_ITK_COMPILER_DETECTION)
    return()
  endif()
  set(_shim "${PROJECT_BINARY_DIR}/ITKClangCompat.h")
  configure_file("${PROJECT_SOURCE_DIR}/CMake/ITKClangCompat.h.in" "${_shim}" @ONLY)
  foreach(_t ${ARGN})
    if(TARGET ${_t})
      target_compile_options(${_t} PRIVATE "SHELL:-include ${_shim}")
    endif()
  endforeach()
endfunction()
