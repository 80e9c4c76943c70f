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
option(OPH_FUZZ "Build the libFuzzer targets fuzz_* (clang only; docs/fuzzing.md)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(OPH_WERROR)
  add_compile_options(-Werror)
endif()
if(OPH_FUZZ)
  # Every library is compiled with coverage instrumentation and the sanitizers, so libFuzzer
  # sees inside our code and a bad read, a leak or undefined behaviour stops the run; the
  # fuzz_* executables add -fsanitize=fuzzer (fuzz/CMakeLists.txt). Build only those:
  # cmake --build build-fuzz --target fuzz_all
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OPH_FUZZ=ON needs clang for libFuzzer (found ${CMAKE_CXX_COMPILER_ID}): "
                        "configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -O1 -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Sanitizers, for every target (.ci/sanitize builds build-asan with "address,undefined" and
# build-tsan with "thread", both with clang-14). Undefined behaviour aborts at the first
# report instead of printing and going on.
set(OPH_SANITIZE "" CACHE STRING "Sanitizers to build with: empty, address, undefined, address,undefined, thread or thread,undefined")
if(OPH_SANITIZE)
  string(REPLACE "," ";" oph_sanitizers "${OPH_SANITIZE}")
  foreach(s IN LISTS oph_sanitizers)
    if(NOT s MATCHES "^(address|undefined|thread)$")
      message(FATAL_ERROR "OPH_SANITIZE = '${OPH_SANITIZE}': '${s}' is not one of address, undefined, thread")
    endif()
  endforeach()
  if("address" IN_LIST oph_sanitizers AND "thread" IN_LIST oph_sanitizers)
    message(FATAL_ERROR "OPH_SANITIZE = '${OPH_SANITIZE}': address and thread cannot be combined")
  endif()
  add_compile_options(-fsanitize=${OPH_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${OPH_SANITIZE})
  if("undefined" IN_LIST oph_sanitizers)
    add_compile_options(-fno-sanitize-recover=undefined)
    add_link_options(-fno-sanitize-recover=undefined)
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(assimp REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(tomlplusplus REQUIRED)

# ---- modules ---------------------------------------------------------------------------
# Each module is one folder and one static library. Its include root (build/include/NAME)
# holds links to that folder's headers only, and it sees other modules' headers only through
# the modules it links: an #include that points the wrong way fails to compile (the
# layering.* tests prove it). Only the tests and benchmarks see the whole source tree.
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OPH_IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(OPH_OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(glfw3 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL GLX)

# oph_module(NAME DIR [HEADERS_ONLY] [SOURCES files...] [DEPS ...] [PRIVATE_DEPS ...])
function(oph_module name dir)
  cmake_parse_arguments(M "HEADERS_ONLY" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  if(NOT M_SOURCES AND NOT M_HEADERS_ONLY)
    file(GLOB M_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${dir}/*.cpp)
  endif()
  file(GLOB headers CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${dir}/*.hpp ${CMAKE_SOURCE_DIR}/${dir}/*.inc)
  set(root ${CMAKE_BINARY_DIR}/include/${name})
  file(REMOVE_RECURSE ${root})
  file(MAKE_DIRECTORY ${root}/${dir})
  foreach(h IN LISTS headers)
    get_filename_component(leaf ${h} NAME)
    file(CREATE_LINK ${h} ${root}/${dir}/${leaf} SYMBOLIC)
  endforeach()
  if(M_SOURCES)
    add_library(${name} STATIC ${M_SOURCES})
    target_include_directories(${name} PUBLIC ${root})
    target_link_libraries(${name} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${root})
    target_link_libraries(${name} INTERFACE ${M_DEPS})
  endif()
endfunction()

# engine: OP deformation, meshes, particle placement, blending, scene files (no devices,
# no couplings, no GL)
oph_module(oph_engine engine DEPS Eigen3::Eigen tomlplusplus::tomlplusplus PRIVATE_DEPS assimp::assimp)
target_compile_definitions(oph_engine PRIVATE OPH_SOURCE_ASSET_DIR="${CMAKE_SOURCE_DIR}/assets")
# The group solve's wider SIMD paths (engine/group_kernel.hpp): only these two files are
# built for AVX2 / AVX-512, and the engine picks a path at run time from CPUID
# (engine/simd_path.hpp); everything else targets the x86-64 baseline. No FMA contraction:
# every path must perform the scalar path's roundings. -funroll-loops (the member loops'
# trip counts are the batches' slot counts, known only at run time) changes no rounding:
# BM_BunnyDeform avx512 45.2-45.4 -> 44.5-44.8 us (10,000 particles: no change).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set_source_files_properties(${CMAKE_SOURCE_DIR}/engine/group_kernel_avx2.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx2;-ffp-contract=off;-funroll-loops")
  set_source_files_properties(${CMAKE_SOURCE_DIR}/engine/group_kernel_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512vl;-ffp-contract=off;-funroll-loops")
endif()
# ... and the blend's and the normals' plain loops and the step's scalar turn (math.hpp's
# copy of engine/trig_series.inc), which the kernels must equal bit for bit (a build with
# FMA, a native-CPU target or another architecture, would otherwise contract them)
set_source_files_properties(${CMAKE_SOURCE_DIR}/engine/group_kernel_scalar.cpp
                            ${CMAKE_SOURCE_DIR}/engine/group_kernel_sse2.cpp
                            ${CMAKE_SOURCE_DIR}/engine/step.cpp
                            ${CMAKE_SOURCE_DIR}/engine/blend.cpp
                            ${CMAKE_SOURCE_DIR}/engine/mesh.cpp PROPERTIES
                            COMPILE_OPTIONS "-ffp-contract=off")

# haptics: one module per role (docs/architecture.md)
oph_module(oph_rt haptics/rt DEPS Threads::Threads)
oph_module(oph_proxy haptics/proxy DEPS oph_engine)
oph_module(oph_coupling haptics/coupling DEPS oph_proxy oph_engine)
oph_module(oph_devices haptics/devices DEPS oph_engine oph_rt)
oph_module(oph_spidar haptics/devices/spidar DEPS oph_devices oph_rt)
oph_module(oph_spidar_uart haptics/devices/spidar/uart DEPS oph_spidar)
oph_module(oph_device_registry haptics/devices/registry DEPS oph_devices PRIVATE_DEPS oph_spidar oph_spidar_uart)
oph_module(oph_tool haptics/tool DEPS oph_proxy oph_engine)
oph_module(oph_session haptics/session DEPS oph_proxy oph_tool oph_coupling oph_devices oph_rt)
oph_module(oph_haptic_scene haptics/scene DEPS oph_coupling oph_tool oph_device_registry)
# the tick log: the ring-fed writer thread, the reader, the replay device (docs/recording.md)
find_package(nlohmann_json 3 REQUIRED)
oph_module(oph_record haptics/record DEPS oph_session oph_rt PRIVATE_DEPS nlohmann_json::nlohmann_json)
add_library(oph_haptics INTERFACE)  # what a program of the app layer links
target_link_libraries(oph_haptics INTERFACE oph_session oph_haptic_scene oph_device_registry oph_spidar oph_spidar_uart
  oph_record)

# app: libraries, then the two programs
oph_module(oph_report app/report)
oph_module(oph_experiment app/experiment DEPS oph_haptics)
oph_module(oph_study app/study DEPS oph_haptics oph_report)
oph_module(oph_hardcases app/hardcases DEPS oph_haptics)
oph_module(oph_bench_cases app/bench DEPS oph_haptics)  # the benchmark report's cases (op-haptics-cli bench)  # the hard-case catalogue (docs/hardcases.md)
oph_module(oph_trials app/trials DEPS oph_engine)  # study protocols and session plans (docs/trials.md)
# running a session: the simulated observer, the session's files, resume (docs/trials.md)
find_package(ZLIB REQUIRED)
oph_module(oph_trials_run app/trials/run DEPS oph_trials oph_haptics oph_report PRIVATE_DEPS nlohmann_json::nlohmann_json ZLIB::ZLIB)
# the commit a session's data was taken with (session.json's software_commit): read when
# CMake configures, and CMake configures again when HEAD or its branch moves
find_package(Git QUIET)
set(OPH_GIT_COMMIT "unknown")
if(GIT_FOUND AND EXISTS ${CMAKE_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=40
                  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE OPH_GIT_COMMIT
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE git_rc)
  if(NOT git_rc EQUAL 0 OR OPH_GIT_COMMIT STREQUAL "")
    set(OPH_GIT_COMMIT "unknown")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/.git/HEAD)
  file(READ ${CMAKE_SOURCE_DIR}/.git/HEAD git_head)
  if(git_head MATCHES "^ref: ([^\n]+)")
    string(STRIP "${CMAKE_MATCH_1}" git_ref)
    if(EXISTS ${CMAKE_SOURCE_DIR}/.git/${git_ref})
      set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/.git/${git_ref})
    endif()
  endif()
endif()
set_source_files_properties(${CMAKE_SOURCE_DIR}/app/trials/run/study_session.cpp PROPERTIES
                            COMPILE_DEFINITIONS "OPH_GIT_COMMIT=\"${OPH_GIT_COMMIT}\"")
# render/: the GL 3.3 core renderer, compiled once; its gl* calls are direct prototypes
# resolved by whichever GL library the executable links: libGL for the window
# (op-haptics), libOSMesa for snapshots (op-haptics-cli, oph_tests). Never both in one
# process: they export the same gl* symbols.
oph_module(oph_render render SOURCES ${CMAKE_SOURCE_DIR}/render/camera.cpp ${CMAKE_SOURCE_DIR}/render/renderer.cpp
  ${CMAKE_SOURCE_DIR}/render/shader.cpp ${CMAKE_SOURCE_DIR}/render/ground.cpp
  DEPS Eigen3::Eigen)
# app/core: scene load, the parameter-change path, stepping, the draw list (no GL, no ImGui)
oph_module(oph_app_core app/core DEPS oph_haptics oph_report oph_study oph_render)
# the app's study mode: a person's session through the live loop (docs/trials.md)
oph_module(oph_study_mode app/study_mode DEPS oph_app_core oph_trials_run)
# lessons: guided tours as data files (docs/lessons.md)
oph_module(oph_lessons app/lessons DEPS oph_app_core)

# Debian's libimgui.a holds an OpenGL 3 backend whose loader dlopens libGL; this object
# library compiles the shipped backend source with direct prototypes instead, and is linked
# (as objects, so it wins over the archive's member) into every executable.
set(OPH_IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends)
add_library(oph_imgui_gl3 OBJECT ${OPH_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp)
target_compile_definitions(oph_imgui_gl3 PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM)
target_compile_options(oph_imgui_gl3 PRIVATE -w -include ${CMAKE_SOURCE_DIR}/render/gl.hpp)
target_link_libraries(oph_imgui_gl3 PUBLIC PkgConfig::OPH_IMGUI)
target_include_directories(oph_imgui_gl3 SYSTEM PUBLIC /usr/include/imgui/backends)

oph_module(oph_shell app/shell SOURCES ${CMAKE_SOURCE_DIR}/app/shell/panel.cpp ${CMAKE_SOURCE_DIR}/app/shell/frame.cpp
  ${CMAKE_SOURCE_DIR}/app/shell/study_panel.cpp ${CMAKE_SOURCE_DIR}/app/shell/app_keys.cpp
  ${CMAKE_SOURCE_DIR}/app/shell/recent_scenes.cpp ${CMAKE_SOURCE_DIR}/app/shell/axis_plot.cpp
  ${CMAKE_SOURCE_DIR}/app/shell/plot_strip.cpp ${CMAKE_SOURCE_DIR}/app/shell/dropped_mesh.cpp
  DEPS oph_app_core oph_study_mode oph_lessons oph_render PkgConfig::OPH_IMGUI)
target_include_directories(oph_shell SYSTEM PUBLIC /usr/include/imgui /usr/include/imgui/backends)
add_library(oph_snapshot STATIC ${CMAKE_SOURCE_DIR}/render/offscreen.cpp ${CMAKE_SOURCE_DIR}/app/shell/snapshot_image.cpp)
target_link_libraries(oph_snapshot PUBLIC oph_shell PkgConfig::OPH_OSMESA)

# op-haptics-cli: everything without a window (links libOSMesa, never libGL)
# both programs parse their command line with CLI11; the commands' JSON is nlohmann-json's
find_package(CLI11 CONFIG REQUIRED)
oph_module(oph_cli app/cli HEADERS_ONLY)
file(GLOB OPH_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/cli/*.cpp)
add_executable(op-haptics-cli ${OPH_CLI_SOURCES})
target_link_libraries(op-haptics-cli PRIVATE oph_cli oph_haptics oph_report oph_experiment oph_study oph_hardcases oph_bench_cases oph_trials oph_trials_run
  oph_snapshot oph_imgui_gl3 CLI11::CLI11 nlohmann_json::nlohmann_json)

# op-haptics: the GLFW + Dear ImGui window (links libGL, never libOSMesa)
file(GLOB OPH_GUI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/gui/*.cpp)
add_executable(op-haptics ${OPH_GUI_SOURCES})
target_link_libraries(op-haptics PRIVATE oph_shell oph_imgui_gl3 glfw OpenGL::OpenGL OpenGL::GLX CLI11::CLI11 ${CMAKE_DL_LIBS})

# ---- asset tools (committed, so every asset can be regenerated) -------------
add_executable(oph-simplify-mesh ${CMAKE_SOURCE_DIR}/assets/tools/simplify_mesh.cpp)
target_link_libraries(oph-simplify-mesh PRIVATE oph_engine meshoptimizer::meshoptimizer)
add_executable(oph-make-box ${CMAKE_SOURCE_DIR}/assets/tools/make_box.cpp)
target_link_libraries(oph-make-box PRIVATE oph_engine)

# ---- fuzzing: the checks (always), the libFuzzer targets (OPH_FUZZ=ON) --------
add_subdirectory(fuzz)

# ---- tests -------------------------------------------------------------------
if(OPH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  # test support (the SPIDAR-G6 board emulator, shared fixtures): never in a shipped program
  file(GLOB OPH_TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/support/*.cpp)
  add_library(oph_test_support STATIC ${OPH_TEST_SUPPORT_SOURCES})
  target_include_directories(oph_test_support PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(oph_test_support PUBLIC oph_haptics)

  file(GLOB OPH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.cpp)
  # tests/rt_probe.cpp defines malloc, operator new, the pthread locks and the write family
  # (counted in the real-time tests): in oph_tests alone, never in an archive others link
  add_executable(oph_tests ${OPH_TEST_SOURCES} ${CMAKE_SOURCE_DIR}/tests/rt_probe.cpp)
  # the reference loops of these tests must not contract into FMAs either (as engine/blend.cpp, step.cpp)
  set_source_files_properties(${CMAKE_SOURCE_DIR}/tests/test_blend.cpp ${CMAKE_SOURCE_DIR}/tests/test_rotation_kernel.cpp
                              ${CMAKE_SOURCE_DIR}/tests/test_trig_series.cpp ${CMAKE_SOURCE_DIR}/tests/test_motion_kernel.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
  target_link_libraries(oph_tests PRIVATE oph_test_support oph_haptics oph_report oph_experiment oph_study oph_hardcases oph_trials oph_trials_run
    oph_snapshot oph_imgui_gl3 oph_fuzz_checks GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
  if(NOT OPH_SANITIZE)
    # export those definitions, so calls from the shared libraries (libstdc++, libc) reach
    # them too; under a sanitizer they are the sanitizer's and rt_probe.cpp defines none
    target_link_options(oph_tests PRIVATE -Wl,--dynamic-list=${CMAKE_SOURCE_DIR}/tests/rt_probe.dynlist)
    set_property(TARGET oph_tests APPEND PROPERTY LINK_DEPENDS ${CMAKE_SOURCE_DIR}/tests/rt_probe.dynlist)
  endif()
  target_compile_definitions(oph_tests PRIVATE
    OPH_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
    OPH_FUZZ_CORPUS_DIR="${CMAKE_SOURCE_DIR}/fuzz/corpus"
    OPH_ASSET_DIR="${CMAKE_SOURCE_DIR}/assets"
    OPH_CLI_PATH="$<TARGET_FILE:op-haptics-cli>"
    OPH_GUI_PATH="$<TARGET_FILE:op-haptics>"
    OPH_GOLDEN_DIR="${CMAKE_SOURCE_DIR}/tests/golden")
  add_dependencies(oph_tests op-haptics-cli op-haptics)
  include(GoogleTest)
  # Tests that are a wall-clock timing measurement (a reply budget, a deadline, a rate): a
  # sanitizer's 2-15x slowdown makes them fail without any bug, so they carry the label
  # "timing" and .ci/sanitize leaves them out (ctest -LE timing). Every other build runs them.
  set(OPH_TIMING_TESTS
    # replies 0.8 and 1.2 ms late against the 600 us budget of a 1 kHz loop, counted per tick
    SpidarUart.ASteadyLateReplyKeepsTheCountsUpdating
    # dents and forces after 300-500 ms windows of wall time: with the sanitizer's slowdown
    # on a loaded machine the 100 Hz physics thread falls behind and the soft model's dent
    # has not grown yet (seen under ASan: 5.0 mm where 9.8 mm is reached in real time)
    AppLoop.ThreadedLiveChangesReachTheRunningThreads
  )
  list(JOIN OPH_TIMING_TESTS ":" oph_timing_filter)
  gtest_discover_tests(oph_tests TEST_FILTER "-${oph_timing_filter}" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  gtest_discover_tests(oph_tests TEST_FILTER "${oph_timing_filter}" DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 300 LABELS timing)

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

  # install: the installed programs find the installed assets from anywhere
  add_test(NAME install.RunsFromAnotherDirectory
    COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DPREFIX=${CMAKE_BINARY_DIR}/install-check
      -P ${CMAKE_SOURCE_DIR}/tests/install_check.cmake)
  set_tests_properties(install.RunsFromAnotherDirectory PROPERTIES TIMEOUT 120)

  # layering: each probe is a source that includes one header through one module's include
  # path. The allowed ones must compile and the wrong-way ones must fail (WILL_FAIL).
  # tests/layering/probe.cpp includes OPH_PROBE_HEADER.
  function(oph_layering_probe name module header should_compile)
    add_library(oph_probe_${name} OBJECT EXCLUDE_FROM_ALL ${CMAKE_SOURCE_DIR}/tests/layering/probe.cpp)
    target_link_libraries(oph_probe_${name} PRIVATE ${module})
    target_compile_definitions(oph_probe_${name} PRIVATE OPH_PROBE_HEADER="${header}")
    add_test(NAME layering.${name}
      COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target oph_probe_${name})
    if(NOT should_compile)
      set_tests_properties(layering.${name} PROPERTIES WILL_FAIL TRUE)
    endif()
    set_tests_properties(layering.${name} PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
  endfunction()
  oph_layering_probe(engine_sees_engine oph_engine engine/step.hpp TRUE)
  oph_layering_probe(engine_sees_no_haptics oph_engine haptics/proxy/proxy.hpp FALSE)
  oph_layering_probe(proxy_sees_engine oph_proxy engine/model.hpp TRUE)
  oph_layering_probe(proxy_sees_no_session oph_proxy haptics/session/session.hpp FALSE)
  oph_layering_probe(coupling_sees_no_devices oph_coupling haptics/devices/device.hpp FALSE)
  oph_layering_probe(devices_see_no_spidar oph_devices haptics/devices/spidar/spidar_device.hpp FALSE)
  oph_layering_probe(spidar_sees_devices oph_spidar haptics/devices/device.hpp TRUE)
  oph_layering_probe(spidar_sees_no_uart oph_spidar haptics/devices/spidar/uart/spidar_uart.hpp FALSE)
  oph_layering_probe(session_sees_no_app oph_session app/core/app_core.hpp FALSE)
  oph_layering_probe(haptics_sees_no_test_support oph_haptics tests/support/spidar_board_emulator.hpp FALSE)
  oph_layering_probe(report_sees_no_engine oph_report engine/math.hpp FALSE)
  oph_layering_probe(render_sees_no_haptics oph_render haptics/session/session.hpp FALSE)
endif()

# ---- benchmarks --------------------------------------------------------------
if(OPH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  # one executable, so ratios between benchmarks are measured in one run
  file(GLOB OPH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/bench/*.cpp)
  add_executable(oph_bench_engine ${OPH_BENCH_SOURCES})
  target_include_directories(oph_bench_engine PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(oph_bench_engine PRIVATE oph_haptics oph_test_support benchmark::benchmark)
  target_compile_definitions(oph_bench_engine PRIVATE OPH_ASSET_DIR="${CMAKE_SOURCE_DIR}/assets")
  # this CPU's multiply + add peak per SIMD width (docs/benchmarks.md, "The limit")
  add_executable(oph_peak_flops ${CMAKE_SOURCE_DIR}/tests/bench/peak/peak_flops.cpp)
  target_compile_options(oph_peak_flops PRIVATE -ffp-contract=off)
endif()

# ---- install: both programs and the assets; installed programs find PREFIX/share/op-haptics/assets
install(TARGETS op-haptics-cli op-haptics RUNTIME DESTINATION bin)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/assets/ DESTINATION share/op-haptics/assets
  PATTERN "tools" EXCLUDE PATTERN "README.md" EXCLUDE)
