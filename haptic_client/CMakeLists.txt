# The device side: device interface, simulated device and operator, the 1 kHz loop.
add_library(ariadne_haptic
  src/device.cpp
  src/loop.cpp
  src/operator.cpp
)
target_include_directories(ariadne_haptic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ariadne_haptic PUBLIC ariadne_common PRIVATE ariadne_warnings)
