# The Table 1 experiment: simulated operator and device under each guidance method.
add_library(ariadne_experiment src/experiment.cpp src/report.cpp)
add_library(ariadne::experiment ALIAS ariadne_experiment)
target_include_directories(ariadne_experiment PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ariadne_experiment PUBLIC ariadne::planner ariadne::haptic PRIVATE $<BUILD_INTERFACE:ariadne_warnings>)

add_executable(ariadne-experiment tools/ariadne_experiment.cpp)
target_link_libraries(ariadne-experiment PRIVATE ariadne::experiment ariadne::kautham CLI11::CLI11 spdlog::spdlog $<BUILD_INTERFACE:ariadne_warnings>)

add_executable(ariadne-loopbench tools/ariadne_loopbench.cpp)
target_compile_definitions(ariadne-loopbench PRIVATE ARIADNE_SCENE_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")
target_link_libraries(ariadne-loopbench PRIVATE ariadne::experiment CLI11::CLI11 spdlog::spdlog $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_experiment experiment)
ariadne_install_tool(ariadne-experiment)
