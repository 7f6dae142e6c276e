cmake_minimum_required(VERSION 3.18)

# The version is defined once, in VERSION; pyproject.toml reads the same file.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/VERSION" DLOMIMIC_VERSION)
string(STRIP "${DLOMIMIC_VERSION}" DLOMIMIC_VERSION)
project(dlomimic VERSION ${DLOMIMIC_VERSION} LANGUAGES CXX)

option(DLOMIMIC_BUILD_TESTS "Build the C++ unit tests (GoogleTest, CTest)" ON)
option(DLOMIMIC_BUILD_BENCHMARKS "Build the C++ benchmarks (Google Benchmark)" ON)
option(DLOMIMIC_BUILD_PYTHON "Build the pybind11 module dlomimic._core" ON)
option(DLOMIMIC_WITH_SIM "Build the MuJoCo simulation (needs libmujoco-dev)" ON)
set(DLOMIMIC_MODULE_DIR "" CACHE PATH "Where to put the _core module (default: the build tree)")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

configure_file(cpp/include/dlomimic/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/dlomimic/version.hpp @ONLY)

# ---- the core library: control, planning (Eigen only) -----------------------
add_library(dlomimic_core STATIC
  cpp/src/error.cpp
  cpp/src/robot_interface.cpp
  cpp/src/math/so3.cpp
  cpp/src/control/admittance_params.cpp
  cpp/src/control/adapted_gains.cpp
  cpp/src/control/variable_admittance.cpp
  cpp/src/control/time_warp.cpp
  cpp/src/control/trajectory.cpp
  cpp/src/control/haptic_primitive.cpp
  cpp/src/perception/grasp_orientation.cpp
)
target_include_directories(dlomimic_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(dlomimic_core PUBLIC Eigen3::Eigen)
target_compile_options(dlomimic_core PRIVATE -Wall -Wextra -Wpedantic)

# ---- the simulation: MuJoCo 2.2 C API ----------------------------------------
# (added by the simulation issue)

# ---- Python bindings -----------------------------------------------------------
if(DLOMIMIC_BUILD_PYTHON)
  find_package(Python 3.8 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  pybind11_add_module(_core
    cpp/bindings/module.cpp
    cpp/bindings/bind_error.cpp
    cpp/bindings/bind_admittance_params.cpp
    cpp/bindings/bind_adapted_gains.cpp
    cpp/bindings/bind_variable_admittance.cpp
    cpp/bindings/bind_time_warp.cpp
    cpp/bindings/bind_trajectory.cpp
    cpp/bindings/bind_haptic_primitive.cpp
    cpp/bindings/bind_grasp_orientation.cpp
  )
  target_link_libraries(_core PRIVATE dlomimic_core)
  target_compile_definitions(_core PRIVATE DLOMIMIC_VERSION_STRING="${PROJECT_VERSION}")
  if(TARGET dlomimic_sim)
    target_link_libraries(_core PRIVATE dlomimic_sim)
    target_compile_definitions(_core PRIVATE DLOMIMIC_WITH_SIM=1)
  endif()
  if(DLOMIMIC_MODULE_DIR)
    set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${DLOMIMIC_MODULE_DIR}")
  else()
    set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/python/dlomimic")
  endif()
endif()

# ---- C++ tests -----------------------------------------------------------------
if(DLOMIMIC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  set(DLOMIMIC_TESTS
    tests/cpp/test_so3.cpp
    tests/cpp/test_admittance_params.cpp
    tests/cpp/test_adapted_gains.cpp
    tests/cpp/test_variable_admittance.cpp
    tests/cpp/test_time_warp.cpp
    tests/cpp/test_trajectory.cpp
    tests/cpp/test_haptic_primitive.cpp
    tests/cpp/test_grasp_orientation.cpp
  )
  add_executable(dlomimic_tests ${DLOMIMIC_TESTS})
  target_link_libraries(dlomimic_tests PRIVATE dlomimic_core GTest::gtest_main)
  if(TARGET dlomimic_sim)
    target_link_libraries(dlomimic_tests PRIVATE dlomimic_sim)
  endif()
  gtest_discover_tests(dlomimic_tests DISCOVERY_TIMEOUT 60)
endif()

# ---- C++ benchmarks -------------------------------------------------------------
if(DLOMIMIC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(dlomimic_bench cpp/benchmarks/bench_core.cpp)
  target_link_libraries(dlomimic_bench PRIVATE dlomimic_core benchmark::benchmark_main)
endif()
