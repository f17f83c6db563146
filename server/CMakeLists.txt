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

# The planning server of the split system.
add_library(ariadne_server src/serve/server.cpp)
target_include_directories(ariadne_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ariadne_server PUBLIC ariadne_planner ariadne_proto
                                     PRIVATE ariadne_view nlohmann_json::nlohmann_json spdlog::spdlog yaml-cpp OpenSSL::Crypto
                                             Threads::Threads ariadne_warnings)
add_executable(ariadne-server tools/ariadne_server.cpp)
target_link_libraries(ariadne-server PRIVATE ariadne_server CLI11::CLI11 spdlog::spdlog ariadne_warnings)
