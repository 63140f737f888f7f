find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers: finite differences, random rotations, the heap-allocation counter.
add_library(so3nmpc_testing STATIC testing/alloc_counter.cpp)
target_include_directories(so3nmpc_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(so3nmpc_testing PUBLIC so3nmpc_core GTest::gtest)

set(SO3NMPC_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Reference data beside the clone")
set(SO3NMPC_FIXTURE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/fixtures")

# tests/unit/<module>/test_*.cpp: one executable per file, linked to that module only.
file(GLOB unit_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/unit/*)
foreach(dir ${unit_dirs})
  if(IS_DIRECTORY ${dir})
    get_filename_component(module ${dir} NAME)
    file(GLOB files CONFIGURE_DEPENDS ${dir}/test_*.cpp)
    foreach(f ${files})
      get_filename_component(stem ${f} NAME_WE)
      set(exe unit_${module}_${stem})
      add_executable(${exe} ${f})
      target_link_libraries(${exe} PRIVATE so3nmpc_${module} so3nmpc_testing GTest::gtest_main so3nmpc_warnings)
      target_compile_definitions(${exe} PRIVATE
        SO3NMPC_SHARED_DATA_DIR="${SO3NMPC_SHARED_DATA_DIR}"
        SO3NMPC_FIXTURE_DIR="${SO3NMPC_FIXTURE_DIR}"
        SO3NMPC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
      gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
    endforeach()
  endif()
endforeach()

# tests/integration/test_*.cpp: closed-loop and cross-module tests against the whole library.
file(GLOB integ CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_*.cpp)
foreach(f ${integ})
  get_filename_component(stem ${f} NAME_WE)
  set(exe integration_${stem})
  add_executable(${exe} ${f})
  target_link_libraries(${exe} PRIVATE so3nmpc_io so3nmpc_testing GTest::gtest_main so3nmpc_warnings)
  target_compile_definitions(${exe} PRIVATE
    SO3NMPC_SHARED_DATA_DIR="${SO3NMPC_SHARED_DATA_DIR}"
    SO3NMPC_FIXTURE_DIR="${SO3NMPC_FIXTURE_DIR}"
    SO3NMPC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs"
    SO3NMPC_CLI_PATH="$<$<TARGET_EXISTS:so3nmpc_cli>:$<TARGET_FILE:so3nmpc_cli>>")
  gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS integration)
endforeach()

# The Ipopt oracle: an independent NLP solve of the same discretised OCP.
if(SO3NMPC_WITH_IPOPT)
  find_package(PkgConfig)
  if(PkgConfig_FOUND)
    pkg_check_modules(IPOPT IMPORTED_TARGET ipopt)
  endif()
  file(GLOB oracle CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/oracle/test_*.cpp)
  if(IPOPT_FOUND AND oracle)
    foreach(f ${oracle})
      get_filename_component(stem ${f} NAME_WE)
      set(exe oracle_${stem})
      add_executable(${exe} ${f})
      target_link_libraries(${exe} PRIVATE so3nmpc_nmpc so3nmpc_testing GTest::gtest_main PkgConfig::IPOPT)
      target_compile_definitions(${exe} PRIVATE SO3NMPC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
      gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS oracle)
    endforeach()
  endif()
  # tools/floor (so3nmpc_floor, the recovery floor by Ipopt), when tools/ built it.
  if(TARGET so3nmpc_floor_lib AND TARGET so3nmpc_floor)
    add_executable(floor_test_recovery_floor floor/test_recovery_floor.cpp)
    target_link_libraries(floor_test_recovery_floor PRIVATE so3nmpc_floor_lib so3nmpc_model GTest::gtest_main)
    target_compile_definitions(floor_test_recovery_floor PRIVATE
      SO3NMPC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs"
      SO3NMPC_FLOOR_EXE="$<TARGET_FILE:so3nmpc_floor>")
    add_dependencies(floor_test_recovery_floor so3nmpc_floor)
    gtest_discover_tests(floor_test_recovery_floor DISCOVERY_TIMEOUT 60 PROPERTIES LABELS floor)
  endif()
endif()

# find_package(so3nmpc) from another project, against a real install tree.
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
    -DCXX=${CMAKE_CXX_COMPILER} -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(consumer_find_package PROPERTIES LABELS install TIMEOUT 600)
