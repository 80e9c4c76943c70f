cmake_minimum_required(VERSION 3.25)
project(op_haptics VERSION 0.1.0 LANGUAGES CXX)

# Oriented-particle deformable haptics (Ding, Mitake & Hasegawa 2015).
# Dependencies point one way: app -> render, haptics -> engine.
# The engine links no GL, GLFW, ImGui or device code.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OPH_WERROR "Treat warnings as errors" ON)
option(OPH_BUILD_TESTS "Build the GoogleTest suite" ON)
option(OPH_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(OPH_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(assimp REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(tomlplusplus REQUIRED)

# ---- engine: OP deformation, meshes, particle placement, blending ----------
file(GLOB OPH_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/engine/*.cpp)
add_library(oph_engine STATIC ${OPH_ENGINE_SOURCES})
target_include_directories(oph_engine PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(oph_engine PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus PRIVATE assimp::assimp)
target_compile_definitions(oph_engine PUBLIC
  OPH_ASSET_DIR="${CMAKE_SOURCE_DIR}/assets")

# ---- haptics: proxy, couplings, devices, the 1 kHz loop ------------------------
file(GLOB OPH_HAPTICS_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/haptics/*.cpp)
add_library(oph_haptics STATIC ${OPH_HAPTICS_SOURCES})
target_include_directories(oph_haptics PUBLIC ${CMAKE_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(oph_haptics PUBLIC oph_engine Threads::Threads)

# ---- headless command line: everything without a window -------------------
file(GLOB OPH_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/cli/*.cpp)
add_executable(op-haptics-cli ${OPH_CLI_SOURCES})
target_link_libraries(op-haptics-cli PRIVATE oph_haptics)

# ---- report: dependency-free PNG writer and plot renderer -------------------
file(GLOB OPH_REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/report/*.cpp)
add_library(oph_report STATIC ${OPH_REPORT_SOURCES})
target_include_directories(oph_report PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(op-haptics-cli PRIVATE oph_report)

# ---- asset tools (committed, so every asset can be regenerated) -------------
if(EXISTS ${CMAKE_SOURCE_DIR}/assets/tools/simplify_mesh.cpp)
  add_executable(oph-simplify-mesh ${CMAKE_SOURCE_DIR}/assets/tools/simplify_mesh.cpp)
  target_link_libraries(oph-simplify-mesh PRIVATE oph_engine meshoptimizer::meshoptimizer)
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/assets/tools/make_box.cpp)
  add_executable(oph-make-box ${CMAKE_SOURCE_DIR}/assets/tools/make_box.cpp)
  target_link_libraries(oph-make-box PRIVATE oph_engine)
endif()

# ---- tests -------------------------------------------------------------------
if(OPH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB OPH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.cpp)
  add_executable(oph_tests ${OPH_TEST_SOURCES})
  target_link_libraries(oph_tests PRIVATE oph_report)
  target_link_libraries(oph_tests PRIVATE oph_haptics GTest::gtest GTest::gtest_main)
  target_compile_definitions(oph_tests PRIVATE
    OPH_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
    OPH_CLI_PATH="$<TARGET_FILE:op-haptics-cli>")
  add_dependencies(oph_tests op-haptics-cli)
  include(GoogleTest)
  gtest_discover_tests(oph_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# ---- study: what accuracy costs in time (issue 7): sweeps, reference, live probe ----
file(GLOB OPH_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/study/*.cpp)
add_library(oph_study STATIC ${OPH_STUDY_SOURCES})
target_include_directories(oph_study PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(oph_study PUBLIC oph_haptics oph_report)
target_link_libraries(op-haptics-cli PRIVATE oph_study)
if(OPH_BUILD_TESTS)
  target_link_libraries(oph_tests PRIVATE oph_study)
endif()

# ---- benchmarks --------------------------------------------------------------
if(OPH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  # one executable, so ratios between benchmarks are measured in one run
  file(GLOB OPH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/bench/*.cpp)
  add_executable(oph_bench_engine ${OPH_BENCH_SOURCES})
  target_link_libraries(oph_bench_engine PRIVATE oph_haptics benchmark::benchmark)
endif()
