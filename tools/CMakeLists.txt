# tools/floor: so3nmpc_floor, the recovery floor by multiple shooting and Ipopt (optional:
# skipped when pkg-config does not find ipopt).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(FLOOR_IPOPT IMPORTED_TARGET ipopt)
endif()
find_package(CLI11 QUIET)
if(FLOOR_IPOPT_FOUND AND CLI11_FOUND)
  add_library(so3nmpc_floor_lib STATIC floor/floor_model.cpp floor/floor_nlp.cpp)
  target_include_directories(so3nmpc_floor_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/floor)
  target_link_libraries(so3nmpc_floor_lib PUBLIC Eigen3::Eigen so3nmpc_io so3nmpc_model PkgConfig::FLOOR_IPOPT
                        PRIVATE so3nmpc_warnings)
  add_executable(so3nmpc_floor floor/main.cpp)
  set_target_properties(so3nmpc_floor PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(so3nmpc_floor PRIVATE so3nmpc_floor_lib CLI11::CLI11 so3nmpc_warnings)
  target_compile_definitions(so3nmpc_floor PRIVATE
    SO3NMPC_DEFAULT_VEHICLE="${PROJECT_SOURCE_DIR}/configs/vehicles/firefly.yaml")
else()
  message(STATUS "so3nmpc_floor: skipped (needs pkg-config ipopt and CLI11)")
endif()
