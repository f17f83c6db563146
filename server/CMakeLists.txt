add_library(ariadne_planner
  src/planner/decomposition.cpp
  src/planner/harmonic.cpp
  src/planner/model.cpp
  src/planner/planner.cpp
  src/planner/report.cpp
  src/planner/roadmap.cpp
  src/planner/sdk.cpp
)
target_include_directories(ariadne_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/planner)
target_include_directories(ariadne_planner SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(ariadne_planner PUBLIC ariadne_common nlohmann_json::nlohmann_json
                                      PRIVATE ${OMPL_LIBRARIES} ariadne_warnings)

add_executable(ariadne-plan tools/ariadne_plan.cpp)
target_link_libraries(ariadne-plan PRIVATE ariadne_planner CLI11::CLI11 ariadne_warnings)
