# libFuzzer targets for every decoder that takes bytes from outside (ARIADNE_FUZZ=ON, clang only;
# the top level then builds everything with -fsanitize=fuzzer-no-link,address,undefined).
# scripts/fuzz.sh configures build-fuzz, builds these by name and runs each for a bounded time;
# ctest label `fuzz` is a 20 s run per target, `fuzz-long` 10 minutes per target.
set(ARIADNE_FUZZERS fuzz_datagram fuzz_window fuzz_scene fuzz_yaml fuzz_problem fuzz_record)

function(ariadne_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARGN} ariadne_warnings)
  # Mesh files named by scene seeds resolve against the shipped scenes (read only).
  target_compile_definitions(${name} PRIVATE ARIADNE_SCENE_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")
endfunction()

ariadne_fuzzer(fuzz_datagram ariadne::wire)
ariadne_fuzzer(fuzz_window ariadne::wire)
ariadne_fuzzer(fuzz_scene ariadne::common)
ariadne_fuzzer(fuzz_yaml ariadne::server ariadne::haptic)
ariadne_fuzzer(fuzz_problem ariadne::kautham)
target_compile_definitions(fuzz_problem PRIVATE ARIADNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ariadne_fuzzer(fuzz_record ariadne::client)

# Writes the generated seeds (real datagrams, real encoded windows of maze2d's plan) into
# corpus/fuzz_datagram and corpus/fuzz_window: `fuzz_seeds tests/fuzz/corpus`.
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE ariadne::planner ariadne::wire ariadne_warnings)
target_compile_definitions(fuzz_seeds PRIVATE ARIADNE_SCENE_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")

foreach(t ${ARIADNE_FUZZERS})
  foreach(kind short long)
    if(kind STREQUAL short)
      set(secs 20)
      set(label fuzz)
    else()
      set(secs 600)
      set(label fuzz-long)
    endif()
    add_test(NAME ${t}_${kind}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${t}>
                     ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t} ${CMAKE_CURRENT_BINARY_DIR}/runs/${kind}/${t} ${secs})
    math(EXPR limit "${secs} + 120")
    set_tests_properties(${t}_${kind} PROPERTIES LABELS ${label} TIMEOUT ${limit})
  endforeach()
endforeach()
