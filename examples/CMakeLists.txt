# Ariadne's examples, a project of their own: they see the library only through an installed
# package, as a lab's program would (scripts/check_package.sh builds and runs them in CI).
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<the prefix Ariadne was installed to>
cmake_minimum_required(VERSION 3.25)
project(ariadne_examples LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(ariadne 0.1 REQUIRED)

# Embed the planner: plan a scene, read the cells, the harmonic function and the channel.
add_executable(embed_planner embed_planner.cpp)
target_link_libraries(embed_planner PRIVATE ariadne::planner)

# Your own 1 kHz loop: the channel's guiding force through the renderer's safety filter.
add_executable(guidance_loop guidance_loop.cpp)
target_link_libraries(guidance_loop PRIVATE ariadne::planner ariadne::guidance)

# A device of your own behind ariadne::haptic's interface, guided along the channel.
add_executable(custom_device custom_device.cpp)
target_link_libraries(custom_device PRIVATE ariadne::planner ariadne::haptic)
