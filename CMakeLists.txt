cmake_minimum_required(VERSION 3.22)
project(vigil VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
# The default build: optimised, with line tables only (-g1): backtraces,
# profilers and gdb's file:line all work, and a clean build on a 2-core
# machine takes much less time than with full debug info of Eigen-heavy
# code. -DVIGIL_DEBUG_INFO=-g (or CMAKE_BUILD_TYPE=Debug) for variables in
# the debugger.
set(VIGIL_DEBUG_INFO "-g1" CACHE STRING "debug info of the RelWithDebInfo build: -g1 line tables, -g full")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 ${VIGIL_DEBUG_INFO} -DNDEBUG")

# Every dependency comes from Debian 12; scripts/deps.sh names the packages.
find_package(Protobuf REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
# civetweb (the live view's HTTP/WebSocket server) by hand: Debian's CMake
# config also names the civetweb program, which libcivetweb-dev does not ship.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
add_library(vigil_civetweb INTERFACE)
target_include_directories(vigil_civetweb SYSTEM INTERFACE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(vigil_civetweb INTERFACE ${CIVETWEB_LIBRARY})

# OpenCV from Debian's per-module packages (libopencv-core-dev etc.). Those
# ship no CMake config (only the libopencv-dev meta package does, and it drags
# in VTK and MPI), so the few modules vigil uses are found by hand.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(vigil_opencv INTERFACE)
target_include_directories(vigil_opencv SYSTEM INTERFACE ${OPENCV_INCLUDE_DIR})
foreach(module core imgproc imgcodecs videoio calib3d)
  find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  target_link_libraries(vigil_opencv INTERFACE ${OPENCV_${module}_LIBRARY})
endforeach()

add_compile_options(-Wall -Wextra -Wpedantic)

# --- wire formats ----------------------------------------------------------
file(GLOB VIGIL_PROTOS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/proto/*.proto)
# protoc runs with proto/ as its only import root, so generated code names
# the files as they import each other ("ssl_vision_detection.proto").
set(PROTO_OUT ${CMAKE_BINARY_DIR}/proto)
file(MAKE_DIRECTORY ${PROTO_OUT})
set(PROTO_SRCS)
foreach(proto ${VIGIL_PROTOS})
  get_filename_component(name ${proto} NAME_WE)
  add_custom_command(
    OUTPUT ${PROTO_OUT}/${name}.pb.cc ${PROTO_OUT}/${name}.pb.h
    COMMAND protobuf::protoc --proto_path=${CMAKE_SOURCE_DIR}/proto --cpp_out=${PROTO_OUT} ${proto}
    DEPENDS ${proto} ${VIGIL_PROTOS}
    COMMENT "protoc ${name}.proto")
  list(APPEND PROTO_SRCS ${PROTO_OUT}/${name}.pb.cc)
endforeach()
add_library(vigil_proto STATIC ${PROTO_SRCS})
target_include_directories(vigil_proto PUBLIC ${CMAKE_BINARY_DIR}/proto)
target_link_libraries(vigil_proto PUBLIC protobuf::libprotobuf)
target_compile_options(vigil_proto PRIVATE -w)

# Collects the sources of some folders under src/vigil, leaving out tests,
# benchmarks and mains. Folders are the architecture (docs/architecture.md).
function(vigil_sources out)
  set(files)
  foreach(dir ${ARGN})
    file(GLOB_RECURSE found CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vigil/${dir}/*.cc)
    list(FILTER found EXCLUDE REGEX "(_test|_benchmark|_fuzz|main)\\.cc$")
    list(APPEND files ${found})
  endforeach()
  set(${out} ${files} PARENT_SCOPE)
endfunction()

# The tests of some folders.
function(vigil_tests out)
  set(files)
  foreach(dir ${ARGN})
    file(GLOB_RECURSE found CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vigil/${dir}/*_test.cc)
    list(APPEND files ${found})
  endforeach()
  set(${out} ${files} PARENT_SCOPE)
endfunction()

# One library per part; linking shows the same boundaries as the folders:
# neither front end links the other, the SSL part links no OpenCV, and each
# front end's estimation core links no protobuf, OpenCV or I/O library.

# --- core: what both front ends use (time, units, CSV, Kalman algebra) -----
vigil_sources(CORE_SRC core)
add_library(vigil_core STATIC ${CORE_SRC})
target_include_directories(vigil_core PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(vigil_core PUBLIC Eigen3::Eigen fmt::fmt)

# --- the SSL vision filter --------------------------------------------------
# Its estimation core: no I/O, no protobuf, no clock.
vigil_sources(SSL_CORE_SRC ssl/measurements ssl/association ssl/filters ssl/world)
add_library(vigil_ssl_core STATIC ${SSL_CORE_SRC})
target_link_libraries(vigil_ssl_core PUBLIC vigil_core)
# Its edges: log and socket, decoding, sinks, simulator, evaluation.
vigil_sources(SSL_SRC ssl/sources ssl/pipeline ssl/sinks ssl/view ssl/sim ssl/eval)
# The live view's page, compiled in.
set(VIEW_PAGE ${CMAKE_SOURCE_DIR}/src/vigil/ssl/view/page/index.html)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${VIEW_PAGE})
file(READ ${VIEW_PAGE} VIGIL_VIEW_PAGE)
configure_file(${CMAKE_SOURCE_DIR}/src/vigil/ssl/view/view_page.cc.in ${CMAKE_BINARY_DIR}/view_page.cc @ONLY)
list(APPEND SSL_SRC ${CMAKE_BINARY_DIR}/view_page.cc)
add_library(vigil_ssl STATIC ${SSL_SRC})
target_link_libraries(vigil_ssl PUBLIC vigil_ssl_core vigil_proto ZLIB::ZLIB
                      yaml-cpp nlohmann_json::nlohmann_json Threads::Threads spdlog::spdlog vigil_civetweb)

# --- the juggling sensor ----------------------------------------------------
# Its estimation core: cameras, attention, observer, tracker; no I/O.
vigil_sources(STEREO_CORE_SRC stereo/measurements stereo/cameras stereo/attention stereo/filters stereo/world)
add_library(vigil_stereo_core STATIC ${STEREO_CORE_SRC})
target_link_libraries(vigil_stereo_core PUBLIC vigil_core)
# Its edges: rigs, images and live cameras, sinks, renderer, evaluation.
vigil_sources(STEREO_SRC stereo/sources stereo/pipeline stereo/sinks stereo/sim stereo/eval)
add_library(vigil_stereo STATIC ${STEREO_SRC})
target_link_libraries(vigil_stereo PUBLIC vigil_stereo_core vigil_opencv yaml-cpp Threads::Threads)

# --- the command-line tools -------------------------------------------------
# `vigil` runs the SSL commands and hands the juggling sensor's to
# `vigil-stereo` beside it (as git does), so that an SSL command never loads
# OpenCV or GStreamer.
add_library(vigil_cli STATIC ${CMAKE_SOURCE_DIR}/src/vigil/cli/command_registry.cc
            ${CMAKE_SOURCE_DIR}/src/vigil/cli/child_process.cc)
target_link_libraries(vigil_cli PUBLIC vigil_core CLI11::CLI11 fmt::fmt Threads::Threads)
vigil_sources(CLI_SSL_SRC cli/ssl)
add_executable(vigil ${CMAKE_SOURCE_DIR}/src/vigil/cli/main.cc ${CLI_SSL_SRC})
target_link_libraries(vigil PRIVATE vigil_cli vigil_ssl)
vigil_sources(CLI_STEREO_SRC cli/stereo)
add_executable(vigil-stereo ${CMAKE_SOURCE_DIR}/src/vigil/cli/stereo/main.cc ${CLI_STEREO_SRC})
target_link_libraries(vigil-stereo PRIVATE vigil_cli vigil_stereo)

# --- examples: a team's AI reading tracked frames (docs/match-day.md) --------
add_executable(vigil-tracked-client ${CMAKE_SOURCE_DIR}/examples/clients/tracked_client.cc)
target_link_libraries(vigil-tracked-client PRIVATE vigil_proto)

# --- tests: every foo_test.cc beside its foo.cc, one binary per part --------
enable_testing()
include(GoogleTest)
option(VIGIL_UNITY_TESTS "compile the tests a batch of files at a time (faster clean builds)" ON)
function(vigil_test_binary name)
  vigil_tests(src ${ARGN})
  add_executable(${name} ${src})
  # The tests are independent leaves: compiled a few files per unit, each
  # header of gtest and Eigen is parsed and each template instantiated once
  # per batch, not once per file.
  set_target_properties(${name} PROPERTIES UNITY_BUILD ${VIGIL_UNITY_TESTS} UNITY_BUILD_BATCH_SIZE 8)
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <Eigen/Dense>)
  target_compile_definitions(${name} PRIVATE
    VIGIL_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
    VIGIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    VIGIL_BINARY="$<TARGET_FILE:vigil>")
  add_dependencies(${name} vigil vigil-stereo)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()
vigil_test_binary(vigil_core_tests core)
target_link_libraries(vigil_core_tests PRIVATE vigil_core)
vigil_test_binary(vigil_ssl_tests ssl cli/ssl)
target_link_libraries(vigil_ssl_tests PRIVATE vigil_ssl)
# The client examples, against vigil serve.
target_sources(vigil_ssl_tests PRIVATE ${CMAKE_SOURCE_DIR}/examples/clients/clients_test.cc)
target_compile_definitions(vigil_ssl_tests PRIVATE VIGIL_TRACKED_CLIENT="$<TARGET_FILE:vigil-tracked-client>")
add_dependencies(vigil_ssl_tests vigil-tracked-client)
vigil_test_binary(vigil_stereo_tests stereo cli/stereo)
target_link_libraries(vigil_stereo_tests PRIVATE vigil_stereo)

# --- benchmarks (run explicitly: scripts/bench) ------------------------------
file(GLOB_RECURSE BENCH_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vigil/*_benchmark.cc)
if(BENCH_SRC)
  add_executable(vigil_bench ${BENCH_SRC})
  target_link_libraries(vigil_bench PRIVATE vigil_ssl vigil_stereo benchmark::benchmark benchmark::benchmark_main)
endif()

# --- fuzz targets (clang's libFuzzer; built by scripts/fuzz) ----------------
# Each foo_fuzz.cc beside the parser it feeds becomes one fuzzer. The build
# folder is configured with clang and -fsanitize=fuzzer-no-link,address,
# undefined (scripts/fuzz does it), so the libraries are instrumented too.
option(VIGIL_FUZZ "build the libFuzzer targets (needs clang)" OFF)
if(VIGIL_FUZZ)
  file(GLOB_RECURSE FUZZ_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vigil/*_fuzz.cc)
  foreach(src ${FUZZ_SRC})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE vigil_ssl vigil_stereo)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
