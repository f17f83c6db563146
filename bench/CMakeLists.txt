add_executable(bench_planner bench_planner.cpp)
target_link_libraries(bench_planner PRIVATE ariadne::planner CLI11::CLI11 ariadne_warnings)

add_executable(bench_guidance bench_guidance.cpp)
target_include_directories(bench_guidance PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(bench_guidance PRIVATE ARIADNE_SCENE_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")
target_link_libraries(bench_guidance PRIVATE ariadne::planner ariadne::haptic CLI11::CLI11 spdlog::spdlog ariadne_warnings)

add_executable(bench_link bench_link.cpp)
target_compile_definitions(bench_link PRIVATE ARIADNE_SCENE_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")
target_link_libraries(bench_link PRIVATE ariadne::server ariadne::haptic CLI11::CLI11 spdlog::spdlog Threads::Threads ariadne_warnings)

add_executable(bench_udp_floor bench_udp_floor.cpp)
target_link_libraries(bench_udp_floor PRIVATE CLI11::CLI11 Threads::Threads ariadne_warnings)
