# The device side: device interface, simulated device and operator, the simulated hand, the
# 1 kHz deadline loop and the triple buffer that feeds it (docs/experiment.md).
add_library(ariadne_haptic
  src/device.cpp
  src/fault_device.cpp
  src/contact.cpp
  src/hand.cpp
  src/loop.cpp
  src/operator.cpp
  src/operator_view.cpp
)
add_library(ariadne::haptic ALIAS ariadne_haptic)
target_include_directories(ariadne_haptic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ariadne_haptic PUBLIC ariadne::common ariadne::guidance PRIVATE ariadne_warnings)

# Opens a device, prints its capabilities and 1 kHz timing, and (with consent) a gentle force test.
add_executable(ariadne-devicecheck tools/ariadne_devicecheck.cpp)
target_link_libraries(ariadne-devicecheck PRIVATE ariadne::haptic CLI11::CLI11 nlohmann_json::nlohmann_json ariadne_warnings)
