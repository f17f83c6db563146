# A bad network in user space: loss, delay, jitter, reordering, duplication, corruption and
# outages in front of any transport, for tests and drills (docs/operations.md). Not part of the
# protocol: wire never links it; the tools put it in front when asked.
add_library(ariadne_netsim src/impair.cpp)
add_library(ariadne::netsim ALIAS ariadne_netsim)
target_include_directories(ariadne_netsim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ariadne_netsim PUBLIC ariadne::wire PRIVATE $<BUILD_INTERFACE:CLI11::CLI11> spdlog::spdlog $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_netsim netsim)
