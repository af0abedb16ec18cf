cmake_minimum_required(VERSION 3.22)
project(vigil VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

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
# benchmarks and the CLI. Folders are the architecture (docs/architecture.md).
function(vigil_sources out)
  set(files)
  foreach(dir ${ARGN})
    file(GLOB_RECURSE found CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vigil/${dir}/*.cc)
    list(FILTER found EXCLUDE REGEX "_(test|benchmark)\\.cc$")
    list(APPEND files ${found})
  endforeach()
  set(${out} ${files} PARENT_SCOPE)
endfunction()

# --- estimation core: no I/O, no protobuf, no clock -------------------------
vigil_sources(CORE_SRC common measurements cameras attention association filters world)
add_library(vigil_core STATIC ${CORE_SRC})
target_include_directories(vigil_core PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(vigil_core PUBLIC Eigen3::Eigen fmt::fmt)

# --- the edges: sources, sinks, simulation and evaluation -------------------
vigil_sources(IO_SRC sources sinks sim eval pipeline)
add_library(vigil_io STATIC ${IO_SRC})
target_link_libraries(vigil_io PUBLIC vigil_core vigil_proto ZLIB::ZLIB
                      yaml-cpp nlohmann_json::nlohmann_json Threads::Threads spdlog::spdlog
                      vigil_opencv)

# --- the command-line tool --------------------------------------------------
file(GLOB CLI_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vigil/cli/*.cc)
list(FILTER CLI_SRC EXCLUDE REGEX "_(test|benchmark)\\.cc$")
add_executable(vigil ${CLI_SRC})
target_link_libraries(vigil PRIVATE vigil_io CLI11::CLI11)

# --- tests: every foo_test.cc beside its foo.cc -----------------------------
enable_testing()
include(GoogleTest)
file(GLOB_RECURSE TEST_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vigil/*_test.cc)
add_executable(vigil_tests ${TEST_SRC})
target_link_libraries(vigil_tests PRIVATE vigil_io GTest::gtest GTest::gtest_main)
target_compile_definitions(vigil_tests PRIVATE
  VIGIL_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
  VIGIL_BINARY="$<TARGET_FILE:vigil>")
add_dependencies(vigil_tests vigil)
gtest_discover_tests(vigil_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# --- benchmarks (run explicitly: scripts/bench) ------------------------------
file(GLOB_RECURSE BENCH_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vigil/*_benchmark.cc)
if(BENCH_SRC)
  add_executable(vigil_bench ${BENCH_SRC})
  target_link_libraries(vigil_bench PRIVATE vigil_io benchmark::benchmark benchmark::benchmark_main)
endif()
