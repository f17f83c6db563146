# The link load test: N real sessions against a running server (docs/operations.md).
add_library(ariadne_linktest src/linktest.cpp src/proc_stat.cpp src/sender.cpp)
add_library(ariadne::linktest ALIAS ariadne_linktest)
target_include_directories(ariadne_linktest PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ariadne_linktest PUBLIC ariadne::wire ariadne::netsim nlohmann_json::nlohmann_json
                                       PRIVATE $<BUILD_INTERFACE:ariadne_warnings>)

add_executable(ariadne-linktest tools/ariadne_linktest.cpp)
target_link_libraries(ariadne-linktest PRIVATE ariadne::linktest CLI11::CLI11 spdlog::spdlog $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_linktest linktest)
ariadne_install_tool(ariadne-linktest)
