# libFuzzer targets for the scene and plan parsers (GDSWEEP_FUZZ=ON, clang only; README.md).
# Everything is compiled with -fsanitize=fuzzer-no-link plus GDSWEEP_SANITIZE (address,undefined
# by default, cmake/GdsweepOptions.cmake); the two targets link libFuzzer's main.
foreach(target fuzz_scene fuzz_plan)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE gdsweep_engine gdsweep_warnings)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()
target_link_libraries(fuzz_plan PRIVATE gdsweep_sweeps)
target_compile_definitions(fuzz_plan PRIVATE GDSWEEP_FUZZ_BASE_DIR="${PROJECT_SOURCE_DIR}/sweeps/examples")

# Seed corpora, copied next to the targets at build time: the committed seeds (tests/fuzz/corpus)
# and every example scene and plan (sweeps/examples/*.toml, in both corpora: a plan is a fine
# seed for the scene parser and the other way round). The fuzzers read them and write what
# they find elsewhere (run_fuzz.sh), so neither copy grows.
file(GLOB _examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/sweeps/examples/*.toml)
foreach(kind scene plan)
  file(GLOB _seeds CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${kind}/*)
  add_custom_command(TARGET fuzz_${kind} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/seeds/${kind}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/seeds/${kind}
    COMMAND ${CMAKE_COMMAND} -E copy ${_seeds} ${_examples} ${CMAKE_CURRENT_BINARY_DIR}/seeds/${kind}
    VERBATIM)
endforeach()
