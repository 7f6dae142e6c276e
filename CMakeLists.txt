cmake_minimum_required(VERSION 3.18)

# The version is defined once, in VERSION; pyproject.toml reads the same file.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/VERSION" DLOMIMIC_VERSION)
string(STRIP "${DLOMIMIC_VERSION}" DLOMIMIC_VERSION)
project(dlomimic VERSION ${DLOMIMIC_VERSION} LANGUAGES CXX)

option(DLOMIMIC_BUILD_TESTS "Build the C++ unit tests (GoogleTest, CTest)" ON)
option(DLOMIMIC_BUILD_BENCHMARKS "Build the C++ benchmarks (Google Benchmark)" ON)
option(DLOMIMIC_BUILD_PYTHON "Build the pybind11 module dlomimic._core" ON)
option(DLOMIMIC_WITH_SIM "Build the MuJoCo simulation (needs libmujoco-dev)" ON)
option(DLOMIMIC_WITH_REMOTE "Build the remote robot client (needs libzmq3-dev, cppzmq-dev)" ON)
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
  cpp/src/control/passivity.cpp
  cpp/src/control/time_warp.cpp
  cpp/src/control/trajectory.cpp
  cpp/src/control/haptic_primitive.cpp
  cpp/src/perception/grasp_orientation.cpp
  cpp/src/planning/segmentation.cpp
  cpp/src/robot/safety.cpp
  cpp/src/robot/differential_ik.cpp
  cpp/src/teleop/bilateral_coupling.cpp
  cpp/src/teleop/recording_block.cpp
  cpp/src/teleop/teleop_session.cpp
  cpp/src/execution/min_jerk_motion.cpp
  cpp/src/execution/support_primitive.cpp
  cpp/src/execution/idle_primitive.cpp
  cpp/src/execution/grasp_motion.cpp
  cpp/src/execution/task_plan.cpp
  cpp/src/execution/arm_primitive.cpp
  cpp/src/execution/force_stats.cpp
  cpp/src/execution/internal_force_regulator.cpp
  cpp/src/execution/task_runner.cpp
  cpp/src/execution/grip_check.cpp
  cpp/src/execution/cycle_pacer.cpp
)
target_include_directories(dlomimic_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
# cpp/src holds the internal headers (validate.hpp), never installed.
target_include_directories(dlomimic_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
target_link_libraries(dlomimic_core PUBLIC Eigen3::Eigen)
target_compile_options(dlomimic_core PRIVATE -Wall -Wextra -Wpedantic)

# ---- the simulation: MuJoCo 2.2 C API ----------------------------------------
if(DLOMIMIC_WITH_SIM)
  find_package(mujoco REQUIRED)
  add_library(dlomimic_sim STATIC
    cpp/src/sim/scene.cpp
    cpp/src/sim/simulator.cpp
    cpp/src/sim/scene_facts.cpp
    cpp/src/sim/gl_platform.cpp
    cpp/src/sim/renderer.cpp
    cpp/src/sim/viewer.cpp
    cpp/src/sim/cartesian_controller.cpp
    cpp/src/sim/sim_robot.cpp
    cpp/src/sim/sim_benchmark.cpp
    cpp/src/sim/state_log.cpp
  )
  target_link_libraries(dlomimic_sim PUBLIC dlomimic_core mujoco::mujoco ${CMAKE_DL_LIBS})
  target_include_directories(dlomimic_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
  # Rendering: libOSMesa is dlopen'ed at run time, not linked (renderer.hpp: MuJoCo picks the GL
  # platform once per process from the loaded libraries); only its header is needed here. GLFW for
  # the viewer window loads libGL itself.
  find_package(glfw3 3.3 REQUIRED)
  find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
  target_include_directories(dlomimic_sim PRIVATE ${OSMESA_INCLUDE_DIR})
  target_link_libraries(dlomimic_sim PRIVATE glfw)
  target_compile_options(dlomimic_sim PRIVATE -Wall -Wextra -Wpedantic)
endif()

# ---- the remote robot: the robot protocol's client over ZeroMQ (cppzmq, libzmq) --------------------
if(DLOMIMIC_WITH_REMOTE)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
  find_path(CPPZMQ_INCLUDE_DIR zmq.hpp REQUIRED)
  add_library(dlomimic_remote STATIC
    cpp/src/remote/protocol.cpp
    cpp/src/remote/remote_robot.cpp
  )
  target_link_libraries(dlomimic_remote PUBLIC dlomimic_core PRIVATE PkgConfig::ZMQ)
  target_include_directories(dlomimic_remote PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src ${CPPZMQ_INCLUDE_DIR})
  target_compile_options(dlomimic_remote PRIVATE -Wall -Wextra -Wpedantic)
endif()

# ---- Python bindings -----------------------------------------------------------
if(DLOMIMIC_BUILD_PYTHON)
  find_package(Python 3.8 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  pybind11_add_module(_core
    cpp/bindings/module.cpp
    cpp/bindings/bind_error.cpp
    cpp/bindings/bind_so3.cpp
    cpp/bindings/bind_admittance_params.cpp
    cpp/bindings/bind_adapted_gains.cpp
    cpp/bindings/bind_variable_admittance.cpp
    cpp/bindings/bind_passivity.cpp
    cpp/bindings/bind_time_warp.cpp
    cpp/bindings/bind_trajectory.cpp
    cpp/bindings/bind_haptic_primitive.cpp
    cpp/bindings/bind_grasp_orientation.cpp
    cpp/bindings/bind_segmentation.cpp
    cpp/bindings/bind_bilateral_coupling.cpp
    cpp/bindings/bind_safety.cpp
    cpp/bindings/bind_robot_interface.cpp
    cpp/bindings/bind_recording_block.cpp
    cpp/bindings/bind_task_runner.cpp
  )
  target_link_libraries(_core PRIVATE dlomimic_core)
  target_compile_definitions(_core PRIVATE DLOMIMIC_VERSION_STRING="${PROJECT_VERSION}")
  if(TARGET dlomimic_sim)
    target_link_libraries(_core PRIVATE dlomimic_sim)
    target_sources(_core PRIVATE
      cpp/bindings/bind_scene.cpp
      cpp/bindings/bind_simulator.cpp
      cpp/bindings/bind_sim_robot.cpp
      cpp/bindings/bind_sim_benchmark.cpp
      cpp/bindings/bind_renderer.cpp
      cpp/bindings/bind_viewer.cpp
      cpp/bindings/bind_teleop_session.cpp
    )
    target_compile_definitions(_core PRIVATE DLOMIMIC_WITH_SIM=1)
  endif()
  if(TARGET dlomimic_remote)
    target_link_libraries(_core PRIVATE dlomimic_remote)
    target_sources(_core PRIVATE cpp/bindings/bind_remote.cpp)
    target_compile_definitions(_core PRIVATE DLOMIMIC_WITH_REMOTE=1)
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
    tests/cpp/test_passivity.cpp
    tests/cpp/test_time_warp.cpp
    tests/cpp/test_trajectory.cpp
    tests/cpp/test_haptic_primitive.cpp
    tests/cpp/test_grasp_orientation.cpp
    tests/cpp/test_per_cycle_allocation.cpp
    tests/cpp/allocation_counter.cpp
    tests/cpp/test_segmentation.cpp
    tests/cpp/test_bilateral_coupling.cpp
    tests/cpp/test_teleop_session.cpp
    tests/cpp/test_task_runner.cpp
    tests/cpp/test_cycle_pacer.cpp
    tests/cpp/test_internal_force_regulator.cpp
    tests/cpp/test_recording_block.cpp
  )
  if(TARGET dlomimic_sim)
    list(APPEND DLOMIMIC_TESTS tests/cpp/test_renderer.cpp)
    list(APPEND DLOMIMIC_TESTS tests/cpp/test_scene.cpp)
    list(APPEND DLOMIMIC_TESTS tests/cpp/test_cartesian_controller.cpp)
    list(APPEND DLOMIMIC_TESTS tests/cpp/test_state_log.cpp)
  endif()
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
  add_executable(dlomimic_bench cpp/benchmarks/bench_core.cpp cpp/benchmarks/bench_segmentation.cpp)
  target_link_libraries(dlomimic_bench PRIVATE dlomimic_core benchmark::benchmark_main)
endif()
