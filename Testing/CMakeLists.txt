find_package(GTest REQUIRED)
include(GoogleTest)

# Real data sets live beside the project (../shared/data); tests skip when absent.
get_filename_component(MTFN_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)

# Each test's ctest timeout, s: under the sanitizers everything runs 2-15 times slower
# (Docs/Reliability.md; the live-session tests wait for their path to be covered).
if(MTFN_SANITIZE)
  set(MTFN_TEST_TIMEOUT 3000)
else()
  set(MTFN_TEST_TIMEOUT 600)
endif()

# mtfn_add_gtest(<name> <sources>...): one GoogleTest executable, each test its own ctest entry.
function(mtfn_add_gtest name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mtfn GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/Cxx)
  target_compile_definitions(${name} PRIVATE
    MTFN_SHARED_DATA="${MTFN_SHARED_DATA}"
    MTFN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MTFN_CLI="$<TARGET_FILE:mtfn_cli>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${MTFN_TEST_TIMEOUT})
  mtfn_sanitizer_environment_discovered(${name})  # -DMTFN_SANITIZE's runtime options
endfunction()

add_subdirectory(Cxx)
add_subdirectory(Layering)
add_subdirectory(Fuzz)  # the parsers' fuzz targets; smoke tests in every build
if(MTFN_BUILD_BENCHMARKS)
  add_subdirectory(Benchmarks)
endif()
