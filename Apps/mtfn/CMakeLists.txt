# mtfn: the command-line tool. One file per subcommand in Commands/.
file(GLOB _cmd_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Commands/*.cxx)
add_executable(mtfn_cli main.cxx CommandSupport.cxx BenchSupport.cxx CaseSimulation.cxx SessionSimulation.cxx LiveNavigation.cxx TipPathPlot.cxx BackgroundReplay.cxx ${_cmd_sources})
set_target_properties(mtfn_cli PROPERTIES OUTPUT_NAME mtfn)
target_include_directories(mtfn_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mtfn_cli PRIVATE mtfn CLI11::CLI11 nlohmann_json::nlohmann_json)
# OpenIGTLink commands (igtl-receive, serve): the standalone network library.
target_link_libraries(mtfn_cli PRIVATE mtfn_igtl)
# Where the tool finds Resources/ when run from the build tree (the install tree uses
# <prefix>/share/mtfluoronav, found relative to the executable).
target_compile_definitions(mtfn_cli PRIVATE MTFN_SOURCE_RESOURCES="${PROJECT_SOURCE_DIR}/Resources")
install(TARGETS mtfn_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
