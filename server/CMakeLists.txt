# The planning server of the split system: the plan pool on its worker thread, the sessions on
# the network thread, the overview page (docs/protocol.md).
add_library(ariadne_server
  src/config.cpp
  src/lookahead.cpp
  src/overview.cpp
  src/plan_pool.cpp
  src/server.cpp
  src/session_windows.cpp
  src/sessions.cpp
)
add_library(ariadne::server ALIAS ariadne_server)
target_include_directories(ariadne_server PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ariadne_server PUBLIC ariadne::planner ariadne::wire ariadne::netsim
                                     PRIVATE ariadne::view nlohmann_json::nlohmann_json spdlog::spdlog
                                             Threads::Threads $<BUILD_INTERFACE:ariadne_warnings>)
add_executable(ariadne-server tools/ariadne_server.cpp)
target_link_libraries(ariadne-server PRIVATE ariadne::server ariadne::kautham CLI11::CLI11 spdlog::spdlog $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_server server)
ariadne_install_tool(ariadne-server)
