find_package(benchmark REQUIRED)
# bench/bench_*.cpp: one Google Benchmark executable per file.
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(f ${bench_srcs})
  get_filename_component(stem ${f} NAME_WE)
  add_executable(${stem} ${f})
  target_link_libraries(${stem} PRIVATE so3nmpc_io benchmark::benchmark so3nmpc_warnings)
  target_compile_definitions(${stem} PRIVATE
    SO3NMPC_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    SO3NMPC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
  set_target_properties(${stem} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
