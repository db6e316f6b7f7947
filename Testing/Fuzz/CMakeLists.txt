# The parsers' fuzz targets (Docs/Reliability.md): one LLVMFuzzerTestOneInput per parser.
#   -DMTFN_FUZZ=ON (clang, with -DMTFN_SANITIZE=address,undefined): libFuzzer executables,
#     run by hand for long runs; their ctest entries run the seeds and a few thousand inputs.
#   otherwise (GCC, CI): each target with FuzzDriver.cxx's main(), which runs every seed
#     and deterministic mutations of each; a smoke test of a second or two.
# The seeds: the files of every format as the project's writers make them (mtfnFuzzSeeds,
# run by the Fuzz.Seeds fixture into Seeds/), Resources/, the real data's headers where
# ../shared/data is present, and Corpus/<kind>/ (inputs written by hand, and those of past
# findings, which every run replays).
set(MTFN_FUZZ_SEEDS "${CMAKE_CURRENT_BINARY_DIR}/Seeds")
set(MTFN_FUZZ_SMOKE_MUTATIONS 300 CACHE STRING "Mutations per seed in the fuzz smoke tests (driver build)")

if(MTFN_FUZZ)
  # Coverage feedback where the parsers live (the rest of the engine is not fuzzed).
  foreach(_t mtfn_Core mtfn_Geometry mtfn_Monitor mtfn_IO mtfn_Evaluation mtfn_igtl)
    target_compile_options(${_t} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
endif()

# Each target's seed folders, one line "<Name> <folder>..." per target, for run-fuzzers.sh.
set(MTFN_FUZZ_CORPORA_FILE "${CMAKE_CURRENT_BINARY_DIR}/corpora.txt")
file(WRITE "${MTFN_FUZZ_CORPORA_FILE}" "")

add_executable(mtfnFuzzSeeds FuzzSeeds.cxx)
target_link_libraries(mtfnFuzzSeeds PRIVATE mtfn mtfn_igtl)
add_test(NAME Fuzz.Seeds COMMAND mtfnFuzzSeeds ${MTFN_FUZZ_SEEDS} ${MTFN_SHARED_DATA})
set_tests_properties(Fuzz.Seeds PROPERTIES FIXTURES_SETUP mtfn_fuzz_seeds TIMEOUT 120)
mtfn_sanitizer_environment(Fuzz.Seeds)

# mtfn_fuzz_target(<Name> <kind> [extra seed folders...]): Fuzz<Name>.cxx as mtfnFuzz<Name>,
# seeded from Seeds/<kind>, Corpus/<kind> and the extra folders; ctest Fuzz.<Name>.
function(mtfn_fuzz_target name kind)
  set(_exe mtfnFuzz${name})
  if(MTFN_FUZZ)
    add_executable(${_exe} Fuzz${name}.cxx)
    target_compile_options(${_exe} PRIVATE -fsanitize=fuzzer)
    target_link_options(${_exe} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${_exe} Fuzz${name}.cxx FuzzDriver.cxx)
  endif()
  target_link_libraries(${_exe} PRIVATE mtfn mtfn_igtl)
  set(_dirs ${MTFN_FUZZ_SEEDS}/${kind})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/Corpus/${kind})
    list(APPEND _dirs ${CMAKE_CURRENT_SOURCE_DIR}/Corpus/${kind})
  endif()
  list(APPEND _dirs ${ARGN})
  if(MTFN_FUZZ)
    # libFuzzer adds what it finds to its first folder: a scratch one in the build tree.
    set(_work ${CMAKE_CURRENT_BINARY_DIR}/Work/${name})
    file(MAKE_DIRECTORY ${_work})
    add_test(NAME Fuzz.${name} COMMAND ${_exe} -runs=5000 -seed=1 -timeout=10 -rss_limit_mb=2048 ${_work} ${_dirs})
  else()
    add_test(NAME Fuzz.${name} COMMAND ${_exe} --mutations ${MTFN_FUZZ_SMOKE_MUTATIONS} ${_dirs})
  endif()
  set_tests_properties(Fuzz.${name} PROPERTIES FIXTURES_REQUIRED mtfn_fuzz_seeds TIMEOUT 120)
  string(REPLACE ";" " " _line "${name} ${_dirs}")
  file(APPEND "${MTFN_FUZZ_CORPORA_FILE}" "${_line}\n")
  mtfn_sanitizer_environment(Fuzz.${name})
endfunction()

set(_res ${PROJECT_SOURCE_DIR}/Resources)
mtfn_fuzz_target(IgtlMessages igtl)
mtfn_fuzz_target(CArmJson carm)
mtfn_fuzz_target(FrameJson frame ${_res}/Frames)
mtfn_fuzz_target(PyramidJson pyramid ${_res}/Phantoms)
mtfn_fuzz_target(PoseJson pose)
mtfn_fuzz_target(ResultJson result)
mtfn_fuzz_target(TrackerCalibration trackercalibration)
mtfn_fuzz_target(ToolCalibration toolcalibration)
mtfn_fuzz_target(MonitorLayout layout ${_res}/MonitorLayouts)
mtfn_fuzz_target(PlusSequence plus)
mtfn_fuzz_target(PoseCsv posecsv)
mtfn_fuzz_target(TargetsCsv targets)
mtfn_fuzz_target(StudyCsv study)
mtfn_fuzz_target(DicomGeometry dicom)
