# The Kautham planner: deterministic sampling, 2^d cell decomposition with transparency, the
# harmonic function, the solution channel; OMPL's PRM for method 1's path (docs/planner.md).
add_library(ariadne_planner
  src/decomposition.cpp
  src/cell_graph.cpp
  src/harmonic.cpp
  src/model.cpp
  src/planner.cpp
  src/replan.cpp
  src/report.cpp
  src/roadmap.cpp
  src/sdk.cpp
)
add_library(ariadne::planner ALIAS ariadne_planner)
target_include_directories(ariadne_planner PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(ariadne_planner SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(ariadne_planner PUBLIC ariadne::common ariadne::guidance nlohmann_json::nlohmann_json
                                      PRIVATE ${OMPL_LIBRARIES} $<BUILD_INTERFACE:ariadne_warnings>)

add_executable(ariadne-plan tools/ariadne_plan.cpp)
target_link_libraries(ariadne-plan PRIVATE ariadne::planner ariadne::kautham CLI11::CLI11 spdlog::spdlog $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_planner planner)
ariadne_install_tool(ariadne-plan)
