# The device side: device interface, simulated device and operator, the simulated hand, the
# 1 kHz deadline loop and the triple buffer that feeds it (docs/experiment.md).
add_library(ariadne_haptic
  src/device.cpp
  src/sim_device.cpp
  src/plugin_device.cpp
  src/fault_device.cpp
  src/contact.cpp
  src/hand.cpp
  src/loop.cpp
  src/operator.cpp
  src/operator_view.cpp
  src/turning.cpp
)
add_library(ariadne::haptic ALIAS ariadne_haptic)
target_include_directories(ariadne_haptic PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ariadne_haptic PUBLIC ariadne::common ariadne::guidance PRIVATE $<BUILD_INTERFACE:ariadne_warnings> ${CMAKE_DL_LIBS})

# The simulated device as a device plug-in (device_plugin.h's C ABI): what `--device sim` loads,
# from lib/ariadne/devices beside bin/ in the build tree as in an install. It holds the simulated
# device's own code only (header use of the common and guidance types, no link to them).
add_library(ariadne_device_sim MODULE plugins/sim_plugin.cpp src/sim_device.cpp)
target_include_directories(ariadne_device_sim PRIVATE include
  $<TARGET_PROPERTY:ariadne_guidance,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:ariadne_common,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(ariadne_device_sim PRIVATE Eigen3::Eigen $<BUILD_INTERFACE:ariadne_warnings>)
set_target_properties(ariadne_device_sim PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/ariadne/devices
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Whatever opens a device by name needs it built.
add_dependencies(ariadne_haptic ariadne_device_sim)

# What a plug-in built outside this tree compiles against (docs/devices.md): the C header alone.
install(FILES include/ariadne/haptic/device_plugin.h DESTINATION include/ariadne/haptic COMPONENT device-sdk)
install(TARGETS ariadne_device_sim LIBRARY DESTINATION lib/ariadne/devices COMPONENT runtime)

# Opens a device, prints its capabilities and 1 kHz timing, and (with consent) a gentle force test.
add_executable(ariadne-devicecheck tools/ariadne_devicecheck.cpp)
target_link_libraries(ariadne-devicecheck PRIVATE ariadne::haptic CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json
  $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_haptic haptic)
ariadne_install_tool(ariadne-devicecheck)
