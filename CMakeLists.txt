cmake_minimum_required(VERSION 3.25)
project(ariadne VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

set(ARIADNE_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined or thread")
if(ARIADNE_SANITIZE)
  add_compile_options(-fsanitize=${ARIADNE_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${ARIADNE_SANITIZE})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fcl REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(ompl REQUIRED)  # gives OMPL_INCLUDE_DIRS / OMPL_LIBRARIES, no target

add_library(ariadne_warnings INTERFACE)
target_compile_options(ariadne_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)

add_subdirectory(common)
add_subdirectory(server)
add_subdirectory(haptic_client)
add_subdirectory(experiment)

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
