# Benchmarks print figures and never pass or fail (Docs/Architecture.md "Quality bar"), so none is a ctest test.
#
# DRR (issue 3): mtfnBenchDRR is the engine alone under Google Benchmark (per level,
# configuration and thread count); `mtfn bench drr` is the full run with plastimatch in
# the same process tree and JSON lines (target bench_drr runs it). Results:
# Docs/Benchmarks-DRR.md.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(mtfnBenchDRR BenchDRR.cxx)
  target_link_libraries(mtfnBenchDRR PRIVATE mtfn benchmark::benchmark)
else()
  message(STATUS "Google Benchmark not found (Debian: libbenchmark-dev): mtfnBenchDRR is not built")
endif()
add_custom_target(bench_drr COMMAND $<TARGET_FILE:mtfn_cli> bench drr DEPENDS mtfn_cli USES_TERMINAL
  COMMENT "DRR benchmark: engine vs plastimatch drr")
