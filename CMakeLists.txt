cmake_minimum_required(VERSION 3.25)
project(ariadne VERSION 0.1.0 LANGUAGES C CXX)  # C: the code idlc generates for DDS
# The version every tool prints with --version (ariadne/common/tool.h).
add_compile_definitions(ARIADNE_VERSION="${PROJECT_VERSION}")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# RelWithDebInfo with line tables only (-g1): what a failing test's or a crash's stack needs
# (function, file:line), and a quarter less compile time than -g. For variables in a debugger:
# -DARIADNE_FULL_DEBUG_INFO=ON, or a Debug build. Flags given on the command line are kept.
option(ARIADNE_FULL_DEBUG_INFO "RelWithDebInfo with -g (full debug info) instead of -g1" OFF)
foreach(lang C CXX)
  if(NOT ARIADNE_FULL_DEBUG_INFO AND CMAKE_${lang}_FLAGS_RELWITHDEBINFO STREQUAL "-O2 -g -DNDEBUG")
    set(CMAKE_${lang}_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG")
  endif()
endforeach()

set(ARIADNE_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined or thread")
if(ARIADNE_SANITIZE)
  add_compile_options(-fsanitize=${ARIADNE_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${ARIADNE_SANITIZE})
endif()

# libFuzzer targets (tests/fuzz, scripts/fuzz.sh): clang only, in their own build directory.
# Everything is built with coverage, ASan and UBSan (UB aborts); the fuzz targets add libFuzzer's main.
option(ARIADNE_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; scripts/fuzz.sh sets it)" OFF)
if(ARIADNE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ARIADNE_FUZZ needs clang: CC=clang-14 CXX=clang++-14 cmake -DARIADNE_FUZZ=ON ...")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fcl REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(ompl REQUIRED)  # gives OMPL_INCLUDE_DIRS / OMPL_LIBRARIES, no target
find_package(Protobuf REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)  # Asio and Beast are header-only

add_library(ariadne_warnings INTERFACE)
target_compile_options(ariadne_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)

# One module a folder: folder = target ariadne::<name> = include/ariadne/<name>/ = namespace
# (docs/design.md draws what each owns and may use). In the order they may use each other.
add_subdirectory(common)
add_subdirectory(guidance)
add_subdirectory(planner)
add_subdirectory(wire)
add_subdirectory(netsim)
add_subdirectory(view)
add_subdirectory(haptic)
add_subdirectory(client)
add_subdirectory(server)
add_subdirectory(experiment)
add_subdirectory(linktest)

enable_testing()
add_subdirectory(tests)
if(ARIADNE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
# The benchmarks (bench/): scripts/sanitize.sh leaves them out, as no test runs them.
option(ARIADNE_BENCH "Build the benchmarks in bench/" ON)
if(ARIADNE_BENCH)
  add_subdirectory(bench)
endif()

# Style (scripts/check_style.sh; .clang-format, .clang-tidy): `ninja format` applies clang-format,
# `ninja format-check` reports drift, `ninja tidy-check` runs clang-tidy on this build's compile_commands.json.
add_custom_target(format COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_style.sh fix
                  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} USES_TERMINAL)
add_custom_target(format-check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_style.sh format
                  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} USES_TERMINAL)
add_custom_target(tidy-check COMMAND ${CMAKE_COMMAND} -E env BUILD_DIR=${CMAKE_BINARY_DIR}
                  bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_style.sh tidy
                  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} USES_TERMINAL)
