# The haptic client of the split system (no planner: it renders from the server's windows): the
# link on the network thread, the loop body on the real-time thread, the world thread that
# re-plans the simulated person, the report (docs/protocol.md).
add_library(ariadne_client
  src/client.cpp
  src/client_link.cpp
  src/client_view.cpp
  src/force_stage.cpp
  src/replay.cpp
  src/session_header.cpp
  src/session_recorder.cpp
  src/trace_writer.cpp
  src/guidance_loop.cpp
  src/pose_coder.cpp
  src/report.cpp
  src/watchdog.cpp
  src/window_guidance.cpp
  src/world_thread.cpp
)
add_library(ariadne::client ALIAS ariadne_client)
target_include_directories(ariadne_client PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ariadne_client PUBLIC ariadne::haptic ariadne::wire ariadne::netsim ariadne::kautham nlohmann_json::nlohmann_json
                                     PRIVATE ariadne::view spdlog::spdlog Threads::Threads $<BUILD_INTERFACE:ariadne_warnings>)
add_executable(ariadne-client tools/ariadne_client.cpp)
target_link_libraries(ariadne-client PRIVATE ariadne::client CLI11::CLI11 spdlog::spdlog $<BUILD_INTERFACE:ariadne_warnings>)
add_executable(ariadne-replay tools/ariadne_replay.cpp)
target_link_libraries(ariadne-replay PRIVATE ariadne::client CLI11::CLI11 spdlog::spdlog $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_client client)
ariadne_install_tool(ariadne-client)
ariadne_install_tool(ariadne-replay)
