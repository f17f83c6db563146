# The device side: device interface, simulated device and operator, the 1 kHz loop.
add_library(ariadne_haptic
  src/device.cpp
  src/loop.cpp
  src/operator.cpp
)
target_include_directories(ariadne_haptic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ariadne_haptic PUBLIC ariadne_common PRIVATE yaml-cpp ariadne_warnings)

# The haptic client of the split system (no planner: it renders from the server's windows).
add_library(ariadne_client src/client.cpp src/client_view.cpp src/watchdog.cpp)
target_link_libraries(ariadne_client PUBLIC ariadne_haptic ariadne_proto nlohmann_json::nlohmann_json
                                     PRIVATE ariadne_view spdlog::spdlog OpenSSL::Crypto Threads::Threads ariadne_warnings)
add_executable(ariadne-client tools/ariadne_client.cpp)
target_link_libraries(ariadne-client PRIVATE ariadne_client CLI11::CLI11 spdlog::spdlog ariadne_warnings)
