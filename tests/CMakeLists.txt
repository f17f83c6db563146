include(GoogleTest)

set(ARIADNE_TEST_DEFS
  ARIADNE_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  ARIADNE_SCENE_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")

function(ariadne_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ariadne::planner GTest::gtest_main ariadne_warnings)
  target_compile_definitions(${name} PRIVATE ${ARIADNE_TEST_DEFS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

ariadne_test(test_sdk test_sdk.cpp)
ariadne_test(test_scene test_scene.cpp)
ariadne_test(test_collision test_collision.cpp)
ariadne_test(test_decomposition test_decomposition.cpp)
ariadne_test(test_harmonic test_harmonic.cpp)
ariadne_test(test_planner test_planner.cpp)
ariadne_test(test_refine test_refine.cpp)
ariadne_test(test_se2 test_se2.cpp)
ariadne_test(test_se3 test_se3.cpp)
ariadne_test(test_plan_cli test_plan_cli.cpp)
ariadne_test(test_guidance test_guidance.cpp)
ariadne_test(test_guidance_rt test_guidance_rt.cpp)
ariadne_test(test_contact test_contact.cpp)
ariadne_test(test_kautham test_kautham.cpp)
target_link_libraries(test_kautham PRIVATE ariadne::kautham)
target_compile_definitions(test_kautham PRIVATE ARIADNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_kautham ariadne-plan)
target_link_libraries(test_contact PRIVATE ariadne::haptic)
add_dependencies(test_plan_cli ariadne-plan ariadne-server ariadne-experiment)

function(ariadne_haptic_test name)
  ariadne_test(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ariadne::experiment)
endfunction()
ariadne_haptic_test(test_haptic test_haptic.cpp)
ariadne_haptic_test(test_experiment test_experiment.cpp)
ariadne_haptic_test(test_haptic_rt test_haptic_rt.cpp)
ariadne_haptic_test(test_se2_guidance test_se2_guidance.cpp)
add_dependencies(test_experiment ariadne-experiment)
target_compile_definitions(test_experiment PRIVATE ARIADNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

ariadne_test(test_wire test_wire.cpp)
target_link_libraries(test_wire PRIVATE ariadne::wire OpenSSL::Crypto)
ariadne_test(test_handshake test_handshake.cpp)
target_link_libraries(test_handshake PRIVATE ariadne::wire)
ariadne_test(test_impair test_impair.cpp)
target_link_libraries(test_impair PRIVATE ariadne::netsim CLI11::CLI11)

# The split system: real server and client processes on loopback (about a minute).
add_executable(test_split test_split.cpp)
target_link_libraries(test_split PRIVATE ariadne::wire ariadne::planner GTest::gtest_main nlohmann_json::nlohmann_json ariadne_warnings)
target_compile_definitions(test_split PRIVATE ${ARIADNE_TEST_DEFS} ARIADNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
gtest_discover_tests(test_split DISCOVERY_TIMEOUT 60 PROPERTIES LABELS system TIMEOUT 120)
add_dependencies(test_split ariadne-server ariadne-client)

add_executable(test_security test_security.cpp)
target_link_libraries(test_security PRIVATE ariadne::wire GTest::gtest_main nlohmann_json::nlohmann_json ariadne_warnings)
target_compile_definitions(test_security PRIVATE ${ARIADNE_TEST_DEFS} ARIADNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
gtest_discover_tests(test_security DISCOVERY_TIMEOUT 60 PROPERTIES LABELS system TIMEOUT 120)
add_dependencies(test_security ariadne-server ariadne-client)

# Every guided method without a collision through the split system, on the maze and narrow2d
# (about 30 s of real time per scene and transport). Label "guided": the plain suite runs it;
# the sanitizer runs leave it out (the same client and server paths run in the system tests).
add_executable(test_guided test_guided.cpp)
target_link_libraries(test_guided PRIVATE ariadne::wire GTest::gtest_main nlohmann_json::nlohmann_json ariadne_warnings)
target_compile_definitions(test_guided PRIVATE ${ARIADNE_TEST_DEFS} ARIADNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
gtest_discover_tests(test_guided DISCOVERY_TIMEOUT 60 PROPERTIES LABELS guided TIMEOUT 200)
add_dependencies(test_guided ariadne-server ariadne-client)

# Guidance over long and lossy links (label wan, its own CI step; about 4 minutes): one run after
# the other, so that the table's figures are the link's, not the machine's load.
add_executable(test_wan test_wan.cpp)
target_link_libraries(test_wan PRIVATE ariadne::wire GTest::gtest_main nlohmann_json::nlohmann_json ariadne_warnings)
target_compile_definitions(test_wan PRIVATE ${ARIADNE_TEST_DEFS} ARIADNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
gtest_discover_tests(test_wan DISCOVERY_TIMEOUT 60 PROPERTIES LABELS wan TIMEOUT 150 RUN_SERIAL TRUE)
add_dependencies(test_wan ariadne-server ariadne-client)

ariadne_test(test_client_parts test_client_parts.cpp)
target_link_libraries(test_client_parts PRIVATE ariadne::client)
target_include_directories(test_client_parts PRIVATE ${PROJECT_SOURCE_DIR}/client/src)
ariadne_test(test_guidance_loop test_guidance_loop.cpp)
target_link_libraries(test_guidance_loop PRIVATE ariadne::client ariadne::view)
target_include_directories(test_guidance_loop PRIVATE ${PROJECT_SOURCE_DIR}/client/src)
ariadne_test(test_server_parts test_server_parts.cpp)
target_link_libraries(test_server_parts PRIVATE ariadne::server)
target_include_directories(test_server_parts PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
ariadne_test(test_pose_coder test_pose_coder.cpp)
target_link_libraries(test_pose_coder PRIVATE ariadne::client)

# The link load test and the fault tests: real processes on loopback, impaired in user space.
foreach(t test_linktest test_faults test_device_faults test_tools test_record)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE ariadne::wire GTest::gtest_main nlohmann_json::nlohmann_json ariadne_warnings)
  target_compile_definitions(${t} PRIVATE ${ARIADNE_TEST_DEFS} ARIADNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
  add_dependencies(${t} ariadne-server ariadne-client ariadne-linktest)
endforeach()
add_dependencies(test_device_faults ariadne-devicecheck)
# The capacity plot's test reads bench_udp_floor's report; a build without the benchmarks (the
# sanitizer builds) leaves that one test out.
if(ARIADNE_BENCH)
  add_dependencies(test_linktest bench_udp_floor)
  gtest_discover_tests(test_linktest DISCOVERY_TIMEOUT 60 PROPERTIES LABELS system TIMEOUT 120)
else()
  gtest_discover_tests(test_linktest DISCOVERY_TIMEOUT 60 TEST_FILTER "-*PlotsDrawTheRoundTrips*"
                       PROPERTIES LABELS system TIMEOUT 120)
endif()
add_dependencies(test_tools ariadne-plan ariadne-experiment ariadne-loopbench ariadne-devicecheck ariadne-replay)
add_dependencies(test_record ariadne-replay)
gtest_discover_tests(test_record DISCOVERY_TIMEOUT 60 PROPERTIES LABELS system TIMEOUT 120)
gtest_discover_tests(test_tools DISCOVERY_TIMEOUT 60 PROPERTIES LABELS system TIMEOUT 120)
# The floods of forged datagrams run alone: two at once (UDP's and DDS's are neighbours) saturate
# both cores, and the legitimate session they assert on sees silences of 0.14 s from CPU alone.
gtest_discover_tests(test_device_faults DISCOVERY_TIMEOUT 60 PROPERTIES LABELS faults TIMEOUT 150)
gtest_discover_tests(test_faults DISCOVERY_TIMEOUT 60 TEST_FILTER "-*Flood*" PROPERTIES LABELS faults TIMEOUT 150)
gtest_discover_tests(test_faults DISCOVERY_TIMEOUT 60 TEST_FILTER "*Flood*" PROPERTIES LABELS faults TIMEOUT 150
                     RUN_SERIAL TRUE)

# The soak (scripts/soak.sh): 60 s each transport in CI (label soak60, its own CI step), 10 minutes
# by hand (label soak). scripts/test.sh runs neither.
foreach(transport udp dds)
  foreach(seconds 60 600)
    add_test(NAME soak_${transport}_${seconds}s COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh ${seconds} ${transport})
    if(seconds EQUAL 60)
      set(label soak60)
    else()
      set(label soak)
    endif()
    set_tests_properties(soak_${transport}_${seconds}s PROPERTIES LABELS ${label} TIMEOUT 1200 RUN_SERIAL TRUE
                         ENVIRONMENT BUILD_DIR=${CMAKE_BINARY_DIR})
  endforeach()
endforeach()

# The live view: its web server and the client's frames on loopback (unit), and the
# pages in headless Chromium against real server and client processes (label view).
ariadne_test(test_view_server test_view_server.cpp)
target_link_libraries(test_view_server PRIVATE ariadne::client ariadne::view nlohmann_json::nlohmann_json)
target_include_directories(test_view_server PRIVATE ${PROJECT_SOURCE_DIR}/client/src)
target_compile_definitions(test_view_server PRIVATE ARIADNE_THREE_DIR="${ARIADNE_THREE_DIR}")
# Who may open the view: Host, Origin and token on loopback sockets, and the tools' --view-token.
ariadne_test(test_view_access test_view_access.cpp)
target_link_libraries(test_view_access PRIVATE ariadne::view)
add_dependencies(test_view_access ariadne-server ariadne-client)
add_executable(test_view test_view.cpp)
target_link_libraries(test_view PRIVATE ariadne::wire GTest::gtest_main nlohmann_json::nlohmann_json OpenSSL::Crypto
                                        Threads::Threads ariadne_warnings)
target_compile_definitions(test_view PRIVATE ${ARIADNE_TEST_DEFS} ARIADNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs"
                                             ARIADNE_SCREENSHOT_DIR="${CMAKE_BINARY_DIR}/screenshots")
# RUN_SERIAL: a browser drawing WebGL in software takes a core, and the process tests beside it
# assert on link silence.
gtest_discover_tests(test_view DISCOVERY_TIMEOUT 60 PROPERTIES LABELS view TIMEOUT 120 RUN_SERIAL TRUE)
add_dependencies(test_view ariadne-server ariadne-client)

# Two network stacks (scripts/netns_test.sh): server and client in network namespaces of their own
# joined by a veth, 25 ± 5 ms each way and 5 % loss on it (about 20 s per transport). Needs root
# (CI is); where namespaces cannot be made it prints why and exits 77: skipped.
foreach(transport udp dds)
  add_test(NAME netns_${transport} COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/netns_test.sh ${transport})
  set_tests_properties(netns_${transport} PROPERTIES LABELS netns TIMEOUT 90 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
                       ENVIRONMENT BUILD_DIR=${CMAKE_BINARY_DIR})
endforeach()

# The device plug-in ABI: the loader's refusals (a plug-in per way of being wrong, built from one
# C file), the simulated device through it, the device-clocked loop; and, as processes, the
# client on plug-ins and a plug-in built from docs/devices.md against the installed header.
foreach(bad NONE NO_ENTRY ABI SIZE NO_SET_FORCE REFUSES_HOST CAPS PACED FIRST_TABLE NO_ORIENTATION NO_SET_TORQUE
            TORQUE_LIMIT)
  string(TOLOWER ${bad} lower)
  add_library(ariadne_device_bad_${lower} MODULE plugins/bad_plugin.c)
  target_include_directories(ariadne_device_bad_${lower} PRIVATE ${PROJECT_SOURCE_DIR}/haptic/include)
  target_compile_definitions(ariadne_device_bad_${lower} PRIVATE BAD_${bad})
  set_target_properties(ariadne_device_bad_${lower} PROPERTIES C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/plugins)
  list(APPEND ariadne_bad_plugins ariadne_device_bad_${lower})
endforeach()
ariadne_test(test_device_plugin test_device_plugin.cpp)
target_link_libraries(test_device_plugin PRIVATE ariadne::haptic)
target_compile_definitions(test_device_plugin PRIVATE ARIADNE_BAD_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/plugins")
add_dependencies(test_device_plugin ${ariadne_bad_plugins})

add_executable(test_device_plugin_run test_device_plugin_run.cpp)
target_link_libraries(test_device_plugin_run PRIVATE ariadne::wire GTest::gtest_main nlohmann_json::nlohmann_json
  ariadne_warnings)
target_compile_definitions(test_device_plugin_run PRIVATE ${ARIADNE_TEST_DEFS}
  ARIADNE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs" ARIADNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARIADNE_BUILD_DIR="${CMAKE_BINARY_DIR}" ARIADNE_C_COMPILER="${CMAKE_C_COMPILER}")
add_dependencies(test_device_plugin_run ariadne-server ariadne-client)
gtest_discover_tests(test_device_plugin_run DISCOVERY_TIMEOUT 60 PROPERTIES LABELS faults TIMEOUT 150)

# Targets a build leaves out of `all` (scripts/sanitize.sh names those whose tests its runs do not
# take): each unbuilt test binary shows in ctest as <name>_NOT_BUILT, which the script excludes.
set(ARIADNE_LEAVE_OUT "" CACHE STRING "Targets (test binaries, tools) not built by 'all'")
foreach(t IN LISTS ARIADNE_LEAVE_OUT)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "ARIADNE_LEAVE_OUT: there is no target '${t}'")
  endif()
  set_target_properties(${t} PROPERTIES EXCLUDE_FROM_ALL TRUE)
endforeach()
