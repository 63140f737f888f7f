cmake_minimum_required(VERSION 3.25)
project(so3nmpc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(SO3NMPC_WERROR "Treat warnings as errors" OFF)
option(SO3NMPC_BUILD_TESTS "Build the test suite" ON)
option(SO3NMPC_BUILD_BENCH "Build the benchmarks" ON)
option(SO3NMPC_BUILD_APPS "Build the CLI" ON)
option(SO3NMPC_WITH_IPOPT "Build the Ipopt oracle test" ON)
option(SO3NMPC_BUILD_TOOLS "Build tools/ (so3nmpc_floor, if Ipopt is found)" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(so3nmpc_warnings INTERFACE)
target_compile_options(so3nmpc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-deprecated-copy)
if(SO3NMPC_WERROR)
  target_compile_options(so3nmpc_warnings INTERFACE -Werror)
endif()

# One library per pipeline stage: src/<module>/*.cpp with headers in include/so3nmpc/<module>/.
# A module without sources is header-only (INTERFACE). Dependencies point only downward.
set(SO3NMPC_EXPORTED_TARGETS "")
function(so3nmpc_add_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;PUBLIC_LIBS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  set(tgt so3nmpc_${name})
  if(srcs)
    add_library(${tgt} ${srcs})
    target_include_directories(${tgt} PUBLIC
      $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${tgt} PUBLIC Eigen3::Eigen ${ARG_PUBLIC_LIBS})
    foreach(d ${ARG_DEPS})
      target_link_libraries(${tgt} PUBLIC so3nmpc_${d})
    endforeach()
    target_link_libraries(${tgt} PRIVATE $<BUILD_INTERFACE:so3nmpc_warnings>)
    set_target_properties(${tgt} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  else()
    add_library(${tgt} INTERFACE)
    target_include_directories(${tgt} INTERFACE
      $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${tgt} INTERFACE Eigen3::Eigen ${ARG_PUBLIC_LIBS})
    foreach(d ${ARG_DEPS})
      target_link_libraries(${tgt} INTERFACE so3nmpc_${d})
    endforeach()
  endif()
  set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${name})
  add_library(so3nmpc::${name} ALIAS ${tgt})
  set(SO3NMPC_EXPORTED_TARGETS ${SO3NMPC_EXPORTED_TARGETS} ${tgt} PARENT_SCOPE)
endfunction()

# The pipeline, bottom to top.
so3nmpc_add_module(core)
so3nmpc_add_module(lie DEPS core)
so3nmpc_add_module(model DEPS lie)
so3nmpc_add_module(integrator DEPS model)
so3nmpc_add_module(qp DEPS core)
so3nmpc_add_module(ocp DEPS integrator)
so3nmpc_add_module(nmpc DEPS ocp qp control)
so3nmpc_add_module(control DEPS model)
so3nmpc_add_module(sim DEPS model)
so3nmpc_add_module(scenario DEPS sim control nmpc)

# Everything in one target for consumers.
add_library(so3nmpc_all INTERFACE)
target_link_libraries(so3nmpc_all INTERFACE so3nmpc_scenario)
set_target_properties(so3nmpc_all PROPERTIES EXPORT_NAME so3nmpc)
add_library(so3nmpc::so3nmpc ALIAS so3nmpc_all)
list(APPEND SO3NMPC_EXPORTED_TARGETS so3nmpc_all)

# Edge adapters: files (YAML, CSV, JSON). The core never includes these.
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
so3nmpc_add_module(io DEPS scenario PUBLIC_LIBS yaml-cpp)
get_target_property(io_type so3nmpc_io TYPE)
if(NOT io_type STREQUAL "INTERFACE_LIBRARY")
  target_link_libraries(so3nmpc_io PRIVATE nlohmann_json::nlohmann_json)
endif()

install(TARGETS ${SO3NMPC_EXPORTED_TARGETS} EXPORT so3nmpcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/so3nmpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT so3nmpcTargets NAMESPACE so3nmpc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/so3nmpc)
configure_package_config_file(cmake/so3nmpcConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/so3nmpcConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/so3nmpc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/so3nmpcConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/so3nmpcConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/so3nmpcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/so3nmpc)
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/so3nmpc/configs)

if(SO3NMPC_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(SO3NMPC_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(SO3NMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SO3NMPC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
