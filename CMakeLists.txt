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

# ---- render + app core + app shell (issue 6) -----------------------------------
# app/core: scene load, the parameter-change path, stepping (no GL, no ImGui).
# render/: the GL 3.3 core renderer, compiled once; its gl* calls are direct prototypes
# resolved by whichever GL library the executable links: libGL for the window
# (op-haptics), libOSMesa for snapshots (op-haptics-cli, oph_tests). Never both in one
# process: they export the same gl* symbols.
file(GLOB OPH_APP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/core/*.cpp)
add_library(oph_app_core STATIC ${OPH_APP_CORE_SOURCES})
target_link_libraries(oph_app_core PUBLIC oph_haptics oph_report oph_study)

find_package(PkgConfig REQUIRED)
pkg_check_modules(OPH_IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(OPH_OSMESA REQUIRED IMPORTED_TARGET osmesa)
set(OPH_IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends)

add_library(oph_render STATIC ${CMAKE_SOURCE_DIR}/render/camera.cpp ${CMAKE_SOURCE_DIR}/render/renderer.cpp)
target_include_directories(oph_render PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(oph_render PUBLIC Eigen3::Eigen)

# Debian's libimgui.a holds an OpenGL 3 backend whose loader dlopens libGL; this object
# library compiles the shipped backend source with direct prototypes instead, and is linked
# (as objects, so it wins over the archive's member) into every executable.
add_library(oph_imgui_gl3 OBJECT ${OPH_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp)
target_compile_definitions(oph_imgui_gl3 PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM)
target_compile_options(oph_imgui_gl3 PRIVATE -w -include ${CMAKE_SOURCE_DIR}/render/gl.hpp)
target_link_libraries(oph_imgui_gl3 PUBLIC PkgConfig::OPH_IMGUI)
target_include_directories(oph_imgui_gl3 SYSTEM PUBLIC /usr/include/imgui/backends)

add_library(oph_shell STATIC ${CMAKE_SOURCE_DIR}/app/shell/panel.cpp ${CMAKE_SOURCE_DIR}/app/shell/frame.cpp)
target_link_libraries(oph_shell PUBLIC oph_app_core oph_render PkgConfig::OPH_IMGUI)
target_include_directories(oph_shell SYSTEM PUBLIC /usr/include/imgui /usr/include/imgui/backends)

add_library(oph_snapshot STATIC ${CMAKE_SOURCE_DIR}/render/offscreen.cpp ${CMAKE_SOURCE_DIR}/app/shell/snapshot_image.cpp)
target_link_libraries(oph_snapshot PUBLIC oph_shell PkgConfig::OPH_OSMESA)
target_link_libraries(op-haptics-cli PRIVATE oph_snapshot oph_imgui_gl3)

find_package(glfw3 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL GLX)
file(GLOB OPH_GUI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/gui/*.cpp)
add_executable(op-haptics ${OPH_GUI_SOURCES})
target_link_libraries(op-haptics PRIVATE oph_shell oph_imgui_gl3 glfw OpenGL::OpenGL OpenGL::GLX)

if(OPH_BUILD_TESTS)
  target_link_libraries(oph_tests PRIVATE oph_snapshot oph_imgui_gl3)
  target_compile_definitions(oph_tests PRIVATE OPH_GUI_PATH="$<TARGET_FILE:op-haptics>"
    OPH_GOLDEN_DIR="${CMAKE_SOURCE_DIR}/tests/golden")
  add_dependencies(oph_tests op-haptics)
  # golden-image comparisons: one test per line of tests/golden/cases.txt
  # ("NAME snapshot options..."), the same list tests/golden/regenerate.sh renders
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/golden)
  # a changed cases.txt re-runs the configure step, so the tests take its new options
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/golden/cases.txt)
  file(STRINGS ${CMAKE_SOURCE_DIR}/tests/golden/cases.txt OPH_GOLDEN_CASES REGEX "^[a-z]")
  foreach(line IN LISTS OPH_GOLDEN_CASES)
    separate_arguments(words UNIX_COMMAND "${line}")
    list(POP_FRONT words name)
    add_test(NAME golden.${name}
      COMMAND op-haptics-cli snapshot ${words}
        --out ${CMAKE_BINARY_DIR}/golden/${name}.png
        --compare ${CMAKE_SOURCE_DIR}/tests/golden/${name}.png
        --diff ${CMAKE_BINARY_DIR}/golden/${name}-diff.png)
    set_tests_properties(golden.${name} PROPERTIES TIMEOUT 120)
  endforeach()
endif()
