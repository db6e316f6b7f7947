# mtfn_igtl: the OpenIGTLink client, store and server of the standalone build (network at
# the edge of the engine, its own library). Never built in Slicer mode: there
# SlicerOpenIGTLink owns the connection and brings OpenIGTLink 3, whose igtl_* symbols would
# clash with Debian's 1.11 used here.
#
# Debian's OpenIGTLink 1.11 config sits in <libdir>/openigtlink or /usr/lib/openigtlink and
# defines no imported target (Docs/OpenIGTLink.md); wrap it in one. Its
# OpenIGTLink_REQUIRED_*_FLAGS (-fno-tree-vectorize, ...) are deliberately not applied.
# It has no version file either, so the version is checked by hand.
find_package(OpenIGTLink REQUIRED NO_MODULE
  HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openigtlink /usr/lib/openigtlink)
if(OpenIGTLink_VERSION_MAJOR LESS 1 OR (OpenIGTLink_VERSION_MAJOR EQUAL 1 AND OpenIGTLink_VERSION_MINOR LESS 11))
  message(FATAL_ERROR "OpenIGTLink ${OpenIGTLink_VERSION_MAJOR}.${OpenIGTLink_VERSION_MINOR} found, 1.11 needed (Debian: libopenigtlink-dev)")
endif()
if(NOT TARGET mtfn::OpenIGTLink)
  find_library(MTFN_OPENIGTLINK_LIBRARY NAMES OpenIGTLink HINTS ${OpenIGTLink_LIBRARY_DIRS} REQUIRED)
  add_library(mtfn::OpenIGTLink UNKNOWN IMPORTED GLOBAL)
  set_target_properties(mtfn::OpenIGTLink PROPERTIES
    IMPORTED_LOCATION "${MTFN_OPENIGTLINK_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${OpenIGTLink_INCLUDE_DIRS}")
endif()

file(GLOB _igtl_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cxx)
add_library(mtfn_igtl SHARED ${_igtl_sources})
target_include_directories(mtfn_igtl PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/..>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/mtfluoronav>)
target_link_libraries(mtfn_igtl PUBLIC mtfn PRIVATE mtfn::OpenIGTLink Threads::Threads)
set_target_properties(mtfn_igtl PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
install(TARGETS mtfn_igtl LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
